//! Lock files: at most one process works in a results folder (or on one sweep point) at a
//! time. The lock is an advisory `flock` on the file, which the kernel releases when the
//! holder dies however it dies (kill -9 included), so a lock file left by a dead process is
//! taken over without guessing from its pid; the file holds the holder's pid and host, for
//! the message a second process prints when it refuses.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The lock file of a results folder.
pub const LOCK_FILE: &str = ".lock";

/// A lock that could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another live process holds it.
    #[error("{path}: in use by another dad process ({holder}); wait for it to finish or stop it")]
    Held {
        /// The lock file.
        path: String,
        /// `pid N on HOST`, as the holder wrote it.
        holder: String,
    },
    /// The lock file cannot be created or locked.
    #[error("{path}: cannot lock: {msg}")]
    Io {
        /// The lock file.
        path: String,
        /// The OS error.
        msg: String,
    },
}

/// A held lock; released (and its file removed) on drop.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
    file: File,
    previous: Option<String>,
}

impl Lock {
    /// Takes the lock at `path` or refuses at once if a live process holds it.
    ///
    /// # Errors
    /// [`LockError::Held`] naming the holder, [`LockError::Io`] for an OS error.
    pub fn try_acquire(path: &Path) -> Result<Lock, LockError> {
        Self::acquire(path, false)
    }

    /// Takes the lock at `path`, waiting while another process holds it.
    ///
    /// # Errors
    /// [`LockError::Io`] for an OS error.
    pub fn wait_acquire(path: &Path) -> Result<Lock, LockError> {
        Self::acquire(path, true)
    }

    /// The holder line left by an earlier process that died holding this lock (a stale lock
    /// taken over), if any.
    pub fn taken_over(&self) -> Option<&str> {
        self.previous.as_deref()
    }

    fn acquire(path: &Path, wait: bool) -> Result<Lock, LockError> {
        let io = |e: std::io::Error| LockError::Io {
            path: path.display().to_string(),
            msg: e.to_string(),
        };
        loop {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(path)
                .map_err(io)?;
            let locked = if wait {
                file.lock().map_err(io)?;
                true
            } else {
                match file.try_lock() {
                    Ok(()) => true,
                    Err(TryLockError::WouldBlock) => false,
                    Err(TryLockError::Error(e)) => return Err(io(e)),
                }
            };
            if !locked {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = holder.trim();
                return Err(LockError::Held {
                    path: path.display().to_string(),
                    holder: if holder.is_empty() {
                        "pid unknown".into()
                    } else {
                        holder.to_string()
                    },
                });
            }
            // The previous holder removes the file when it lets go: if that happened between
            // our open and our lock, we hold a lock on a deleted file; start again.
            if !same_file(&file, path) {
                continue;
            }
            let mut previous = String::new();
            let _ = file.read_to_string(&mut previous);
            let previous = Some(previous.trim().to_string()).filter(|p| !p.is_empty());
            file.set_len(0).map_err(io)?;
            file.rewind().map_err(io)?;
            writeln!(file, "pid {} on {}", std::process::id(), hostname()).map_err(io)?;
            file.sync_all().map_err(io)?;
            crate::interrupt::register_lock(path);
            return Ok(Lock {
                path: path.to_path_buf(),
                file,
                previous,
            });
        }
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        crate::interrupt::unregister_lock(&self.path);
        // Removed while still held, so a waiting process re-opens the path (see `acquire`).
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

/// Whether the open `file` is still the one at `path`.
#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Whether the open `file` is still the one at `path` (always assumed off Unix).
#[cfg(not(unix))]
fn same_file(_file: &File, path: &Path) -> bool {
    path.exists()
}

/// This machine's host name, for the lock holder line.
fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown host".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_lock_is_refused_naming_the_holder_pid() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(LOCK_FILE);
        let held = Lock::try_acquire(&path).unwrap();
        let e = Lock::try_acquire(&path).unwrap_err().to_string();
        assert!(e.contains(&format!("pid {}", std::process::id())), "{e}");
        assert_eq!(e.lines().count(), 1);
        drop(held);
        assert!(!path.exists(), "lock file left after release");
        Lock::try_acquire(&path).unwrap();
    }

    #[test]
    fn stale_lock_file_of_a_dead_process_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(LOCK_FILE);
        // A file with a holder line but no flock: what kill -9 leaves behind.
        std::fs::write(&path, "pid 999999 on elsewhere\n").unwrap();
        let lock = Lock::try_acquire(&path).unwrap();
        assert_eq!(lock.taken_over(), Some("pid 999999 on elsewhere"));
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with(&format!("pid {} ", std::process::id())),
            "{text}"
        );
    }
}

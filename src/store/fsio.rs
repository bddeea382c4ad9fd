//! The one way results reach the disk: [`write_atomic`] writes a file to a temporary name,
//! flushes it and renames it into place, so a reader sees the old file or the whole new one,
//! never half of it. Every results file of every command goes through it, so it is also
//! where faults are injected for the tests.
//!
//! Test hooks (read once per process from the environment, only here; for tests, not users):
//!
//! | variable | effect |
//! |---|---|
//! | `DAD_TEST_FAIL_WRITE=K` | the K-th file write of the process (1-based, counting every [`write_atomic`] call) writes half its bytes to the temporary file, then fails with the OS error of a full disk (ENOSPC) |
//! | `DAD_TEST_WRITE_DELAY_MS=N` | every file write pauses N ms half-way, with its temporary file half-written (so a test can kill the process while files are being written) |

use std::io::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

/// The test hooks of the module docs.
#[derive(Debug, Clone, Copy, Default)]
struct Hooks {
    fail_at: Option<u64>,
    delay_ms: Option<u64>,
}

fn hooks() -> Hooks {
    static HOOKS: OnceLock<Hooks> = OnceLock::new();
    *HOOKS.get_or_init(|| {
        let var = |k: &str| std::env::var(k).ok().and_then(|v| v.trim().parse().ok());
        Hooks {
            fail_at: var("DAD_TEST_FAIL_WRITE"),
            delay_ms: var("DAD_TEST_WRITE_DELAY_MS"),
        }
    })
}

/// The error of a full disk.
fn disk_full() -> std::io::Error {
    #[cfg(unix)]
    {
        // ENOSPC on Linux and macOS: "No space left on device (os error 28)".
        std::io::Error::from_raw_os_error(28)
    }
    #[cfg(not(unix))]
    {
        std::io::Error::new(std::io::ErrorKind::StorageFull, "no space left on device")
    }
}

/// Writes `bytes` to `dir/name` atomically: to `.name.<pid>.<n>.tmp` (unique per process
/// and call, so concurrent writers never share one), flushed to disk, then renamed, all
/// inside [`crate::interrupt::critical`] so Ctrl-C cannot stop it half-way. On failure the
/// temporary file is removed and `dir/name` is as it was.
///
/// # Errors
/// The I/O error.
pub fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> std::io::Result<()> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let hooks = hooks();
    let fail = hooks.fail_at == Some(n + 1);
    let tmp = dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()));
    crate::interrupt::critical(|| {
        let written = std::fs::File::create(&tmp).and_then(|mut f| {
            let (first, rest) = bytes.split_at(bytes.len() / 2);
            f.write_all(first)?;
            if let Some(ms) = hooks.delay_ms {
                f.flush()?;
                std::thread::sleep(std::time::Duration::from_millis(ms));
            }
            if fail {
                return Err(disk_full());
            }
            f.write_all(rest)?;
            f.sync_all()
        });
        match written.and_then(|()| std::fs::rename(&tmp, dir.join(name))) {
            Ok(()) => Ok(()),
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                Err(e)
            }
        }
    })
}

/// Removes `path`; a file that is not there is not an error.
///
/// # Errors
/// The I/O error.
pub fn remove_if_present(path: &Path) -> std::io::Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_atomic_replaces_the_whole_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        write_atomic(dir.path(), "a.txt", b"first version").unwrap();
        write_atomic(dir.path(), "a.txt", b"second").unwrap();
        let names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["a.txt"]);
        assert_eq!(std::fs::read(dir.path().join("a.txt")).unwrap(), b"second");
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        write_atomic(dir.path(), "a.txt", b"old").unwrap();
        // A directory in the way of the rename: the write fails after the data is written.
        std::fs::create_dir(dir.path().join("b.txt")).unwrap();
        std::fs::write(dir.path().join("b.txt").join("x"), "x").unwrap();
        assert!(write_atomic(dir.path(), "b.txt", b"new").is_err());
        let mut names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["a.txt", "b.txt"]);
        assert_eq!(std::fs::read(dir.path().join("a.txt")).unwrap(), b"old");
        #[cfg(unix)]
        assert!(disk_full().to_string().contains("No space left on device"));
    }
}

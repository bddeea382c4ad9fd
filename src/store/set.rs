//! A results folder written whole by a command that does not resume (`dad fit`, `dad eval
//! --out`): `.partial` first (naming the files to come), then each file (to a temporary
//! name, renamed), then `done` listing them all ([`super::marker`]), then `.partial` is
//! removed. A folder is complete exactly when `done` lists its files; one that holds
//! `.partial` and no `done` was left by a write that failed or was killed, and the next
//! write into it takes it over without `--force`. Files of a complete folder, or files dad
//! did not write, are replaced only with `--force`.

use std::path::Path;

use super::fsio::{remove_if_present, write_atomic};
use super::marker::{content_hash, Marker, DONE};
use crate::lock::{Lock, LOCK_FILE};

/// The marker of a write in progress: the names of its files, one per line.
pub const PARTIAL: &str = ".partial";

/// Why a set of files was not written.
#[derive(Debug, thiserror::Error)]
pub enum SetError {
    /// A file is in the way (bad usage: exit 2).
    #[error("{path}: already exists; use --force to overwrite or --out to choose another folder")]
    Exists {
        /// The file.
        path: String,
    },
    /// Another process writes into the folder (exit 2).
    #[error(transparent)]
    Locked(#[from] crate::lock::LockError),
    /// An I/O error while writing (exit 1).
    #[error("{dir}: {msg}")]
    Io {
        /// The folder.
        dir: String,
        /// What failed, naming the file, with the OS error.
        msg: String,
    },
}

/// Whether `dir` holds a write of ours that did not finish.
fn unfinished(dir: &Path) -> bool {
    dir.join(PARTIAL).is_file() && !dir.join(DONE).exists()
}

/// Removes the temporary files a killed write of `names` left in `dir`.
fn remove_temporaries(dir: &Path, names: &[&str]) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name();
        let file = file.to_string_lossy();
        let ours = names
            .iter()
            .any(|n| file.starts_with(&format!(".{n}.")) && file.ends_with(".tmp"));
        if ours {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Writes `files` into `dir` (created if needed) as one result, see the module docs.
///
/// # Errors
/// [`SetError::Exists`] for a file in the way without `force` (nothing written),
/// [`SetError::Locked`] while another process writes there, [`SetError::Io`] naming the
/// file that could not be written (the folder then reads as incomplete).
pub fn write_set(dir: &Path, files: &[(&str, &[u8])], force: bool) -> Result<(), SetError> {
    let shown = dir.display().to_string();
    let io = |what: String| {
        let dir = shown.clone();
        move |e: std::io::Error| SetError::Io {
            dir,
            msg: format!("{what}: {e}"),
        }
    };
    let names: Vec<&str> = files.iter().map(|(n, _)| *n).collect();
    let in_the_way = |dir: &Path| {
        names
            .iter()
            .copied()
            .chain([DONE])
            .find(|n| dir.join(n).exists())
            .map(|n| SetError::Exists {
                path: dir.join(n).display().to_string(),
            })
    };
    if !force && !unfinished(dir) {
        if let Some(e) = in_the_way(dir) {
            return Err(e);
        }
    }
    std::fs::create_dir_all(dir).map_err(io("cannot create the output folder".into()))?;
    let _lock = Lock::try_acquire(&dir.join(LOCK_FILE))?;
    // Checked again under the lock: another process may have finished here meanwhile.
    let takeover = unfinished(dir);
    if !force && !takeover {
        if let Some(e) = in_the_way(dir) {
            return Err(e);
        }
    }
    if takeover {
        // Files the unfinished write meant to write that this one does not.
        let left = std::fs::read_to_string(dir.join(PARTIAL)).unwrap_or_default();
        for old in left.lines() {
            let plain = !old.is_empty() && !old.contains(['/', '\\']) && !old.starts_with('.');
            if plain && old != DONE && !names.contains(&old) {
                let _ = std::fs::remove_file(dir.join(old));
            }
        }
    }
    let mut all = names.clone();
    all.extend([DONE, PARTIAL]);
    remove_temporaries(dir, &all);
    remove_if_present(&dir.join(DONE)).map_err(io(format!("cannot remove {DONE}")))?;
    let plan: String = names.iter().map(|n| format!("{n}\n")).collect();
    write_atomic(dir, PARTIAL, plan.as_bytes()).map_err(io(format!("cannot write {PARTIAL}")))?;
    for (name, bytes) in files {
        write_atomic(dir, name, bytes).map_err(io(format!("cannot write {name}")))?;
    }
    let marker = Marker::new(content_hash(files), &names);
    write_atomic(dir, DONE, marker.text().as_bytes())
        .map_err(io(format!("cannot write {DONE}")))?;
    // `done` is written: the folder is complete, whether or not this removal works.
    let _ = std::fs::remove_file(dir.join(PARTIAL));
    Ok(())
}

/// Whether `dir` holds a complete set of `files` written by [`write_set`].
pub fn is_complete(dir: &Path, files: &[&str]) -> bool {
    matches!(Marker::read(dir), Ok(Some(m)) if !m.files.is_empty() && m.covers(dir, files, &[]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_set_ends_with_done_listing_it_and_is_refused_again_unless_forced() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().join("out");
        let files: [(&str, &[u8]); 2] = [("a.csv", b"1\n"), ("b.json", b"{}\n")];
        write_set(&d, &files, false).unwrap();
        assert_eq!(names(&d), ["a.csv", "b.json", "done"]);
        assert!(is_complete(&d, &["a.csv", "b.json"]));
        let m = Marker::read(&d).unwrap().unwrap();
        assert_eq!(m.files, ["a.csv", "b.json"]);
        assert_eq!(m.hash, content_hash(&files));
        let e = write_set(&d, &files, false).unwrap_err().to_string();
        assert!(
            e.ends_with(
                "a.csv: already exists; use --force to overwrite or --out to choose another folder"
            ),
            "{e}"
        );
        write_set(&d, &[("a.csv", b"2\n"), ("b.json", b"{}\n")], true).unwrap();
        assert_eq!(std::fs::read(d.join("a.csv")).unwrap(), b"2\n");
    }

    #[test]
    fn an_unfinished_set_is_taken_over_and_foreign_files_are_kept_safe() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        // What a write killed after its first file leaves.
        std::fs::write(d.join(PARTIAL), "a.csv\nold.csv\n").unwrap();
        std::fs::write(d.join("a.csv"), "half").unwrap();
        std::fs::write(d.join("old.csv"), "x").unwrap();
        std::fs::write(d.join(".b.json.77.3.tmp"), "x").unwrap();
        assert!(!is_complete(d, &["a.csv"]));
        write_set(d, &[("a.csv", b"1\n"), ("b.json", b"{}\n")], false).unwrap();
        assert_eq!(names(d), ["a.csv", "b.json", "done"]);
        // A file dad did not write is not replaced without --force, and nothing is written.
        let other = dir.path().join("other");
        std::fs::create_dir(&other).unwrap();
        std::fs::write(other.join("b.json"), "mine").unwrap();
        assert!(write_set(&other, &[("a.csv", b"1\n"), ("b.json", b"{}\n")], false).is_err());
        assert_eq!(names(&other), ["b.json"]);
        // Nor is a complete result of another command (its `done`).
        let run = dir.path().join("run");
        std::fs::create_dir(&run).unwrap();
        std::fs::write(run.join(DONE), "0000000000000000\n").unwrap();
        let e = write_set(&run, &[("a.csv", b"1\n")], false).unwrap_err();
        assert!(e.to_string().contains("done: already exists"), "{e}");
    }
}

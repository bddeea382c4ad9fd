//! A results folder (one `dad run`, or one point of a sweep): its files, written one by one
//! to temporary names and renamed, then the `done` marker, written last, holding the hash
//! of the resolved config. A folder is complete exactly when `done` holds its config's hash:
//! a re-run with the same config skips it, a crash before `done` leaves it to be recomputed,
//! and a different config is refused (unless forced).

use std::path::Path;

use crate::config::validate::fnv1a;
use crate::config::ExperimentSpec;
use crate::output;
use crate::runner::RunResult;

/// The marker written last: the config hash as 16 hex digits and a newline.
pub const DONE: &str = "done";
/// The resolved config of the results in the folder.
pub const CONFIG: &str = "config.toml";

/// What a folder holds, for a given config.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Nothing of ours (missing or no results files).
    Empty,
    /// Results of this config, not all written (an interrupted run).
    Partial,
    /// Complete results of this config.
    Done,
    /// Results of a different config.
    Different,
}

/// A folder that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// It holds results of a different config.
    #[error("{dir}: holds results of a different config; use --force to overwrite or --out to choose another folder")]
    Different {
        /// The folder.
        dir: String,
    },
    /// An I/O error.
    #[error("{dir}: {msg}")]
    Io {
        /// The folder.
        dir: String,
        /// What failed, with the OS error.
        msg: String,
    },
}

fn io_err(dir: &Path, what: &str) -> impl Fn(std::io::Error) -> StoreError {
    let dir = dir.display().to_string();
    let what = what.to_string();
    move |e| StoreError::Io {
        dir: dir.clone(),
        msg: format!("{what}: {e}"),
    }
}

/// The `done` marker's content for `hash`.
pub fn done_text(hash: u64) -> String {
    format!("{hash:016x}\n")
}

/// What `dir` holds for the config whose hash is `hash`.
pub fn status(dir: &Path, hash: u64) -> Status {
    if let Ok(done) = std::fs::read_to_string(dir.join(DONE)) {
        return if done == done_text(hash) {
            Status::Done
        } else {
            Status::Different
        };
    }
    match std::fs::read(dir.join(CONFIG)) {
        Ok(old) if fnv1a(&old) == hash => Status::Partial,
        Ok(_) => Status::Different,
        Err(_) => Status::Empty,
    }
}

/// Like [`status`], refusing [`Status::Different`] unless `force`.
///
/// # Errors
/// [`StoreError::Different`].
pub fn check(dir: &Path, hash: u64, force: bool) -> Result<Status, StoreError> {
    match status(dir, hash) {
        Status::Different if !force => Err(StoreError::Different {
            dir: dir.display().to_string(),
        }),
        s => Ok(s),
    }
}

/// Makes `dir` ready for new results: creates it, removes its `done` marker and the
/// temporary files a killed process may have left. Call it holding the folder's lock.
///
/// # Errors
/// [`StoreError::Io`].
pub fn prepare(dir: &Path) -> Result<(), StoreError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir, "cannot create the folder"))?;
    match std::fs::remove_file(dir.join(DONE)) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(io_err(dir, "cannot remove the done marker")(e)),
    }
    let entries = std::fs::read_dir(dir).map_err(io_err(dir, "cannot list the folder"))?;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if name.starts_with('.') && name.ends_with(".tmp") {
            let _ = std::fs::remove_file(entry.path());
        }
    }
    Ok(())
}

/// Writes a run's files: config.toml first (so an interrupted write leaves a folder that
/// is [`Status::Partial`] for this config, never one that claims another config), then
/// trials.csv, curves.csv, summary.txt, and `done` last.
///
/// # Errors
/// [`StoreError::Io`] naming the file.
pub fn write(dir: &Path, spec: &ExperimentSpec, result: &RunResult) -> Result<(), StoreError> {
    let name = &spec.config.experiment.name;
    let files = [
        (CONFIG, spec.resolved_toml.clone()),
        ("trials.csv", output::trials_csv(&result.records)),
        ("curves.csv", output::curves_csv(result)),
        ("summary.txt", output::summary(result, name)),
        (DONE, done_text(spec.hash)),
    ];
    for (file, text) in files {
        output::write_atomic(dir, file, text.as_bytes())
            .map_err(io_err(dir, &format!("cannot write {file}")))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_follows_the_done_marker_and_the_config_hash() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        assert_eq!(status(d, 1), Status::Empty);
        std::fs::write(d.join(CONFIG), "x = 1\n").unwrap();
        let h = fnv1a(b"x = 1\n");
        assert_eq!(status(d, h), Status::Partial);
        assert_eq!(status(d, h + 1), Status::Different);
        std::fs::write(d.join(DONE), done_text(h)).unwrap();
        assert_eq!(status(d, h), Status::Done);
        assert!(check(d, h + 1, false).is_err());
        assert_eq!(check(d, h + 1, true).unwrap(), Status::Different);
    }

    #[test]
    fn prepare_removes_the_marker_and_left_over_temporaries() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join(DONE), "0\n").unwrap();
        std::fs::write(d.join(".curves.csv.77.0.tmp"), "half").unwrap();
        std::fs::write(d.join("curves.csv"), "kept").unwrap();
        prepare(d).unwrap();
        let mut names: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["curves.csv"]);
    }
}

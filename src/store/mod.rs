//! A results folder (one `dad run`, or one point of a sweep): its files, written one by one
//! to temporary names and renamed ([`fsio`]), then the `done` marker ([`marker`]), written
//! last, holding the hash of the resolved config and the name of every file written. A
//! folder is complete for a request exactly when `done` holds its config's hash and lists
//! every file asked for (`trajectories.csv` with `--save-trajectories`), all present: a
//! re-run of the same request skips it; a crash before `done`, or a request for a file the
//! folder lacks, is recomputed; and a different config is refused (unless forced). Commands
//! that write a fixed set of files without resuming (`dad fit`, `dad eval --out`) use
//! [`set`].

pub mod fsio;
pub mod marker;
pub mod set;

use std::path::Path;

pub use fsio::write_atomic;
pub use marker::{Marker, DONE};

use crate::config::validate::fnv1a;
use crate::config::ExperimentSpec;
use crate::output;
use crate::runner::RunResult;

/// The resolved config of the results in the folder.
pub const CONFIG: &str = "config.toml";
/// The trajectories of `dad run --save-trajectories`.
pub const TRAJECTORIES: &str = "trajectories.csv";
/// The files every run folder holds, in the order they are written.
pub const RUN_FILES: [&str; 4] = [CONFIG, "trials.csv", "curves.csv", "summary.txt"];

/// The files a run writes: [`RUN_FILES`], then trajectories.csv when asked for.
pub fn run_files(save_trajectories: bool) -> Vec<&'static str> {
    let mut v = RUN_FILES.to_vec();
    if save_trajectories {
        v.push(TRAJECTORIES);
    }
    v
}

/// What a folder holds, for a given config.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Nothing of ours (missing or no results files).
    Empty,
    /// Results of this config, not all written (an interrupted run), or lacking a file
    /// now asked for.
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

/// What `dir` holds for the config whose hash is `hash`, when `files` are asked for.
pub fn status(dir: &Path, hash: u64, files: &[&str]) -> Status {
    match Marker::read(dir) {
        Ok(Some(m)) if m.hash != hash => return Status::Different,
        // A finished run lacking a file now asked for (or one deleted since) is redone.
        Ok(Some(m)) if m.covers(dir, files, &RUN_FILES) => return Status::Done,
        Ok(Some(_)) => return Status::Partial,
        Err(_) => return Status::Different,
        Ok(None) => {}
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
pub fn check(dir: &Path, hash: u64, files: &[&str], force: bool) -> Result<Status, StoreError> {
    match status(dir, hash, files) {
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
/// trials.csv, curves.csv, summary.txt, trajectories.csv when `save_trajectories` (else an
/// old one is removed), and `done`, listing them, last.
///
/// # Errors
/// [`StoreError::Io`] naming the file.
pub fn write(
    dir: &Path,
    spec: &ExperimentSpec,
    result: &RunResult,
    save_trajectories: bool,
) -> Result<(), StoreError> {
    let mut files = vec![
        (CONFIG, spec.resolved_toml.clone()),
        ("trials.csv", output::trials_csv(&result.records)),
        ("curves.csv", output::curves_csv(result)),
        ("summary.txt", output::summary(result, spec)),
    ];
    if save_trajectories {
        let (n, m) = (spec.system.observed_dim(), spec.system.control_dim());
        let text = crate::trajio::from_run(n, m, &result.trajectories).to_csv();
        files.push((TRAJECTORIES, text));
    } else {
        // Not asked for: one left by earlier results (of another config) must not sit beside
        // these as if it were theirs.
        fsio::remove_if_present(&dir.join(TRAJECTORIES))
            .map_err(io_err(dir, &format!("cannot remove {TRAJECTORIES}")))?;
    }
    let names: Vec<&str> = files.iter().map(|(n, _)| *n).collect();
    files.push((DONE, Marker::new(spec.hash, &names).text()));
    for (file, text) in files {
        write_atomic(dir, file, text.as_bytes())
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
        let base = run_files(false);
        let with = run_files(true);
        assert_eq!(status(d, 1, &base), Status::Empty);
        std::fs::write(d.join(CONFIG), "x = 1\n").unwrap();
        let h = fnv1a(b"x = 1\n");
        assert_eq!(status(d, h, &base), Status::Partial);
        assert_eq!(status(d, h + 1, &base), Status::Different);
        for f in &RUN_FILES[1..] {
            std::fs::write(d.join(f), "").unwrap();
        }
        std::fs::write(d.join(DONE), Marker::new(h, &base).text()).unwrap();
        assert_eq!(status(d, h, &base), Status::Done);
        // Asked for trajectories the finished run did not write: to be recomputed.
        assert_eq!(status(d, h, &with), Status::Partial);
        assert!(check(d, h + 1, &base, false).is_err());
        assert_eq!(check(d, h + 1, &base, true).unwrap(), Status::Different);
        // A one-line marker (older versions) stands for the four run files.
        std::fs::write(d.join(DONE), format!("{h:016x}\n")).unwrap();
        assert_eq!(status(d, h, &base), Status::Done);
        assert_eq!(status(d, h, &with), Status::Partial);
        // A listed file deleted since: no longer complete.
        std::fs::write(d.join(DONE), Marker::new(h, &with).text()).unwrap();
        assert_eq!(status(d, h, &base), Status::Partial);
        std::fs::write(d.join(TRAJECTORIES), "").unwrap();
        assert_eq!(status(d, h, &with), Status::Done);
        std::fs::write(d.join(DONE), "garbage").unwrap();
        assert_eq!(status(d, h, &base), Status::Different);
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

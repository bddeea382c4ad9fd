//! The commands that work on trajectory files rather than experiments: `dad fit` (a
//! learner with and without DaD, Alg. 1, on logged trajectories), `dad eval` (multi-step
//! and per-horizon error of a saved model), `dad predict` (a saved model's roll-outs next to
//! the truth) and `dad simulate` (recorded controls replayed through a simulator). The
//! file formats are [`crate::trajio`] and [`crate::model_file`]. Each `run` takes plain
//! settings (the command line's are in the binary, `src/cli/`) and returns the text for
//! stdout, or an [`Error`].

pub mod configuration;
pub mod eval;
pub mod fit;
pub mod predict;
pub mod projection;
pub mod simulate;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::Error;
use crate::store::set::{write_set, SetError};
use crate::store::write_atomic;
use crate::trajio::{Columns, TrajectoryFile};

/// The data file and its column names, shared by every command that reads trajectories.
#[derive(Debug, Clone, Default)]
pub struct DataArgs {
    /// The trajectory CSV (`traj,t,x0…,u0…[,split]`; README "Bring your own data").
    pub data: PathBuf,
    /// Comma-separated state columns, in order (`None`: x0, x1, …).
    pub state_columns: Option<String>,
    /// Comma-separated control columns, in order (`None`: u0, u1, …).
    pub control_columns: Option<String>,
}

impl DataArgs {
    /// The column mapping of the flags, falling back on `default` (a saved model's columns)
    /// for a flag not given.
    pub fn columns(&self, default: Option<&Columns>) -> Columns {
        let given = Columns::from_lists(
            self.state_columns.as_deref(),
            self.control_columns.as_deref(),
        );
        Columns {
            state: given
                .state
                .or_else(|| default.and_then(|d| d.state.clone())),
            control: given
                .control
                .or_else(|| default.and_then(|d| d.control.clone())),
        }
    }

    /// Reads the data file.
    ///
    /// # Errors
    /// [`Error::Input`] with the file and line of bad data.
    pub fn read(&self, default: Option<&Columns>) -> Result<TrajectoryFile, Error> {
        TrajectoryFile::read(&self.data, &self.columns(default))
            .map_err(|e| Error::Input(e.to_string()))
    }
}

/// Writes `text` to the file `path` atomically and returns nothing to print, or, when
/// `path` is `None`, returns `text` for stdout.
///
/// # Errors
/// [`Error::Run`] when the file cannot be written.
pub fn emit(path: Option<&Path>, text: String) -> Result<String, Error> {
    let Some(path) = path else {
        return Ok(text);
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| Error::Input(format!("{}: not a file name", path.display())))?;
    std::fs::create_dir_all(dir)
        .and_then(|()| write_atomic(dir, name, text.as_bytes()))
        .map_err(|e| Error::Run(format!("{}: cannot write: {e}", path.display())))?;
    Ok(String::new())
}

/// Writes `(name, text)` files into the folder `out`, creating it, as one result: `done`
/// last, listing them ([`crate::store::set`]). Refuses (exit 2) to replace existing files
/// unless `force`, except those of an earlier write into `out` that failed or was killed.
///
/// # Errors
/// [`Error::Input`] for existing files or a folder in use, [`Error::Run`] for I/O
/// failures (one line naming the file and the OS error; the folder then reads as
/// incomplete, and the same command again redoes it).
pub fn write_folder(out: &Path, files: &[(&str, String)], force: bool) -> Result<(), Error> {
    let bytes: Vec<(&str, &[u8])> = files.iter().map(|(n, t)| (*n, t.as_bytes())).collect();
    write_set(out, &bytes, force).map_err(|e| match e {
        SetError::Io { .. } => Error::Run(e.to_string()),
        SetError::Exists { .. } | SetError::Locked(_) => Error::Input(e.to_string()),
    })
}

pub(crate) use crate::table::num;

/// One `summary.csv` row of `dad fit` and `dad eval`: a model's multi-step error on one set
/// of trajectories.
#[derive(Serialize, Default)]
pub(crate) struct SummaryLine<'a> {
    /// The model (`initial`, `dad`).
    pub model: &'a str,
    /// The set of trajectories (`all`, `train`, `validation`, `test`).
    pub set: &'a str,
    /// How many trajectories.
    pub trajectories: usize,
    /// Their mean multi-step error.
    pub error: crate::table::Num,
}

//! The commands that work on trajectory files rather than experiments: `dad fit` (a
//! learner with and without DaD, Alg. 1, on logged trajectories), `dad eval` (multi-step
//! and per-horizon error of a saved model), `dad predict` (a saved model's roll-outs next to
//! the truth) and `dad simulate` (recorded controls replayed through a simulator). The
//! file formats are [`crate::trajio`] and [`crate::model_file`].

pub mod eval;
pub mod fit;
pub mod predict;
pub mod simulate;

use std::path::{Path, PathBuf};

use crate::cli::CliError;
use crate::store::set::{write_set, SetError};
use crate::store::write_atomic;
use crate::trajio::{Columns, TrajectoryFile};

/// The data file and its column names, shared by every command that reads trajectories.
#[derive(Debug, Clone, clap::Args)]
pub struct DataArgs {
    /// The trajectory CSV (`traj,t,x0…,u0…[,split]`; README "Bring your own data").
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// Comma-separated state columns, in order (default: x0, x1, …).
    #[arg(long, value_name = "A,B,…")]
    pub state_columns: Option<String>,
    /// Comma-separated control columns, in order (default: u0, u1, …).
    #[arg(long, value_name = "A,B,…")]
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
    /// [`CliError::Usage`] (exit 2) with the file and line of bad data.
    pub fn read(&self, default: Option<&Columns>) -> Result<TrajectoryFile, CliError> {
        TrajectoryFile::read(&self.data, &self.columns(default))
            .map_err(|e| CliError::Usage(e.to_string()))
    }
}

/// Writes `text` to the file `path` atomically, or to stdout when `path` is `None`.
///
/// # Errors
/// [`CliError::Run`] when the file cannot be written.
pub fn emit(path: Option<&Path>, text: &str) -> Result<(), CliError> {
    let Some(path) = path else {
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        return match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
            // A closed pipe (`dad predict … | head`) is the reader's choice, not a failure.
            Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Run(
                anyhow::anyhow!("cannot write to stdout: {e}"),
            )),
            _ => Ok(()),
        };
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| CliError::Usage(format!("{}: not a file name", path.display())))?;
    std::fs::create_dir_all(dir)
        .and_then(|()| write_atomic(dir, name, text.as_bytes()))
        .map_err(|e| CliError::Run(anyhow::anyhow!("{}: cannot write: {e}", path.display())))
}

/// Writes `(name, text)` files into the folder `out`, creating it, as one result: `done`
/// last, listing them ([`crate::store::set`]). Refuses (exit 2) to replace existing files
/// unless `force`, except those of an earlier write into `out` that failed or was killed.
///
/// # Errors
/// [`CliError::Usage`] for existing files or a folder in use, [`CliError::Run`] for I/O
/// failures (one line naming the file and the OS error; the folder then reads as
/// incomplete, and the same command again redoes it).
pub fn write_folder(out: &Path, files: &[(&str, String)], force: bool) -> Result<(), CliError> {
    let bytes: Vec<(&str, &[u8])> = files.iter().map(|(n, t)| (*n, t.as_bytes())).collect();
    write_set(out, &bytes, force).map_err(|e| match e {
        SetError::Io { .. } => CliError::Run(anyhow::anyhow!("{e}")),
        SetError::Exists { .. } | SetError::Locked(_) => CliError::Usage(e.to_string()),
    })
}

/// `{}` (shortest round-trip) for floats, `NaN` for NaN.
pub(crate) fn num(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else {
        format!("{v}")
    }
}

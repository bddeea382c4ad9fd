//! The trajectory file: logged or simulated trajectories as tidy CSV, what `dad fit`,
//! `dad eval`, `dad predict` and `dad simulate` read and `dad run --save-trajectories`,
//! `dad predict` and `dad simulate` write.
//!
//! One row per (trajectory, time step): `traj,t,x0,…,x{n-1},u0,…,u{m-1}` and an optional
//! `split` (`train`, `validation`, `test`; empty means `train`). A trajectory of T
//! transitions has T+1 rows, t = 0…T in steps of 1 (rows of different trajectories may
//! interleave); row t holds x_t and the control u_t applied between x_t and x_{t+1}, so the
//! controls of the last row are empty or `nan` (a value there is ignored). Other columns are
//! carried through unchanged by the commands that write trajectories. State and control
//! columns are found by name: `x0, x1, …` and `u0, u1, …`, or the names given in
//! [`Columns`] (`--state-columns`, `--control-columns`).
//!
//! Bad data is one [`DataError`] naming the file and line: a missing or duplicated column,
//! a non-finite state or control, a gap or duplicate in `t`, a trajectory of fewer than two
//! rows, an unknown split or one that changes within a trajectory.

use crate::data::Trajectory;

/// Why a trajectory file was rejected. One line: `file:line: what`.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum DataError {
    /// The file could not be read.
    #[error("{path}: cannot read: {msg}")]
    Io {
        /// The file name as given.
        path: String,
        /// The OS error.
        msg: String,
    },
    /// A bad header or row.
    #[error("{path}:{line}: {msg}")]
    Bad {
        /// The file name as given.
        path: String,
        /// 1-based line of the file (the header is line 1).
        line: u64,
        /// What is wrong and what was expected.
        msg: String,
    },
}

/// Which trajectories a model is fitted on, selected with, or only reported on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Split {
    /// Fit on (the default for an empty cell or no `split` column).
    Train,
    /// Select DaD's model with (Alg. 1, line 11).
    Validation,
    /// Only report errors on.
    Test,
}

impl Split {
    /// The name in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Validation => "validation",
            Split::Test => "test",
        }
    }
    /// Parses `train`, `validation` or `test`.
    pub fn parse(s: &str) -> Option<Split> {
        match s {
            "train" => Some(Split::Train),
            "validation" => Some(Split::Validation),
            "test" => Some(Split::Test),
            _ => None,
        }
    }
}

/// State and control column names; `None` finds `x0, x1, …` / `u0, u1, …`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Columns {
    /// State columns in order.
    pub state: Option<Vec<String>>,
    /// Control columns in order.
    pub control: Option<Vec<String>>,
}

impl Columns {
    /// Parses comma-separated `--state-columns` / `--control-columns` values.
    pub fn from_lists(state: Option<&str>, control: Option<&str>) -> Columns {
        let split = |s: &str| -> Vec<String> {
            s.split(',')
                .map(|c| c.trim().to_string())
                .filter(|c| !c.is_empty())
                .collect()
        };
        Columns {
            state: state.map(split),
            control: control.map(split),
        }
    }
}

/// One trajectory of a file with its id, split and passthrough cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Logged {
    /// The `traj` value.
    pub id: String,
    /// Its split (`Train` when unmarked).
    pub split: Split,
    /// States x_0..x_T and controls u_0..u_{T-1}.
    pub trajectory: Trajectory,
    /// Per row (T+1), the values of [`TrajectoryFile::extra_columns`].
    pub extras: Vec<Vec<String>>,
    /// File line of the trajectory's first row (0 for trajectories not read from a file).
    pub line: u64,
}

/// A whole trajectory file.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryFile {
    /// State column names (n).
    pub state_columns: Vec<String>,
    /// Control column names (m).
    pub control_columns: Vec<String>,
    /// Other columns, carried through in file order.
    pub extra_columns: Vec<String>,
    /// True when the file has (or is to be written with) a `split` column.
    pub has_split: bool,
    /// Trajectories in the order of their first row.
    pub trajectories: Vec<Logged>,
}

/// Default column names `x0..x{n-1}`.
pub fn default_names(prefix: &str, n: usize) -> Vec<String> {
    (0..n).map(|i| format!("{prefix}{i}")).collect()
}

impl TrajectoryFile {
    /// A file of plain trajectories: columns `x0…`, `u0…`, ids `0, 1, …`, all `train`, no
    /// `split` column and no extra columns.
    pub fn from_trajectories(n_x: usize, n_u: usize, trajectories: Vec<Trajectory>) -> Self {
        TrajectoryFile {
            state_columns: default_names("x", n_x),
            control_columns: default_names("u", n_u),
            extra_columns: Vec::new(),
            has_split: false,
            trajectories: trajectories
                .into_iter()
                .enumerate()
                .map(|(i, trajectory)| Logged {
                    id: i.to_string(),
                    split: Split::Train,
                    extras: vec![Vec::new(); trajectory.states.len()],
                    trajectory,
                    line: 0,
                })
                .collect(),
        }
    }

    /// State dimension n.
    pub fn state_dim(&self) -> usize {
        self.state_columns.len()
    }
    /// Control dimension m.
    pub fn control_dim(&self) -> usize {
        self.control_columns.len()
    }
    /// The trajectories of `split`.
    pub fn of_split(&self, split: Split) -> Vec<Trajectory> {
        self.trajectories
            .iter()
            .filter(|l| l.split == split)
            .map(|l| l.trajectory.clone())
            .collect()
    }
}

mod read;
mod write;
pub use write::{from_run, RUN_INITIAL, RUN_TEST};

#[cfg(test)]
mod tests;

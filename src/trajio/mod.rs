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

use std::collections::HashMap;
use std::path::Path;

use faer::Col;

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

/// A cell's value for a message: quoted, escaped, and cut after 40 characters.
fn shown(raw: &str) -> String {
    let mut cut: String = raw.chars().take(40).collect();
    if cut.len() < raw.len() {
        cut.push('…');
    }
    format!("{cut:?}")
}

/// A message on one line of reasonable length, whatever cells (ids, column names) it
/// quotes: control characters escaped, cut after 300 characters.
fn one_line(msg: &str) -> String {
    let mut out = String::new();
    for (i, c) in msg.chars().enumerate() {
        if i == 300 {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// Default column names `x0..x{n-1}`.
pub fn default_names(prefix: &str, n: usize) -> Vec<String> {
    (0..n).map(|i| format!("{prefix}{i}")).collect()
}

/// Indices of the columns `prefix0, prefix1, …` in `headers`; an error message when they
/// are not consecutive from 0.
fn numbered(headers: &[String], prefix: &str) -> Result<Vec<usize>, String> {
    let mut found: Vec<(usize, usize)> = headers
        .iter()
        .enumerate()
        .filter_map(|(col, h)| {
            let rest = h.strip_prefix(prefix)?;
            let ok = !rest.is_empty()
                && rest.bytes().all(|b| b.is_ascii_digit())
                && (rest == "0" || !rest.starts_with('0'));
            ok.then(|| rest.parse::<usize>().ok().map(|i| (i, col)))
                .flatten()
        })
        .collect();
    found.sort_unstable();
    for (want, (i, _)) in found.iter().enumerate() {
        if *i != want {
            return Err(format!("missing column `{prefix}{want}`"));
        }
    }
    Ok(found.into_iter().map(|(_, col)| col).collect())
}

/// A trajectory being read.
struct Building {
    id: String,
    line: u64,
    split: Option<(Split, u64)>,
    states: Vec<Col<f64>>,
    /// Per row: the controls, or the line of a row whose controls were empty/nan.
    controls: Vec<Result<Col<f64>, u64>>,
    extras: Vec<Vec<String>>,
}

impl TrajectoryFile {
    /// Reads `path` (see the module docs for the format).
    ///
    /// # Errors
    /// [`DataError`] for an unreadable file or bad data.
    pub fn read(path: &Path, columns: &Columns) -> Result<TrajectoryFile, DataError> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| DataError::Io {
            path: label.clone(),
            msg: e.to_string(),
        })?;
        Self::parse(&label, &text, columns)
    }

    /// Parses `text`, labelled `label` in messages.
    ///
    /// # Errors
    /// [`DataError::Bad`] naming the first bad line.
    pub fn parse(label: &str, text: &str, columns: &Columns) -> Result<TrajectoryFile, DataError> {
        let bad = |line: u64, msg: String| DataError::Bad {
            path: label.to_string(),
            line,
            msg: one_line(&msg),
        };
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers: Vec<String> = reader
            .headers()
            .map_err(|e| bad(1, format!("cannot read the header: {e}")))?
            .iter()
            .map(str::to_string)
            .collect();
        if headers.iter().all(|h| h.is_empty()) {
            return Err(bad(
                1,
                "empty file: expected a header `traj,t,x0,…,u0,…`".into(),
            ));
        }
        for (i, h) in headers.iter().enumerate() {
            if h.is_empty() {
                return Err(bad(1, format!("column {} has an empty name", i + 1)));
            }
            if headers[..i].contains(h) {
                return Err(bad(1, format!("column `{h}` appears twice")));
            }
        }
        let find = |name: &str| headers.iter().position(|h| h == name);
        let col_of = |name: &str, flag: &str| {
            find(name).ok_or_else(|| bad(1, format!("missing column `{name}` (from {flag})")))
        };
        let traj_col = find("traj").ok_or_else(|| bad(1, "missing column `traj`".into()))?;
        let t_col = find("t").ok_or_else(|| bad(1, "missing column `t`".into()))?;
        let state_cols: Vec<usize> = match &columns.state {
            Some(names) => names
                .iter()
                .map(|n| col_of(n, "--state-columns"))
                .collect::<Result<_, _>>()?,
            None => numbered(&headers, "x").map_err(|m| bad(1, m))?,
        };
        if state_cols.is_empty() {
            return Err(bad(
                1,
                "no state columns: expected x0, x1, … (or name them with --state-columns)".into(),
            ));
        }
        let control_cols: Vec<usize> = match &columns.control {
            Some(names) => names
                .iter()
                .map(|n| col_of(n, "--control-columns"))
                .collect::<Result<_, _>>()?,
            None => numbered(&headers, "u").map_err(|m| bad(1, m))?,
        };
        let split_col = find("split");
        let mut used: Vec<usize> = [traj_col, t_col]
            .into_iter()
            .chain(state_cols.iter().copied())
            .chain(control_cols.iter().copied())
            .chain(split_col)
            .collect();
        let n_used = used.len();
        used.sort_unstable();
        used.dedup();
        if used.len() != n_used {
            return Err(bad(
                1,
                "a column is used twice (traj, t, split, states and controls must differ)".into(),
            ));
        }
        let extra_cols: Vec<usize> = (0..headers.len()).filter(|c| !used.contains(c)).collect();
        let name = |c: usize| headers[c].clone();

        let mut index: HashMap<String, usize> = HashMap::new();
        let mut building: Vec<Building> = Vec::new();
        let mut record = csv::StringRecord::new();
        loop {
            let more = reader.read_record(&mut record).map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                let msg = match e.kind() {
                    csv::ErrorKind::UnequalLengths {
                        expected_len, len, ..
                    } => {
                        format!("has {len} fields, the header has {expected_len}")
                    }
                    _ => e.to_string(),
                };
                bad(line, msg)
            })?;
            if !more {
                break;
            }
            let line = record.position().map_or(0, |p| p.line());
            let id = &record[traj_col];
            if id.is_empty() {
                return Err(bad(line, "empty `traj`".into()));
            }
            let t_raw = &record[t_col];
            let t: usize = t_raw.parse().map_err(|_| {
                bad(
                    line,
                    format!(
                        "t = {} is not a non-negative integer (traj {id})",
                        shown(t_raw)
                    ),
                )
            })?;
            let number = |c: usize| -> Result<f64, DataError> {
                let raw = &record[c];
                let v: f64 = raw.parse().map_err(|_| {
                    bad(
                        line,
                        format!("{} = {} is not a number", headers[c], shown(raw)),
                    )
                })?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(bad(
                        line,
                        format!(
                            "{} = {} is not finite (traj {id}, t {t})",
                            headers[c],
                            shown(raw)
                        ),
                    ))
                }
            };
            let mut state = Col::zeros(state_cols.len());
            for (i, &c) in state_cols.iter().enumerate() {
                state[i] = number(c)?;
            }
            let missing = |c: usize| record[c].is_empty() || record[c].eq_ignore_ascii_case("nan");
            let control = if !control_cols.is_empty() && control_cols.iter().all(|&c| missing(c)) {
                Err(line)
            } else {
                let mut u = Col::zeros(control_cols.len());
                for (i, &c) in control_cols.iter().enumerate() {
                    u[i] = number(c)?;
                }
                Ok(u)
            };
            let split = match split_col.map(|c| &record[c]) {
                None | Some("") => None,
                Some(s) => Some(Split::parse(s).ok_or_else(|| {
                    bad(
                        line,
                        format!(
                            "split = {}: expected train, validation, test or empty",
                            shown(s)
                        ),
                    )
                })?),
            };
            let k = match index.get(id) {
                Some(&k) => k,
                None => {
                    building.push(Building {
                        id: id.to_string(),
                        line,
                        split: None,
                        states: Vec::new(),
                        controls: Vec::new(),
                        extras: Vec::new(),
                    });
                    index.insert(id.to_string(), building.len() - 1);
                    building.len() - 1
                }
            };
            let b = &mut building[k];
            let expected = b.states.len();
            if t != expected {
                let msg = if expected == 0 {
                    format!("traj {id} starts at t = {t}; trajectories start at t = 0")
                } else if t < expected {
                    format!(
                        "traj {id}: duplicate t = {t} (t = 0…{} already read)",
                        expected - 1
                    )
                } else {
                    format!(
                        "traj {id}: t = {t} follows t = {} (a gap in t)",
                        expected - 1
                    )
                };
                return Err(bad(line, msg));
            }
            let split = split.unwrap_or(Split::Train);
            match b.split {
                None => b.split = Some((split, line)),
                Some((s, first)) if s != split => {
                    return Err(bad(
                        line,
                        format!(
                            "traj {id}: split {} differs from {} on line {first}",
                            split.as_str(),
                            s.as_str()
                        ),
                    ))
                }
                Some(_) => {}
            }
            b.states.push(state);
            b.controls.push(control);
            b.extras
                .push(extra_cols.iter().map(|&c| record[c].to_string()).collect());
        }
        if building.is_empty() {
            return Err(bad(2, "no data rows".into()));
        }
        let mut trajectories = Vec::with_capacity(building.len());
        for b in building {
            let rows = b.states.len();
            if rows < 2 {
                return Err(bad(
                    b.line,
                    format!(
                        "traj {} has {rows} row; a trajectory needs at least 2 (x_0 and x_1)",
                        b.id
                    ),
                ));
            }
            let mut controls = Vec::with_capacity(rows - 1);
            for c in b.controls.into_iter().take(rows - 1) {
                match c {
                    Ok(u) => controls.push(u),
                    Err(line) => {
                        return Err(bad(
                            line,
                            format!(
                                "traj {}: controls are empty or nan before its last row",
                                b.id
                            ),
                        ))
                    }
                }
            }
            if control_cols.is_empty() {
                controls = vec![Col::zeros(0); rows - 1];
            }
            trajectories.push(Logged {
                id: b.id,
                split: b.split.map_or(Split::Train, |(s, _)| s),
                trajectory: Trajectory {
                    states: b.states,
                    controls,
                },
                extras: b.extras,
                line: b.line,
            });
        }
        Ok(TrajectoryFile {
            state_columns: state_cols.into_iter().map(name).collect(),
            control_columns: control_cols.into_iter().map(name).collect(),
            extra_columns: extra_cols.into_iter().map(name).collect(),
            has_split: split_col.is_some(),
            trajectories,
        })
    }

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

mod write;
pub use write::{from_run, RUN_INITIAL, RUN_TEST};

#[cfg(test)]
mod tests;

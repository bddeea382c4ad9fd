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

    /// The file as CSV: `traj,t`, the state and control columns, `split` (when
    /// [`TrajectoryFile::has_split`]), then the extra columns. Floats in shortest round-trip
    /// form, so reading the text back gives the same bits.
    pub fn to_csv(&self) -> String {
        self.to_csv_with(&[], &|_, _| Vec::new())
    }

    /// As [`TrajectoryFile::to_csv`], with more columns `more` at the end, row (trajectory
    /// `i`, step `t`) holding `value(i, t)` (one number per name; NaN prints as `NaN`).
    pub fn to_csv_with(&self, more: &[String], value: &dyn Fn(usize, usize) -> Vec<f64>) -> String {
        let mut header: Vec<String> = vec!["traj".into(), "t".into()];
        header.extend(self.state_columns.iter().cloned());
        header.extend(self.control_columns.iter().cloned());
        if self.has_split {
            header.push("split".into());
        }
        header.extend(self.extra_columns.iter().cloned());
        header.extend(more.iter().cloned());
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        let mut rows: Vec<Vec<String>> = vec![header];
        for (i, l) in self.trajectories.iter().enumerate() {
            let tr = &l.trajectory;
            for (t, x) in tr.states.iter().enumerate() {
                let mut row = Vec::with_capacity(rows[0].len());
                row.push(l.id.clone());
                row.push(t.to_string());
                row.extend(x.iter().map(|v| num(*v)));
                match tr.controls.get(t) {
                    Some(u) => row.extend(u.iter().map(|v| num(*v))),
                    None => row.extend(self.control_columns.iter().map(|_| String::new())),
                }
                if self.has_split {
                    row.push(l.split.as_str().into());
                }
                match l.extras.get(t) {
                    Some(e) => row.extend(e.iter().cloned()),
                    None => row.extend(self.extra_columns.iter().map(|_| String::new())),
                }
                row.extend(value(i, t).into_iter().map(num));
                rows.push(row);
            }
        }
        for row in &rows {
            // Writing to a Vec cannot fail; a failure would only drop the row.
            let _ = w.write_record(row);
        }
        let bytes = w.into_inner().unwrap_or_default();
        String::from_utf8(bytes).unwrap_or_default()
    }
}

/// Shortest round-trip decimal; `NaN` for NaN.
fn num(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else {
        format!("{v}")
    }
}

/// Method name of the trajectories a trial's methods share: the initial data set.
pub const RUN_INITIAL: &str = "initial";
/// Method name of each trial's held-out test trajectories (written with `split = test`).
pub const RUN_TEST: &str = "test";

/// The trajectories a `dad run` collected on the true system, as `(trial, method,
/// iteration, trajectory)`, as a file with the extra columns `trial,method,iteration`.
/// `method` is [`RUN_INITIAL`] or [`RUN_TEST`] (iteration 0) for the data both methods of
/// a trial share, else the method whose DAgger loop collected the roll-out, with the
/// iteration whose data set first holds it. [`RUN_TEST`] trajectories get `split = test`,
/// the others `train`. Ids `0, 1, …` in the order given.
pub fn from_run(
    n_x: usize,
    n_u: usize,
    collected: &[(u32, String, usize, Trajectory)],
) -> TrajectoryFile {
    let trajectories = collected
        .iter()
        .enumerate()
        .map(|(i, (trial, method, iteration, tr))| {
            let cells = vec![trial.to_string(), method.clone(), iteration.to_string()];
            Logged {
                id: i.to_string(),
                split: if method == RUN_TEST {
                    Split::Test
                } else {
                    Split::Train
                },
                extras: vec![cells; tr.states.len()],
                trajectory: tr.clone(),
                line: 0,
            }
        })
        .collect();
    TrajectoryFile {
        state_columns: default_names("x", n_x),
        control_columns: default_names("u", n_u),
        extra_columns: vec!["trial".into(), "method".into(), "iteration".into()],
        has_split: true,
        trajectories,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<TrajectoryFile, DataError> {
        TrajectoryFile::parse("d.csv", text, &Columns::default())
    }

    fn err(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    const GOOD: &str = "traj,t,x0,x1,u0,split,note\n\
        a,0,1.5,-2,0.25,test,hi\n\
        a,1,1.25e-3,3,,test,\"x,y\"\n\
        b,0,0,0,1,,\n\
        b,1,0.1,0.2,-1,,\n\
        b,2,0.30000000000000004,5e300,nan,,\n";

    #[test]
    fn a_long_or_multi_line_cell_gives_a_short_one_line_message() {
        let long = "9".repeat(500) + "x";
        let e = err(&format!("traj,t,x0,u0\n0,0,{long},1\n0,1,1,\n"));
        assert!(e.starts_with("d.csv:2: x0 = \"999"), "{e}");
        assert!(e.contains("…\" is not a number") && e.len() < 120, "{e}");
        // A quoted traj id holding line breaks, then a gap in its t.
        let e = err("traj,t,x0,u0\n\"a\nb\",0,1,1\n\"a\nb\",2,1,\n");
        assert!(
            !e.contains('\n') && e.contains("traj a\\nb: t = 2 follows t = 0"),
            "{e}"
        );
    }

    #[test]
    fn reads_states_controls_splits_and_extras() {
        let f = parse(GOOD).unwrap();
        assert_eq!(f.state_columns, ["x0", "x1"]);
        assert_eq!(f.control_columns, ["u0"]);
        assert_eq!(f.extra_columns, ["note"]);
        assert_eq!(f.trajectories.len(), 2);
        let a = &f.trajectories[0];
        assert_eq!((a.id.as_str(), a.split, a.line), ("a", Split::Test, 2));
        assert_eq!(a.trajectory.len(), 1);
        assert_eq!(a.extras[1], ["x,y"]);
        let b = &f.trajectories[1].trajectory;
        assert_eq!(f.trajectories[1].split, Split::Train);
        assert_eq!(b.len(), 2);
        assert_eq!(b.states[2][0], 0.30000000000000004);
        assert_eq!(b.controls[1][0], -1.0);
    }

    #[test]
    fn csv_round_trips_bit_for_bit() {
        let f = parse(GOOD).unwrap();
        let text = f.to_csv();
        let g = parse(&text).unwrap();
        assert_eq!(f, g);
        // Our own output is a fixed point.
        assert_eq!(g.to_csv(), text);
    }

    #[test]
    fn named_columns_map_other_headers() {
        let text = "t,traj,pos,vel,force\n0,1,1,2,3\n1,1,4,5,\n";
        let cols = Columns::from_lists(Some("pos,vel"), Some("force"));
        let f = TrajectoryFile::parse("d.csv", text, &cols).unwrap();
        assert_eq!(f.trajectories[0].trajectory.states[1][1], 5.0);
        assert_eq!(f.trajectories[0].trajectory.controls[0][0], 3.0);
    }

    #[test]
    fn every_bad_case_names_its_line() {
        let cases: [(&str, &str); 14] = [
            ("t,x0,u0\n0,1,1\n", "d.csv:1: missing column `traj`"),
            ("traj,x0,u0\n0,1,1\n", "d.csv:1: missing column `t`"),
            (
                "traj,t,x0,x2,u0\n0,0,1,1,1\n",
                "d.csv:1: missing column `x1`",
            ),
            ("traj,t,u0\n0,0,1\n", "d.csv:1: no state columns"),
            (
                "traj,t,x0,u0\n0,0,1,1\n0,1,inf,\n",
                "d.csv:3: x0 = \"inf\" is not finite",
            ),
            (
                "traj,t,x0,u0\n0,0,nan,1\n0,1,1,\n",
                "d.csv:2: x0 = \"nan\" is not finite",
            ),
            (
                "traj,t,x0,u0\n0,0,1,abc\n0,1,1,\n",
                "d.csv:2: u0 = \"abc\" is not a number",
            ),
            (
                "traj,t,x0,u0\n0,0,1,1\n0,2,1,\n",
                "d.csv:3: traj 0: t = 2 follows t = 0 (a gap",
            ),
            (
                "traj,t,x0,u0\n0,0,1,1\n0,0,1,\n",
                "d.csv:3: traj 0: duplicate t = 0",
            ),
            (
                "traj,t,x0,u0\n0,1,1,1\n0,2,1,\n",
                "d.csv:2: traj 0 starts at t = 1",
            ),
            (
                "traj,t,x0,u0\n0,0,1,1\n0,1,1,\n7,0,1,\n",
                "d.csv:4: traj 7 has 1 row",
            ),
            (
                "traj,t,x0,u0\n0,0,1,\n0,1,1,\n",
                "d.csv:2: traj 0: controls are empty or nan",
            ),
            (
                "traj,t,x0,u0,split\n0,0,1,1,train\n0,1,1,,test\n",
                "d.csv:3: traj 0: split test differs",
            ),
            (
                "traj,t,x0,u0\n0,0,1,1\n0,1,1\n",
                "d.csv:3: has 3 fields, the header has 4",
            ),
        ];
        for (text, want) in cases {
            let got = err(text);
            assert!(
                got.starts_with(want),
                "{text:?}: got {got:?}, want {want:?}"
            );
            assert_eq!(got.lines().count(), 1);
        }
        assert!(err("traj,t,x0,u0\n").starts_with("d.csv:2: no data rows"));
        assert!(err("traj,t,x0,u0,split\n0,0,1,1,dev\n0,1,1,,\n").contains("split = \"dev\""));
        assert!(err("traj,t,x0,u0\n0,-1,1,1\n").contains("not a non-negative integer"));
    }

    #[test]
    fn uncontrolled_trajectories_have_empty_controls() {
        let f = parse("traj,t,x0\n0,0,1\n0,1,2\n").unwrap();
        let tr = &f.trajectories[0].trajectory;
        assert_eq!(tr.len(), 1);
        assert_eq!(tr.controls[0].nrows(), 0);
    }

    #[test]
    fn run_file_has_trial_method_iteration_columns() {
        let tr = Trajectory {
            states: vec![Col::zeros(2), Col::from_fn(2, |i| i as f64)],
            controls: vec![Col::from_fn(1, |_| 0.5)],
        };
        let f = from_run(2, 1, &[(3, "dagger".into(), 2, tr)]);
        let text = f.to_csv();
        assert!(
            text.starts_with(
                "traj,t,x0,x1,u0,split,trial,method,iteration\n0,0,0,0,0.5,train,3,dagger,2\n"
            ),
            "{text}"
        );
        let g = parse(&text).unwrap();
        assert_eq!(g.to_csv(), text);
    }
}

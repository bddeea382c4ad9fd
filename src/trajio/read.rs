//! Reading the trajectory file ([`super`]): [`TrajectoryFile::read`] and
//! [`TrajectoryFile::parse`], in steps: the header, where each column is ([`Layout`]), each
//! row ([`Row`]), the rows grouped into trajectories ([`Building`]), and the checks of a
//! whole trajectory.

use std::collections::HashMap;
use std::path::Path;

use faer::Col;

use super::{Columns, DataError, Logged, Split, TrajectoryFile};
use crate::data::Trajectory;

/// A numbered column (`x0, x1, …` or `u0, u1, …`) missing from the header.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("missing column `{prefix}{index}`")]
struct MissingNumbered {
    /// `x` or `u`.
    prefix: &'static str,
    /// The first index not found (the columns found go 0…index−1, then skip it).
    index: usize,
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

/// The error for line `line` (1-based; the header is line 1) of the file `label`.
fn bad(label: &str, line: u64, msg: &str) -> DataError {
    DataError::Bad {
        path: label.to_string(),
        line,
        msg: one_line(msg),
    }
}

/// Indices of the columns `prefix0, prefix1, …` in `headers`, in number order; an error
/// when they are not consecutive from 0.
fn numbered(headers: &[String], prefix: &'static str) -> Result<Vec<usize>, MissingNumbered> {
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
            return Err(MissingNumbered {
                prefix,
                index: want,
            });
        }
    }
    Ok(found.into_iter().map(|(_, col)| col).collect())
}

/// Reads the header: every column named, no name twice.
fn read_header(label: &str, reader: &mut csv::Reader<&[u8]>) -> Result<Vec<String>, DataError> {
    let headers: Vec<String> = reader
        .headers()
        .map_err(|e| bad(label, 1, &format!("cannot read the header: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    if headers.iter().all(|h| h.is_empty()) {
        return Err(bad(
            label,
            1,
            "empty file: expected a header `traj,t,x0,…,u0,…`",
        ));
    }
    for (i, h) in headers.iter().enumerate() {
        if h.is_empty() {
            return Err(bad(
                label,
                1,
                &format!("column {} has an empty name", i + 1),
            ));
        }
        if headers[..i].contains(h) {
            return Err(bad(label, 1, &format!("column `{h}` appears twice")));
        }
    }
    Ok(headers)
}

/// Where each column of a file is (indices into `headers`).
struct Layout {
    /// The header's column names.
    headers: Vec<String>,
    /// `traj`.
    traj: usize,
    /// `t`.
    t: usize,
    /// The state columns, in order (n ≥ 1).
    state: Vec<usize>,
    /// The control columns, in order (m ≥ 0).
    control: Vec<usize>,
    /// `split`, when there is one.
    split: Option<usize>,
    /// Every other column, in file order.
    extra: Vec<usize>,
}

/// The columns `names` (from the flag `flag`), or `prefix0, prefix1, …` without names.
fn named_or_numbered(
    label: &str,
    headers: &[String],
    names: Option<&Vec<String>>,
    prefix: &'static str,
    flag: &str,
) -> Result<Vec<usize>, DataError> {
    match names {
        Some(names) => names
            .iter()
            .map(|name| {
                headers
                    .iter()
                    .position(|h| h == name)
                    .ok_or_else(|| bad(label, 1, &format!("missing column `{name}` (from {flag})")))
            })
            .collect(),
        None => numbered(headers, prefix).map_err(|e| bad(label, 1, &e.to_string())),
    }
}

impl Layout {
    /// Finds the columns of `headers` (read by [`read_header`]) for `columns`.
    fn find(label: &str, headers: Vec<String>, columns: &Columns) -> Result<Layout, DataError> {
        let find = |name: &str| headers.iter().position(|h| h == name);
        let traj = find("traj").ok_or_else(|| bad(label, 1, "missing column `traj`"))?;
        let t = find("t").ok_or_else(|| bad(label, 1, "missing column `t`"))?;
        let state = named_or_numbered(
            label,
            &headers,
            columns.state.as_ref(),
            "x",
            "--state-columns",
        )?;
        if state.is_empty() {
            return Err(bad(
                label,
                1,
                "no state columns: expected x0, x1, … (or name them with --state-columns)",
            ));
        }
        let control = named_or_numbered(
            label,
            &headers,
            columns.control.as_ref(),
            "u",
            "--control-columns",
        )?;
        let split = find("split");
        let mut used: Vec<usize> = [traj, t]
            .into_iter()
            .chain(state.iter().copied())
            .chain(control.iter().copied())
            .chain(split)
            .collect();
        let n_used = used.len();
        used.sort_unstable();
        used.dedup();
        if used.len() != n_used {
            return Err(bad(
                label,
                1,
                "a column is used twice (traj, t, split, states and controls must differ)",
            ));
        }
        let extra = (0..headers.len()).filter(|c| !used.contains(c)).collect();
        Ok(Layout {
            headers,
            traj,
            t,
            state,
            control,
            split,
            extra,
        })
    }

    /// The file of `trajectories` read with this layout.
    fn into_file(self, trajectories: Vec<Logged>) -> TrajectoryFile {
        let name = |c: usize| self.headers[c].clone();
        TrajectoryFile {
            state_columns: self.state.iter().map(|&c| name(c)).collect(),
            control_columns: self.control.iter().map(|&c| name(c)).collect(),
            extra_columns: self.extra.iter().map(|&c| name(c)).collect(),
            has_split: self.split.is_some(),
            trajectories,
        }
    }
}

/// One data row, parsed.
struct Row {
    /// Its file line.
    line: u64,
    /// The `traj` value (not empty).
    id: String,
    /// The time step.
    t: usize,
    /// x_t (n).
    state: Col<f64>,
    /// u_t (m), or the row's line when the controls are empty or `nan`.
    control: Result<Col<f64>, u64>,
    /// The split marked on the row (`None` for an empty cell or no column).
    split: Option<Split>,
    /// The extra cells.
    extras: Vec<String>,
}

impl Row {
    /// Parses `record`, the row at file line `line`.
    fn parse(
        label: &str,
        layout: &Layout,
        record: &csv::StringRecord,
        line: u64,
    ) -> Result<Row, DataError> {
        let id = &record[layout.traj];
        if id.is_empty() {
            return Err(bad(label, line, "empty `traj`"));
        }
        let t_raw = &record[layout.t];
        let t: usize = t_raw.parse().map_err(|_| {
            let msg = format!(
                "t = {} is not a non-negative integer (traj {id})",
                shown(t_raw)
            );
            bad(label, line, &msg)
        })?;
        let number = |c: usize| number(label, line, &layout.headers[c], &record[c], id, t);
        let mut state = Col::zeros(layout.state.len());
        for (i, &c) in layout.state.iter().enumerate() {
            state[i] = number(c)?;
        }
        let missing = |c: usize| record[c].is_empty() || record[c].eq_ignore_ascii_case("nan");
        let control = if !layout.control.is_empty() && layout.control.iter().all(|&c| missing(c)) {
            Err(line)
        } else {
            let mut u = Col::zeros(layout.control.len());
            for (i, &c) in layout.control.iter().enumerate() {
                u[i] = number(c)?;
            }
            Ok(u)
        };
        let split = match layout.split.map(|c| &record[c]) {
            None | Some("") => None,
            Some(s) => Some(Split::parse(s).ok_or_else(|| {
                let msg = format!(
                    "split = {}: expected train, validation, test or empty",
                    shown(s)
                );
                bad(label, line, &msg)
            })?),
        };
        Ok(Row {
            line,
            id: id.to_string(),
            t,
            state,
            control,
            split,
            extras: layout
                .extra
                .iter()
                .map(|&c| record[c].to_string())
                .collect(),
        })
    }
}

/// The finite number in the cell `raw` of column `column` (row `line`, trajectory `id`,
/// step `t`).
fn number(
    label: &str,
    line: u64,
    column: &str,
    raw: &str,
    id: &str,
    t: usize,
) -> Result<f64, DataError> {
    let v: f64 = raw.parse().map_err(|_| {
        bad(
            label,
            line,
            &format!("{column} = {} is not a number", shown(raw)),
        )
    })?;
    if v.is_finite() {
        Ok(v)
    } else {
        let msg = format!("{column} = {} is not finite (traj {id}, t {t})", shown(raw));
        Err(bad(label, line, &msg))
    }
}

/// A trajectory being read.
struct Building {
    /// The `traj` value.
    id: String,
    /// The line of its first row.
    line: u64,
    /// Its split and the line that first set it.
    split: Option<(Split, u64)>,
    /// x_0, x_1, … so far.
    states: Vec<Col<f64>>,
    /// Per row: the controls, or the line of a row whose controls were empty/nan.
    controls: Vec<Result<Col<f64>, u64>>,
    /// Per row, the extra cells.
    extras: Vec<Vec<String>>,
}

impl Building {
    /// A trajectory whose first row is at `line`.
    fn new(id: &str, line: u64) -> Building {
        Building {
            id: id.to_string(),
            line,
            split: None,
            states: Vec::new(),
            controls: Vec::new(),
            extras: Vec::new(),
        }
    }

    /// Appends `row`: its `t` must be the next step and its split the trajectory's.
    fn push(&mut self, label: &str, row: Row) -> Result<(), DataError> {
        let (id, t, line) = (&row.id, row.t, row.line);
        let expected = self.states.len();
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
            return Err(bad(label, line, &msg));
        }
        let split = row.split.unwrap_or(Split::Train);
        match self.split {
            None => self.split = Some((split, line)),
            Some((s, first)) if s != split => {
                let msg = format!(
                    "traj {id}: split {} differs from {} on line {first}",
                    split.as_str(),
                    s.as_str()
                );
                return Err(bad(label, line, &msg));
            }
            Some(_) => {}
        }
        self.states.push(row.state);
        self.controls.push(row.control);
        self.extras.push(row.extras);
        Ok(())
    }

    /// The finished trajectory: at least two rows, controls on every row but the last
    /// (`n_u` = 0: empty controls).
    fn finish(self, label: &str, n_u: usize) -> Result<Logged, DataError> {
        let rows = self.states.len();
        if rows < 2 {
            let msg = format!(
                "traj {} has {rows} row; a trajectory needs at least 2 (x_0 and x_1)",
                self.id
            );
            return Err(bad(label, self.line, &msg));
        }
        let mut controls = Vec::with_capacity(rows - 1);
        for c in self.controls.into_iter().take(rows - 1) {
            match c {
                Ok(u) => controls.push(u),
                Err(line) => {
                    let msg = format!(
                        "traj {}: controls are empty or nan before its last row",
                        self.id
                    );
                    return Err(bad(label, line, &msg));
                }
            }
        }
        if n_u == 0 {
            controls = vec![Col::zeros(0); rows - 1];
        }
        Ok(Logged {
            id: self.id,
            split: self.split.map_or(Split::Train, |(s, _)| s),
            trajectory: Trajectory {
                states: self.states.into_iter().collect(),
                controls: controls.into_iter().collect(),
            },
            extras: self.extras,
            line: self.line,
        })
    }
}

/// The error for a record the CSV reader could not read.
fn record_error(label: &str, e: &csv::Error) -> DataError {
    let line = e.position().map_or(0, |p| p.line());
    let msg = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => {
            format!("has {len} fields, the header has {expected_len}")
        }
        _ => e.to_string(),
    };
    bad(label, line, &msg)
}

/// Reads every data row, grouped by trajectory in the order of their first rows.
fn read_rows(
    label: &str,
    layout: &Layout,
    reader: &mut csv::Reader<&[u8]>,
) -> Result<Vec<Building>, DataError> {
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut building: Vec<Building> = Vec::new();
    let mut record = csv::StringRecord::new();
    while reader
        .read_record(&mut record)
        .map_err(|e| record_error(label, &e))?
    {
        let line = record.position().map_or(0, |p| p.line());
        let row = Row::parse(label, layout, &record, line)?;
        let k = match index.get(&row.id) {
            Some(&k) => k,
            None => {
                building.push(Building::new(&row.id, line));
                index.insert(row.id.clone(), building.len() - 1);
                building.len() - 1
            }
        };
        building[k].push(label, row)?;
    }
    Ok(building)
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
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers = read_header(label, &mut reader)?;
        let layout = Layout::find(label, headers, columns)?;
        let building = read_rows(label, &layout, &mut reader)?;
        if building.is_empty() {
            return Err(bad(label, 2, "no data rows"));
        }
        let trajectories = building
            .into_iter()
            .map(|b| b.finish(label, layout.control.len()))
            .collect::<Result<_, _>>()?;
        Ok(layout.into_file(trajectories))
    }
}

//! Writing the trajectory file ([`super`]): [`TrajectoryFile::to_csv`] and the trajectories
//! of a `dad run` ([`from_run`], `dad run --save-trajectories`).

use super::{default_names, Logged, Split, TrajectoryFile};
use crate::data::Trajectory;

impl TrajectoryFile {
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
use crate::table::num;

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

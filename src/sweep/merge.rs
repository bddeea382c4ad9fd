//! Combines a sweep's finished points into `sweep.csv` (every point's curves.csv rows with
//! one leading column per swept key) and `summary.csv` (per grid point and method: final
//! cost over all seeds × trials, and DaD's relative change). A one-process sweep ends with
//! this same step, so `dad merge` after sharded runs gives byte-identical files.

use std::fmt::Write as _;
use std::path::Path;

use super::manifest::{Manifest, FILE};
use super::SweepError;
use serde::Serialize;

use crate::stats::{mean, stderr};
use crate::store::{self, write_atomic, Marker, Status, DONE};
use crate::table::{self, Num};

/// The sweep.csv file name.
pub const SWEEP_CSV: &str = "sweep.csv";
/// The summary.csv file name.
pub const SUMMARY_CSV: &str = "summary.csv";

/// One summary.csv row.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// The grid values (no seed), one per grid key.
    pub grid: Vec<String>,
    /// Method or reference.
    pub method: String,
    /// Seeds (points) contributing.
    pub seeds: usize,
    /// Final-iteration values contributing (seeds × trials).
    pub n: usize,
    /// Mean of the final best-so-far cost.
    pub cost_mean: f64,
    /// Its standard error over seeds and trials.
    pub cost_stderr: f64,
    /// Mean of the final iteration's own cost.
    pub iter_cost_mean: f64,
    /// Its standard error.
    pub iter_cost_stderr: f64,
    /// Mean of the returned policy's final cost on fresh roll-outs.
    pub fresh_cost_mean: f64,
    /// Its standard error.
    pub fresh_cost_stderr: f64,
    /// Mean multi-step error on the held-out test trajectories (NaN for references).
    pub test_error_mean: f64,
    /// (dagger+dad − dagger) / dagger of `cost_mean`, on the `dagger+dad` row; NaN elsewhere.
    pub dad_relative_change: f64,
}

/// One summary.csv row after its grid cells ([`table::csv_led`]).
#[derive(Serialize, Default)]
struct SummaryLine<'a> {
    method: &'a str,
    seeds: usize,
    n: usize,
    final_cost_mean: Num,
    final_cost_stderr: Num,
    final_iter_cost_mean: Num,
    final_iter_cost_stderr: Num,
    final_fresh_cost_mean: Num,
    final_fresh_cost_stderr: Num,
    test_error_mean: Num,
    dad_relative_change: Num,
}

impl<'a> SummaryLine<'a> {
    fn of(r: &'a SummaryRow) -> SummaryLine<'a> {
        SummaryLine {
            method: &r.method,
            seeds: r.seeds,
            n: r.n,
            final_cost_mean: Num(r.cost_mean),
            final_cost_stderr: Num(r.cost_stderr),
            final_iter_cost_mean: Num(r.iter_cost_mean),
            final_iter_cost_stderr: Num(r.iter_cost_stderr),
            final_fresh_cost_mean: Num(r.fresh_cost_mean),
            final_fresh_cost_stderr: Num(r.fresh_cost_stderr),
            test_error_mean: Num(r.test_error_mean),
            dad_relative_change: Num(r.dad_relative_change),
        }
    }
}

/// What a merge wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// The sweep.csv text.
    pub sweep_csv: String,
    /// The summary rows.
    pub summary: Vec<SummaryRow>,
    /// The summary.csv text.
    pub summary_csv: String,
    /// Points combined.
    pub points: usize,
}

/// A CSV field, quoted when it holds a comma, quote or line break.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Per method, in file order: final-iteration (best cost, own cost, test error, fresh
/// cost) per trial.
type Finals = Vec<(String, Vec<FinalValues>)>;

/// (best cost, own cost, test error, fresh cost) of one trial's final iteration.
type FinalValues = (f64, f64, f64, f64);

/// Why a point's trials.csv could not be read; each names the file.
#[derive(Debug, thiserror::Error)]
enum FinalsError {
    /// The CSV reader failed (opening, the header or a record).
    #[error("{path}: {source}")]
    Csv {
        /// The trials.csv path.
        path: String,
        /// The reader's error.
        source: csv::Error,
    },
    /// A column the merge needs is missing.
    #[error("{path}: no column {column}")]
    NoColumn {
        /// The trials.csv path.
        path: String,
        /// The column.
        column: &'static str,
    },
    /// A cost or error cell that is not a number.
    #[error("{path}: bad number {value:?}")]
    BadNumber {
        /// The trials.csv path.
        path: String,
        /// The cell.
        value: String,
    },
    /// An iteration cell that is not a non-negative integer.
    #[error("{path}: bad iteration {value:?}")]
    BadIteration {
        /// The trials.csv path.
        path: String,
        /// The cell.
        value: String,
    },
}

/// Reads a point's trials.csv and keeps each method's final-iteration rows.
fn finals(path: &Path) -> Result<Finals, FinalsError> {
    let shown = || path.display().to_string();
    let csv_err = |source| FinalsError::Csv {
        path: shown(),
        source,
    };
    let mut reader = csv::Reader::from_path(path).map_err(csv_err)?;
    let headers = reader.headers().map_err(csv_err)?.clone();
    let col = |column: &'static str| {
        headers
            .iter()
            .position(|h| h == column)
            .ok_or_else(|| FinalsError::NoColumn {
                path: shown(),
                column,
            })
    };
    let (method, iteration, cost, best, test, fresh) = (
        col("method")?,
        col("iteration")?,
        col("cost")?,
        col("best_cost")?,
        col("test_error")?,
        col("fresh_cost")?,
    );
    let mut rows: Vec<(String, usize, FinalValues)> = Vec::new();
    for record in reader.records() {
        let r = record.map_err(csv_err)?;
        let get = |i: usize| r.get(i).unwrap_or("");
        let float = |i: usize| {
            get(i).parse::<f64>().map_err(|_| FinalsError::BadNumber {
                path: shown(),
                value: get(i).to_string(),
            })
        };
        let k = get(iteration)
            .parse::<usize>()
            .map_err(|_| FinalsError::BadIteration {
                path: shown(),
                value: get(iteration).to_string(),
            })?;
        rows.push((
            get(method).to_string(),
            k,
            (float(best)?, float(cost)?, float(test)?, float(fresh)?),
        ));
    }
    let mut out: Finals = Vec::new();
    for (m, _, _) in &rows {
        if !out.iter().any(|(x, _)| x == m) {
            out.push((m.clone(), Vec::new()));
        }
    }
    for (m, values) in &mut out {
        let last = rows.iter().filter(|r| &r.0 == m).map(|r| r.1).max();
        values.extend(
            rows.iter()
                .filter(|r| &r.0 == m && Some(r.1) == last)
                .map(|r| r.2),
        );
    }
    Ok(out)
}

/// Builds sweep.csv and summary.csv for `manifest` from the point folders under `dir`.
///
/// # Errors
/// [`SweepError::Incomplete`] when a point is not done; [`SweepError::Io`] for an
/// unreadable or malformed point file.
pub fn combine(dir: &Path, manifest: &Manifest) -> Result<Merged, SweepError> {
    let missing: Vec<&str> = manifest
        .points
        .iter()
        .filter(|p| {
            let hash = u64::from_str_radix(&p.hash, 16).ok();
            hash.is_none_or(|h| {
                store::status(&dir.join(&p.dir), h, &store::RUN_FILES) != Status::Done
            })
        })
        .map(|p| p.dir.as_str())
        .collect();
    if let Some(first) = missing.first() {
        return Err(SweepError::Incomplete {
            dir: dir.display().to_string(),
            missing: missing.len(),
            total: manifest.points.len(),
            first: first.to_string(),
        });
    }
    let io = |path: &Path, msg: String| SweepError::Io {
        path: path.display().to_string(),
        msg,
    };
    let keys: Vec<String> = manifest.keys.iter().map(|k| field(k)).collect();
    let mut sweep = String::new();
    let mut header: Option<String> = None;
    // (grid values, per-point finals), grid points in order of first appearance.
    let mut groups: Vec<(Vec<String>, Vec<Finals>)> = Vec::new();
    for p in &manifest.points {
        let point_dir = dir.join(&p.dir);
        let curves_path = point_dir.join("curves.csv");
        let curves = std::fs::read_to_string(&curves_path)
            .map_err(|e| io(&curves_path, format!("cannot read: {e}")))?;
        let mut lines = curves.lines();
        let head = lines.next().unwrap_or("");
        match &header {
            None => {
                let _ = writeln!(sweep, "{},{head}", keys.join(","));
                header = Some(head.to_string());
            }
            Some(h) if h != head => {
                return Err(io(
                    &curves_path,
                    "columns differ from the other points".into(),
                ))
            }
            Some(_) => {}
        }
        let values: Vec<String> = p.values.iter().map(|v| field(v)).collect();
        let prefix = values.join(",");
        for line in lines.filter(|l| !l.is_empty()) {
            let _ = writeln!(sweep, "{prefix},{line}");
        }
        let point_finals =
            finals(&point_dir.join("trials.csv")).map_err(|e| io(&point_dir, e.to_string()))?;
        let grid = p.values.get(1..).unwrap_or_default().to_vec();
        match groups.iter_mut().find(|(g, _)| *g == grid) {
            Some((_, v)) => v.push(point_finals),
            None => groups.push((grid, vec![point_finals])),
        }
    }
    let summary = summarize(&groups);
    let grid_keys: Vec<String> = manifest.keys.iter().skip(1).cloned().collect();
    let summary_csv = table::csv_led(
        &grid_keys,
        summary.iter().map(|r| (r.grid.clone(), SummaryLine::of(r))),
    );
    Ok(Merged {
        sweep_csv: sweep,
        summary,
        summary_csv,
        points: manifest.points.len(),
    })
}

/// Summary rows per grid point and method (methods in the first point's order).
fn summarize(groups: &[(Vec<String>, Vec<Finals>)]) -> Vec<SummaryRow> {
    let mut out = Vec::new();
    for (grid, points) in groups {
        let mut methods: Vec<&str> = Vec::new();
        for f in points.iter().flatten() {
            if !methods.contains(&f.0.as_str()) {
                methods.push(&f.0);
            }
        }
        let start = out.len();
        for m in methods {
            let mut seeds = 0;
            let (mut best, mut own, mut test, mut fresh) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            for f in points {
                if let Some((_, v)) = f.iter().find(|(x, _)| x == m) {
                    seeds += 1;
                    for &(b, o, t, f) in v {
                        best.push(b);
                        own.push(o);
                        test.push(t);
                        fresh.push(f);
                    }
                }
            }
            out.push(SummaryRow {
                grid: grid.clone(),
                method: m.to_string(),
                seeds,
                n: best.len(),
                cost_mean: mean(&best),
                cost_stderr: stderr(&best),
                iter_cost_mean: mean(&own),
                iter_cost_stderr: stderr(&own),
                fresh_cost_mean: mean(&fresh),
                fresh_cost_stderr: stderr(&fresh),
                test_error_mean: mean(&test),
                dad_relative_change: f64::NAN,
            });
        }
        let rows = &mut out[start..];
        let dagger = rows
            .iter()
            .find(|r| r.method == "dagger")
            .map(|r| r.cost_mean);
        if let (Some(a), Some(dad)) = (dagger, rows.iter_mut().find(|r| r.method == "dagger+dad")) {
            dad.dad_relative_change = (dad.cost_mean - a) / a;
        }
    }
    out
}

/// Reads `dir`'s manifest, combines its points and writes sweep.csv and summary.csv, then
/// `dir/done` (the manifest's hash; sweep.toml, sweep.csv, summary.csv). The old `done` is
/// removed first, so the merged files read as complete only once both are written.
///
/// # Errors
/// [`SweepError::Usage`] without a manifest, [`SweepError::Incomplete`] when points are
/// missing, [`SweepError::Io`] for read or write failures.
pub fn merge(dir: &Path) -> Result<Merged, SweepError> {
    let manifest = Manifest::read(dir)
        .map_err(|e| SweepError::Usage(e.to_string()))?
        .ok_or_else(|| {
            SweepError::Usage(format!(
                "{}: no {FILE}; not a dad sweep folder (run `dad sweep ... --out {}` first)",
                dir.display(),
                dir.display()
            ))
        })?;
    let merged = combine(dir, &manifest)?;
    // The manifest's hash is 16 hex digits as written by `dad sweep`; another is no sweep's.
    let hash = u64::from_str_radix(&manifest.hash, 16).map_err(|_| {
        SweepError::Usage(format!(
            "{}: not a dad sweep manifest: bad hash {:?}",
            dir.join(FILE).display(),
            manifest.hash
        ))
    })?;
    let io = |name: &str| {
        let path = dir.join(name).display().to_string();
        move |e: std::io::Error| SweepError::Io {
            path,
            msg: format!("cannot write: {e}"),
        }
    };
    store::fsio::remove_if_present(&dir.join(DONE)).map_err(|e| SweepError::Io {
        path: dir.join(DONE).display().to_string(),
        msg: format!("cannot remove: {e}"),
    })?;
    for (name, text) in [
        (SWEEP_CSV, &merged.sweep_csv),
        (SUMMARY_CSV, &merged.summary_csv),
    ] {
        write_atomic(dir, name, text.as_bytes()).map_err(io(name))?;
    }
    let marker = Marker::new(hash, &MERGED_FILES);
    write_atomic(dir, DONE, marker.text().as_bytes()).map_err(io(DONE))?;
    Ok(merged)
}

/// The files a complete merge vouches for, in `dir/done`.
pub const MERGED_FILES: [&str; 3] = [FILE, SWEEP_CSV, SUMMARY_CSV];

/// Whether `dir`'s merged files are complete: `done` holds the manifest's hash and lists them.
pub fn is_merged(dir: &Path) -> bool {
    let Ok(Some(manifest)) = Manifest::read(dir) else {
        return false;
    };
    matches!(Marker::read(dir), Ok(Some(m))
        if format!("{:016x}", m.hash) == manifest.hash && m.covers(dir, &MERGED_FILES, &[]))
}

/// The summary as an aligned table for the terminal.
pub fn table(keys: &[String], rows: &[SummaryRow]) -> String {
    let mut s = String::new();
    let grid_w: Vec<usize> = keys
        .iter()
        .enumerate()
        .map(|(i, k)| {
            rows.iter()
                .map(|r| r.grid.get(i).map_or(0, |v| v.len()))
                .chain([k.len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut line = |cells: Vec<String>| {
        let mut l = String::new();
        for (i, c) in cells.iter().enumerate() {
            let w = grid_w.get(i).copied().unwrap_or(0);
            let _ = write!(l, "{c:<w$}  ");
        }
        let _ = writeln!(s, "{}", l.trim_end());
    };
    let mut head: Vec<String> = keys.to_vec();
    head.push(format!(
        "{:<12} {:>5} {:>26} {:>10}",
        "method", "n", "final cost (mean ± stderr)", "DaD change"
    ));
    line(head);
    for r in rows {
        let mut cells = r.grid.clone();
        let change = if r.dad_relative_change.is_nan() {
            String::new()
        } else {
            format!("{:+.2}%", 100.0 * r.dad_relative_change)
        };
        cells.push(format!(
            "{:<12} {:>5} {:>26} {:>10}",
            r.method,
            r.n,
            format!("{:.4} ± {:.4}", r.cost_mean, r.cost_stderr),
            change
        ));
        line(cells);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_with_commas_or_quotes_are_quoted() {
        assert_eq!(field("5"), "5");
        assert_eq!(field("[1, 2]"), "\"[1, 2]\"");
        assert_eq!(field("a\"b"), "\"a\"\"b\"");
    }

    #[test]
    fn summary_pools_seeds_and_trials_and_gives_dad_change() {
        let point = |d: f64, dd: f64| -> Finals {
            vec![
                ("dagger".into(), vec![(d, d, 1.0, d), (d + 2.0, d, 1.0, d)]),
                (
                    "dagger+dad".into(),
                    vec![(dd, dd, 0.5, dd), (dd, dd, 0.5, dd)],
                ),
            ]
        };
        let groups = vec![(
            vec!["5".to_string()],
            vec![point(10.0, 9.0), point(12.0, 9.0)],
        )];
        let rows = summarize(&groups);
        assert_eq!(rows.len(), 2);
        assert_eq!((rows[0].seeds, rows[0].n), (2, 4));
        assert_eq!(rows[0].cost_mean, 12.0);
        assert_eq!(rows[0].cost_stderr, stderr(&[10.0, 12.0, 12.0, 14.0]));
        assert!(rows[0].dad_relative_change.is_nan());
        assert_eq!(rows[1].dad_relative_change, (9.0 - 12.0) / 12.0);
    }
}

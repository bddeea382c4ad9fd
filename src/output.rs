//! Output files: `trials.csv` (one row per trial, method, iteration), `curves.csv` (tidy,
//! one row per method and iteration: means, standard errors, normalised by the highest mean
//! cost in the file as the paper's charts), `config.toml` (the resolved config), and the
//! summary (final costs, paired statistics). [`crate::store`] writes them (each to a temporary
//! name, renamed) and marks the folder done.

use std::fmt::Write as _;

use crate::dagger::IterationRecord;
use crate::runner::RunResult;
use crate::stats::{mean, paired, std, stderr};
use crate::table::{self, Fixed, Num};
use crate::verdict::finals;
use serde::Serialize;

pub use crate::table::num;

/// One trials.csv row.
#[derive(Serialize, Default)]
struct TrialRow<'a> {
    trial: u32,
    method: &'a str,
    iteration: usize,
    cost: Num,
    best_cost: Num,
    fresh_cost: Num,
    stable_fraction: Num,
    validation_error: Num,
    test_error: Num,
    dataset_size: usize,
    /// [`crate::dagger::Status::name`], `"` written as `'`.
    status: String,
    /// Wall-clock seconds of the iteration, to the millisecond.
    seconds: Fixed<3>,
}

/// trials.csv.
pub fn trials_csv(records: &[IterationRecord]) -> String {
    table::csv(records.iter().map(|r| TrialRow {
        trial: r.trial,
        method: &r.method,
        iteration: r.iteration,
        cost: Num(r.cost),
        best_cost: Num(r.best_cost),
        fresh_cost: Num(r.fresh_cost),
        stable_fraction: Num(r.stable_fraction),
        validation_error: Num(r.validation_error),
        test_error: Num(r.test_error),
        dataset_size: r.dataset_size,
        status: r.status.name().replace('"', "'"),
        seconds: Fixed(r.seconds),
    }))
}

/// Why trials.csv could not be read (the caller names the file).
#[derive(Debug, thiserror::Error)]
pub enum TrialsError {
    /// The file cannot be opened.
    #[error("cannot read: {0}")]
    Open(#[source] csv::Error),
    /// The header or a record is not CSV.
    #[error("{0}")]
    Csv(#[source] csv::Error),
    /// A column of trials.csv is missing.
    #[error("no column {0}")]
    NoColumn(&'static str),
    /// A cell that does not parse.
    #[error("row {row}: bad {column} {value:?}")]
    BadCell {
        /// File line of the row (the header is 1).
        row: usize,
        /// The column.
        column: &'static str,
        /// The cell.
        value: String,
    },
}

/// trials.csv read back, by column name ([`trials_csv`] the other way; `status` by
/// [`crate::dagger::Status::from_name`], `seconds` to the millisecond written).
///
/// # Errors
/// [`TrialsError`] naming the missing column or the row, column and cell that do not parse.
pub fn read_trials(path: &std::path::Path) -> Result<Vec<IterationRecord>, TrialsError> {
    const COLUMNS: [&str; 12] = [
        "trial",
        "method",
        "iteration",
        "cost",
        "best_cost",
        "fresh_cost",
        "stable_fraction",
        "validation_error",
        "test_error",
        "dataset_size",
        "status",
        "seconds",
    ];
    let mut reader = csv::Reader::from_path(path).map_err(TrialsError::Open)?;
    let headers = reader.headers().map_err(TrialsError::Csv)?.clone();
    let mut at = [0; COLUMNS.len()];
    for (c, name) in at.iter_mut().zip(COLUMNS) {
        *c = headers
            .iter()
            .position(|h| h == name)
            .ok_or(TrialsError::NoColumn(name))?;
    }
    let mut records = Vec::new();
    for (line, record) in reader.records().enumerate() {
        let r = record.map_err(TrialsError::Csv)?;
        let cell = |i: usize| r.get(at[i]).unwrap_or("");
        let parse = |i: usize| -> Result<f64, TrialsError> {
            cell(i)
                .parse::<f64>()
                .map_err(|_| bad(line, COLUMNS[i], cell(i)))
        };
        let count = |i: usize| -> Result<usize, TrialsError> {
            cell(i)
                .parse::<usize>()
                .map_err(|_| bad(line, COLUMNS[i], cell(i)))
        };
        records.push(IterationRecord {
            trial: cell(0).parse().map_err(|_| bad(line, "trial", cell(0)))?,
            method: cell(1).to_string(),
            iteration: count(2)?,
            cost: parse(3)?,
            best_cost: parse(4)?,
            fresh_cost: parse(5)?,
            stable_fraction: parse(6)?,
            validation_error: parse(7)?,
            test_error: parse(8)?,
            dataset_size: count(9)?,
            status: crate::dagger::Status::from_name(cell(10)),
            seconds: parse(11)?,
        });
    }
    Ok(records)
}

/// The error of record `line` (0-based, after the header) at `column`.
fn bad(line: usize, column: &'static str, value: &str) -> TrialsError {
    TrialsError::BadCell {
        row: line + 2,
        column,
        value: value.to_string(),
    }
}

/// One curves.csv row before normalisation.
struct CurveRow {
    method: String,
    iteration: usize,
    trials: usize,
    mean: f64,
    std: f64,
    stderr: f64,
    iter_mean: f64,
    iter_stderr: f64,
    fresh_mean: f64,
    fresh_stderr: f64,
    stable_mean: f64,
    stable_policies: f64,
}

/// curves.csv: per (method, iteration) statistics over trials of the best-so-far cost and
/// of the iteration's own cost; normalised columns divide by the highest `cost_mean`.
pub fn curves_csv(result: &RunResult) -> String {
    let mut rows = Vec::new();
    for method in &result.methods {
        let mine: Vec<&IterationRecord> = result
            .records
            .iter()
            .filter(|r| &r.method == method)
            .collect();
        let iterations = mine.iter().map(|r| r.iteration + 1).max().unwrap_or(0);
        for k in 0..iterations {
            let at: Vec<&&IterationRecord> = mine.iter().filter(|r| r.iteration == k).collect();
            let best: Vec<f64> = at.iter().map(|r| r.best_cost).collect();
            let own: Vec<f64> = at.iter().map(|r| r.cost).collect();
            let fresh: Vec<f64> = at.iter().map(|r| r.fresh_cost).collect();
            let stable: Vec<f64> = at.iter().map(|r| r.stable_fraction).collect();
            // A stable policy: every evaluation roll-out survived.
            let whole: Vec<f64> = stable.iter().map(|&v| f64::from(v >= 1.0)).collect();
            rows.push(CurveRow {
                method: method.clone(),
                iteration: k,
                trials: at.len(),
                mean: mean(&best),
                std: std(&best),
                stderr: stderr(&best),
                iter_mean: mean(&own),
                iter_stderr: stderr(&own),
                fresh_mean: mean(&fresh),
                fresh_stderr: stderr(&fresh),
                stable_mean: mean(&stable),
                stable_policies: if stable.iter().any(|v| v.is_nan()) {
                    f64::NAN
                } else {
                    mean(&whole)
                },
            });
        }
    }
    let top = rows
        .iter()
        .map(|r| r.mean)
        .filter(|v| v.is_finite())
        .fold(f64::NAN, f64::max);
    table::csv(rows.iter().map(|r| CurveLine {
        method: &r.method,
        iteration: r.iteration,
        trials: r.trials,
        cost_mean: Num(r.mean),
        cost_std: Num(r.std),
        cost_stderr: Num(r.stderr),
        normalized_mean: Num(r.mean / top),
        normalized_stderr: Num(r.stderr / top),
        iter_cost_mean: Num(r.iter_mean),
        iter_cost_stderr: Num(r.iter_stderr),
        fresh_cost_mean: Num(r.fresh_mean),
        fresh_cost_stderr: Num(r.fresh_stderr),
        stable_fraction_mean: Num(r.stable_mean),
        stable_policies: Num(r.stable_policies),
    }))
}

/// One curves.csv row: best-so-far cost statistics (raw and divided by the highest mean),
/// the iteration's own cost, the fresh evaluation, the stable fractions.
#[derive(Serialize, Default)]
struct CurveLine<'a> {
    method: &'a str,
    iteration: usize,
    trials: usize,
    cost_mean: Num,
    cost_std: Num,
    cost_stderr: Num,
    normalized_mean: Num,
    normalized_stderr: Num,
    iter_cost_mean: Num,
    iter_cost_stderr: Num,
    fresh_cost_mean: Num,
    fresh_cost_stderr: Num,
    stable_fraction_mean: Num,
    stable_policies: Num,
}

/// A per-trial value of a record.
type Field = fn(&IterationRecord) -> f64;

/// The human-readable summary: final costs (mean ± stderr) — best-so-far on the evaluation
/// roll-outs that chose it, the last iteration's own, and the returned policy's on fresh
/// roll-outs — the stable share, the cost cap, DaD's relative change, and the paired
/// statistics of `dagger+dad` against `dagger` and against the null control `dagger_half`
/// (costs and held-out multi-step error) and of each method against the references.
pub fn summary(result: &RunResult, spec: &crate::config::ExperimentSpec) -> String {
    let name = &spec.config.experiment.name;
    let mut s = String::new();
    let _ = writeln!(s, "{name}: final iteration, over trials (mean ± stderr)");
    let _ = writeln!(
        s,
        "{:<12} {:>24} {:>24} {:>24} {:>8} {:>14}",
        "method", "best-so-far cost", "iteration cost", "fresh cost", "stable", "test error"
    );
    for m in &result.methods {
        let best = finals(&result.records, m, |r| r.best_cost);
        let own = finals(&result.records, m, |r| r.cost);
        let fresh = finals(&result.records, m, |r| r.fresh_cost);
        let stable = finals(&result.records, m, |r| r.stable_fraction);
        let test = finals(&result.records, m, |r| r.test_error);
        let _ = writeln!(
            s,
            "{:<12} {:>24} {:>24} {:>24} {:>8} {:>14}",
            m,
            format!("{:.4} ± {:.4}", mean(&best), stderr(&best)),
            format!("{:.4} ± {:.4}", mean(&own), stderr(&own)),
            format!("{:.4} ± {:.4}", mean(&fresh), stderr(&fresh)),
            format!("{:.3}", mean(&stable)),
            if test.iter().all(|v| v.is_nan()) {
                "-".to_string()
            } else {
                format!("{:.4}", mean(&test))
            }
        );
    }
    let _ = writeln!(
        s,
        "cost cap {}: the cost of a roll-out that crashed or diverged (stable = share of the last iteration's evaluation roll-outs that did not); fresh cost = the returned policy on roll-outs no selection saw",
        crate::check::show(result.cost_cap)
    );
    if let Some(note) = &result.expert_note {
        let _ = writeln!(s, "expert: {note}");
    }
    if let Some(e) = &result.expert_error {
        let _ = writeln!(s, "expert unavailable: {e}");
    }
    let has = |m: &str| result.methods.iter().any(|x| x == m);
    let pair = |s: &mut String,
                label: &str,
                a: &str,
                b: &str,
                field: fn(&IterationRecord) -> f64| {
        if !(has(a) && has(b)) {
            return;
        }
        let p = paired(
            &finals(&result.records, a, field),
            &finals(&result.records, b, field),
        );
        let _ = writeln!(
            s,
            "{label:<38} n={} ratio of means {:.3}, geometric mean ratio {:.3} (per trial {:.3}..{:.3}, median {:.3}), wins/losses {}/{}, sign p={:.3}, wilcoxon p on log ratios={:.3}",
            p.n, p.ratio_of_means, p.geometric_mean_ratio, p.ratio_min, p.ratio_max, p.ratio_median, p.wins, p.losses, p.sign_p, p.wilcoxon_p
        );
    };
    let _ = writeln!(s, "paired (B vs A, lower is better):");
    let fields: [(&str, Field); 4] = [
        ("best", |r| r.best_cost),
        ("iteration", |r| r.cost),
        ("fresh", |r| r.fresh_cost),
        ("test error", |r| r.test_error),
    ];
    for base in ["dagger", "dagger_half"] {
        for (what, field) in fields {
            let label = format!("dagger+dad vs {base} ({what})");
            pair(&mut s, &label, base, "dagger+dad", field);
        }
    }
    pair(
        &mut s,
        "dagger_half vs dagger (fresh)",
        "dagger",
        "dagger_half",
        |r| r.fresh_cost,
    );
    for m in ["dagger", "dagger_half", "dagger+dad"] {
        pair(
            &mut s,
            &format!("{m} vs expert (fresh)"),
            "expert",
            m,
            |r| r.fresh_cost,
        );
        pair(&mut s, &format!("{m} vs zero (fresh)"), "zero", m, |r| {
            r.fresh_cost
        });
    }
    if has("dagger") && has("dagger+dad") {
        let a = mean(&finals(&result.records, "dagger", |r| r.best_cost));
        let b = mean(&finals(&result.records, "dagger+dad", |r| r.best_cost));
        let _ = writeln!(
            s,
            "DaD relative change of the final best cost: {:+.1}%",
            100.0 * (b - a) / a
        );
    }
    let split = spec.config.dad.validation() == crate::dad::Validation::Holdout;
    s.push_str(&crate::verdict::summary_lines(
        &result.records,
        &result.methods,
        split,
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dagger::Status;

    fn record(trial: u32, method: &str, cost: f64, status: Status) -> IterationRecord {
        IterationRecord {
            trial,
            method: method.into(),
            iteration: 3,
            cost,
            best_cost: 0.1 + 0.2,
            fresh_cost: f64::INFINITY,
            stable_fraction: 0.7,
            validation_error: f64::NAN,
            test_error: 1e-300,
            dataset_size: 1200,
            status,
            seconds: 0.035,
        }
    }

    #[test]
    fn trials_csv_reads_back_as_the_records_it_was_written_from() {
        let records = vec![
            record(0, "dagger", 656.7998387972887, Status::Ok),
            record(
                1,
                "dagger+dad",
                1e7,
                Status::FitFailed("singular \"gram\"".into()),
            ),
            record(2, "expert", -0.0, Status::Unavailable),
        ];
        let dir = std::env::temp_dir().join(format!("dad-trials-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("trials.csv");
        std::fs::write(&path, trials_csv(&records)).expect("write");
        let back = read_trials(&path).expect("read");
        assert_eq!(back.len(), records.len());
        for (b, r) in back.iter().zip(&records) {
            // NaN ≠ NaN: compare that column by its bits, the rest as written.
            assert_eq!(b.validation_error.to_bits(), r.validation_error.to_bits());
            let same = IterationRecord {
                validation_error: 0.0,
                ..b.clone()
            };
            // `"` is written as `'` (one-line CSV cells), the one change a round trip makes.
            let want = IterationRecord {
                validation_error: 0.0,
                status: Status::from_name(&r.status.name().replace('"', "'")),
                ..r.clone()
            };
            assert_eq!(same, want);
        }
        std::fs::write(&path, trials_csv(&records).replace("1200", "12x")).expect("write");
        let e = read_trials(&path).expect_err("a bad cell");
        assert_eq!(e.to_string(), "row 2: bad dataset_size \"12x\"");
        std::fs::remove_dir_all(&dir).ok();
    }
}

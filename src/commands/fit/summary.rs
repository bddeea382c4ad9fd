//! `dad fit`'s outputs: `fit.csv` (one row per DaD iteration), `summary.csv` (each model's
//! multi-step error on each set) and the printed summary, which names the preset that ran
//! and warns when the DaD model predicts worse than the initial one on the test set.

use serde::Serialize;

use super::{FitOutcome, SummaryRow};
use crate::commands::{num, SummaryLine};
use crate::dad::{DadResult, Preset};
use crate::table::{self, Num};

/// One `fit.csv` row.
#[derive(Serialize, Default)]
struct FitLine {
    iteration: usize,
    generated: usize,
    kept: usize,
    dataset_size: usize,
    validation_error: Num,
    validation_aligned_error: Num,
}

/// `fit.csv`: one row per DaD iteration (0 = the initial model).
pub fn fit_csv(r: &DadResult) -> String {
    table::csv(r.iterations.iter().map(|it| FitLine {
        iteration: it.iteration,
        generated: it.generated,
        kept: it.kept,
        dataset_size: it.dataset_size,
        validation_error: Num(it.validation_error),
        validation_aligned_error: Num(it.validation_aligned_error),
    }))
}

/// `summary.csv`: `model,set,trajectories,error`.
pub fn summary_csv(rows: &[SummaryRow]) -> String {
    table::csv(rows.iter().map(|r| SummaryLine {
        model: r.model,
        set: r.set,
        trajectories: r.trajectories,
        error: Num(r.error),
    }))
}

/// The printed summary.
pub fn summary_text(
    o: &FitOutcome,
    learner: &str,
    preset: Preset,
    label: &str,
    n_x: usize,
    n_u: usize,
) -> String {
    let err = |model: &str, set: &str| {
        o.summary
            .iter()
            .find(|r| r.model == model && r.set == set)
            .map_or(f64::NAN, |r| r.error)
    };
    // The validation set is either disjoint from the training set or is it.
    let own_validation = if o.validation == o.train {
        0
    } else {
        o.validation.len()
    };
    let mut s = format!(
        "dad fit {label}: {} trajectories ({} train, {} validation, {} test), n = {n_x}, m = {n_u}, learner {learner}\n",
        o.train.len() + own_validation + o.test.len(),
        o.train.len(),
        o.validation.len(),
        o.test.len(),
    );
    s.push_str(&format!(
        "validation trajectories: {}\n",
        o.validation_source
    ));
    s.push_str(match preset {
        Preset::Aligned => {
            "DaD preset: aligned (this project's variant: the returned model is never worse than \
             the initial one on the validation set); the authors' DaD: --set dad.preset='\"authors\"'\n"
        }
        Preset::Authors => {
            "DaD preset: authors (the authors' algorithm exactly, their offset error selects); \
             this project's variant, the default: --set dad.preset='\"aligned\"'\n"
        }
    });
    let last = o.dad.iterations.last();
    s.push_str(&format!(
        "DaD: {} iterations, {} pairs at the end, selected iteration {}\n",
        o.dad.iterations.len().saturating_sub(1),
        last.map_or(0, |i| i.dataset_size),
        o.dad.best_iteration
    ));
    s.push_str("multi-step error   initial        dad            dad / initial\n");
    for set in ["train", "validation", "test"] {
        let (a, b) = (err("initial", set), err("dad", set));
        s.push_str(&format!(
            "  {set:<16} {:<14} {:<14} {}\n",
            short(a),
            short(b),
            short(b / a)
        ));
    }
    let (initial_test, dad_test) = (err("initial", "test"), err("dad", "test"));
    if dad_test > initial_test {
        s.push_str(&format!(
            "warning: the DaD model's test error is {}x the initial model's; on this data the \
             initial model predicts better over many steps\n",
            short(dad_test / initial_test)
        ));
    }
    s
}

/// Six significant digits for the printed table (the CSV files keep every digit).
fn short(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6}")
    } else {
        num(v)
    }
}

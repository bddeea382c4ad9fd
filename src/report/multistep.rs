//! The report's table of held-out multi-step prediction: per experiment and preset, the
//! final iteration's **test error** (the model's multi-step error on trajectories no model
//! was trained on, `trials.csv`'s `test_error`) of `dagger+dad` against `dagger` and against
//! the null control `dagger_half`, paired by trial, each judged by the rule of
//! [`crate::verdict`] with the table's p-values Holm-adjusted together. It answers "does
//! DaD predict better over many steps?" apart from "does DaD give better policies?" — the
//! question of a positive control (`scripts/positive_control.sh`), whose experiments stop
//! at iteration 0, where the models learn from open-loop data alone.

use std::fmt::Write as _;

use super::{compare, tested, Comparison, Experiment};
use crate::stats::holm;
use crate::verdict::Verdict;

/// Per-trial test errors of method `m`.
fn test_errors(e: &Experiment, m: &str) -> Vec<f64> {
    e.finals(m, |r| r.test_error)
}

/// The table (empty when no experiment has `dagger+dad` and a test error).
pub fn render(experiments: &[Experiment]) -> String {
    // (experiment, against dagger, against the null control or why not)
    type Row<'a> = (&'a Experiment, Comparison, Result<Comparison, &'static str>);
    let mut rows: Vec<Row> = Vec::new();
    for e in experiments {
        let methods = e.methods();
        let has = |m: &str| methods.iter().any(|x| x == m);
        if !(has("dagger") && has("dagger+dad")) {
            continue;
        }
        let with_dad = test_errors(e, "dagger+dad");
        if with_dad.iter().all(|v| v.is_nan()) {
            continue;
        }
        let against = compare(&test_errors(e, "dagger"), &with_dad);
        let half = if !e.splits() {
            Err("n/a: no split")
        } else if has("dagger_half") {
            Ok(compare(&test_errors(e, "dagger_half"), &with_dad))
        } else {
            Err("-")
        };
        rows.push((e, against, half));
    }
    if rows.is_empty() {
        return String::new();
    }
    let raw: Vec<f64> = rows
        .iter()
        .flat_map(|(_, a, h)| [a.wilcoxon_p, h.as_ref().map_or(f64::NAN, |h| h.wilcoxon_p)])
        .collect();
    let adjusted = holm(&raw);
    let cell = |c: &Comparison, p_adj: f64| {
        format!(
            "{}: **{}**",
            tested(c, p_adj),
            Verdict::of(c, p_adj).words()
        )
    };
    let mut s = String::from(
        "\n## Held-out multi-step error: DaD's model against the plain fit\n\n\
         The final iteration's test error (the multi-step error on held-out trajectories, \
         geometric mean over trials) of `dagger+dad` against `dagger` and against the null \
         control `dagger_half`, paired by trial, under the verdict rule above (Wilcoxon on \
         the per-trial log ratios, Holm-adjusted over this table, the practical band, 30 \
         trials); \"better\" means DaD's model predicts better over many steps.\n\n\
         | experiment | preset | trials | dad / dagger | dad / dagger_half |\n|---|---|---|---|---|\n",
    );
    for (i, (e, against, half)) in rows.iter().enumerate() {
        let half = match half {
            Ok(h) => cell(h, adjusted[2 * i + 1]),
            Err(why) => (*why).to_string(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {half} |",
            e.name(),
            e.preset(),
            e.trials(),
            cell(against, adjusted[2 * i])
        );
    }
    s
}

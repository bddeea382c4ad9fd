//! The one scheduler of `dad run` and `dad sweep`: every job of every experiment (the
//! points; `dad run` is a one-point sweep) on one rayon pool, with one progress bar
//! ([`schedule`]), and the result of a point ([`RunResult`], [`assemble`]).
//!
//! A point's jobs: its expert (when the trials' loops do not need it, it is built alongside
//! them), one job per trial (the trial's data, then every method's DAgger loop in lockstep,
//! `dagger::run_methods`), and the trials' reference rows. Results do not depend on the
//! number of threads or the order jobs finish in: every stream is seeded per (trial,
//! purpose) and rows are sorted before writing. A panic (a bug) fails only its point.

pub mod schedule;

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};

use crate::config::ExperimentSpec;
use crate::dagger::{IterationRecord, Status};
use crate::trial::ReferenceResult;

pub use schedule::{panic_message, run_points, run_points_cached, run_points_with, RunOptions};

/// A point that failed while running: a job panicked (a bug). Nothing of it was kept.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("panicked: {message}")]
pub struct PointFailed {
    /// The panic's message.
    pub message: String,
}

/// Runs one experiment on the current rayon pool ([`schedule`] with one point), ticking
/// `bar` once per DAgger iteration; with `keep_trajectories` the result holds every
/// trajectory collected on the true system (`dad run --save-trajectories`).
///
/// # Errors
/// [`PointFailed`] when a job panicked.
pub fn run(
    spec: &ExperimentSpec,
    bar: &ProgressBar,
    keep_trajectories: bool,
) -> Result<RunResult, PointFailed> {
    let experts = crate::trial::ExpertCache::new();
    let options = RunOptions {
        experts: &experts,
        keep_trajectories,
    };
    let result = std::sync::Mutex::new(None);
    let failed = schedule::run_points_with(&[spec], bar, options, |_, r| {
        *result
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(r);
        Ok::<(), std::convert::Infallible>(())
    })
    .unwrap_or_else(|never| match never {});
    if let Some((_, failure)) = failed.into_iter().next() {
        return Err(failure);
    }
    result
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .ok_or_else(|| PointFailed {
            message: "the point finished without a result".into(),
        })
}

/// Everything a run produces.
pub struct RunResult {
    /// Rows for every (trial, method, iteration), references included (one row per
    /// iteration, constant), sorted by method order, trial, iteration.
    pub records: Vec<IterationRecord>,
    /// Method and reference names in output order.
    pub methods: Vec<String>,
    /// Why the expert is missing, if it is.
    pub expert_error: Option<crate::trial::ExpertError>,
    /// How the expert's optimisation ended ([`crate::trial::Shared::expert_note`]), if there is a note.
    pub expert_note: Option<String>,
    /// The task's cost cap: the cost of a failed roll-out and the cap on any roll-out.
    pub cost_cap: f64,
    /// Trajectories collected on the true system: (trial, method, iteration, trajectory),
    /// per trial the shared initial data (method [`crate::trajio::RUN_INITIAL`]) and test
    /// trajectories ([`crate::trajio::RUN_TEST`]), both iteration 0, then each method's roll-outs with the iteration
    /// whose data set first holds them. Empty unless asked for ([`RunOptions`]).
    pub trajectories: Vec<(u32, String, usize, crate::data::Trajectory)>,
}

/// A progress bar over trials × methods × iterations on stderr, hidden when `quiet` or
/// when stderr is not a terminal.
pub fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {pos}/{len} iterations (eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// One trial's reference results.
pub type TrialReferences = (u32, Vec<ReferenceResult>);

/// Builds a [`RunResult`] from the DAgger rows of every (trial, method) of `spec`: adds the
/// reference rows (constant across iterations) and sorts by method order, trial,
/// iteration, so the result does not depend on the order the jobs finished in. The
/// expert's note is left empty for the caller to fill in.
pub fn assemble(
    spec: &ExperimentSpec,
    mut records: Vec<IterationRecord>,
    references: &[TrialReferences],
    expert_error: Option<crate::trial::ExpertError>,
) -> RunResult {
    let e = &spec.config.experiment;
    let mut methods: Vec<String> = e.methods.iter().map(|m| m.as_str().to_string()).collect();
    for r in &e.references {
        methods.push(r.as_str().to_string());
    }
    for (trial, refs) in references {
        for r in refs {
            let (cost, failed, n) = (r.cost, r.failed, e.eval_rollouts);
            for k in 0..e.iterations {
                records.push(IterationRecord {
                    trial: *trial,
                    method: r.reference.as_str().to_string(),
                    iteration: k,
                    cost,
                    best_cost: cost,
                    fresh_cost: r.fresh_cost,
                    stable_fraction: if cost.is_nan() {
                        f64::NAN
                    } else {
                        (n - failed.min(n)) as f64 / n as f64
                    },
                    validation_error: f64::NAN,
                    test_error: f64::NAN,
                    dataset_size: 0,
                    status: if cost.is_nan() {
                        Status::Unavailable
                    } else if failed > 0 {
                        Status::Crashed
                    } else {
                        Status::Ok
                    },
                    seconds: 0.0,
                });
            }
        }
    }
    let order = |name: &str| methods.iter().position(|m| m == name).unwrap_or(usize::MAX);
    records.sort_by(|a, b| {
        (order(&a.method), a.trial, a.iteration).cmp(&(order(&b.method), b.trial, b.iteration))
    });
    RunResult {
        records,
        methods,
        expert_error,
        expert_note: None,
        cost_cap: spec.task.cost_cap,
        trajectories: Vec::new(),
    }
}

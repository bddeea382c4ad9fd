//! Runs an experiment: the expert once, each trial's shared data, then every
//! (trial, method) DAgger run in parallel on one rayon pool, with a progress bar. Results
//! do not depend on the number of threads: every stream is seeded per (trial, purpose) and
//! rows are sorted before writing.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::config::ExperimentSpec;
use crate::dagger::{self, IterationRecord, Status};
use crate::trajio::{RUN_INITIAL, RUN_TEST};
use crate::trial::{ReferenceResult, Shared, TrialData};

/// Everything a run produces.
pub struct RunResult {
    /// Rows for every (trial, method, iteration), references included (one row per
    /// iteration, constant), sorted by method order, trial, iteration.
    pub records: Vec<IterationRecord>,
    /// Method and reference names in output order.
    pub methods: Vec<String>,
    /// Why the expert is missing, if it is.
    pub expert_error: Option<String>,
    /// How the expert's optimisation ended ([`Shared::expert_note`]), if there is a note.
    pub expert_note: Option<String>,
    /// The task's cost cap: the cost of a failed roll-out and the cap on any roll-out.
    pub cost_cap: f64,
    /// Trajectories collected on the true system: (trial, method, iteration, trajectory),
    /// per trial the shared initial data (method [`RUN_INITIAL`]) and test trajectories
    /// ([`RUN_TEST`]), both iteration 0, then each method's roll-outs with the iteration
    /// whose data set first holds them. Empty unless asked for ([`run`]).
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

/// Runs `spec` on the current rayon pool, ticking `bar` once per DAgger iteration; with
/// `keep_trajectories` the result holds every trajectory collected on the true system
/// (`dad run --save-trajectories`), otherwise none.
pub fn run(spec: &ExperimentSpec, bar: &ProgressBar, keep_trajectories: bool) -> RunResult {
    faer::set_global_parallelism(faer::Par::Seq);
    let e = &spec.config.experiment;
    let tick = || bar.inc(1);
    // One task per trial; inside it the methods advance in lockstep (fits in parallel) and
    // share the iterations where their models are bit-identical.
    let loops = |shared: &Shared| {
        (0..e.trials as u32)
            .into_par_iter()
            .map(|t| {
                let data = TrialData::build_data(spec, shared, t);
                let runs = dagger::run_methods(spec, shared, &data, &e.methods, &tick).runs;
                (data, runs)
            })
            .collect::<Vec<_>>()
    };
    // When only the reference rows need the expert, it is built alongside the loops (its
    // serial forward passes no longer hold up the trials).
    let (shared, done) = if Shared::loops_need_expert(spec) {
        let shared = Shared::build(spec);
        let done = loops(&shared);
        (shared, done)
    } else {
        let early = Shared::without_expert(spec);
        rayon::join(|| Shared::build(spec), || loops(&early))
    };
    let (mut trials, per_trial_runs): (Vec<TrialData>, Vec<_>) = done.into_iter().unzip();
    trials.par_iter_mut().for_each(|d| {
        d.references = crate::trial::reference_results(spec, &shared, d.trial);
    });
    let jobs: Vec<(usize, usize)> = (0..trials.len())
        .flat_map(|t| (0..e.methods.len()).map(move |m| (t, m)))
        .collect();
    let runs = per_trial_runs.into_iter().flatten().map(|(rows, got)| {
        let got: Vec<(usize, crate::data::Trajectory)> = got
            .into_iter()
            .map(|c| (c.iteration, c.trajectory))
            .collect();
        (rows, got)
    });
    // What was collected on the true system (`dad run --save-trajectories`): per trial,
    // the shared initial and test data, then each method's roll-outs.
    // Moved, not copied: only `--save-trajectories` keeps them.
    let mut trajectories = Vec::new();
    let mut records: Vec<IterationRecord> = Vec::new();
    let mut per_trial: Vec<Vec<(usize, Collected)>> = trials.iter().map(|_| Vec::new()).collect();
    for (&(t, m), (rows, got)) in jobs.iter().zip(runs) {
        records.extend(rows);
        if keep_trajectories {
            per_trial[t].push((m, got));
        }
    }
    if keep_trajectories {
        for (data, runs) in trials.iter().zip(per_trial) {
            for (name, set) in [(RUN_INITIAL, &data.initial), (RUN_TEST, &data.test)] {
                let rows = set
                    .iter()
                    .map(|tr| (data.trial, name.to_string(), 0, tr.clone()));
                trajectories.extend(rows);
            }
            for (m, got) in runs {
                let method = e.methods[m].as_str();
                let rows = got
                    .into_iter()
                    .map(|(k, tr)| (data.trial, method.to_string(), k, tr));
                trajectories.extend(rows);
            }
        }
    }
    bar.finish_and_clear();
    let references: Vec<TrialReferences> = trials
        .iter()
        .map(|d| (d.trial, d.references.clone()))
        .collect();
    let expert_note = shared.expert_note.clone();
    let mut result = assemble(spec, records, &references, shared.expert.err());
    result.expert_note = expert_note;
    result.trajectories = trajectories;
    result
}

/// One method's roll-outs of one trial, each with the iteration whose data set first holds it.
type Collected = Vec<(usize, crate::data::Trajectory)>;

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
    expert_error: Option<String>,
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

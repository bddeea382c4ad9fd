//! DAgger system identification (§2.2, Fig. 1 left) for one trial of one method:
//! (1) execute the latest policy, (2) aggregate its trajectories plus a constant number of
//! exploration roll-outs, (3) learn a model through the one [`crate::dad::Fitter`] — plain (`dagger`),
//! plain on DaD's training share (`dagger_half`, the split's null control) or with DaD
//! (`dagger+dad`), (4) optimise a new policy on it, (5) evaluate it on the true system and
//! track the best; the best-so-far policy is also scored on fresh roll-outs that no
//! selection has seen.
//!
//! The methods of a trial advance in lockstep ([`run_methods`]): iteration k fits every
//! method, then methods whose loops are in the same state — the same models at every
//! iteration so far, so the same data, policies and best-so-far — and whose new models are
//! bit-identical share steps (4) and (5) and the collection: the streams do not depend on
//! the method, so the shared result is the one each would compute alone (`dagger+dad`
//! whose DaD returned its initial model is `dagger_half`'s iteration, exactly).

mod status;
mod step;

use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;

use crate::config::{ExperimentSpec, Method};
use crate::control::Policy;
use crate::data::Trajectory;
use crate::trial::{Shared, TrialData};
pub use status::Status;
use step::{Context, Fitted, Step};

/// One row of trials.csv.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationRecord {
    /// Trial index.
    pub trial: u32,
    /// `dagger`, `dagger_half`, `dagger+dad`, `expert` or `zero`.
    pub method: String,
    /// DAgger iteration (0 = the policy learned from the initial data).
    pub iteration: usize,
    /// Mean evaluation cost of this iteration's policy.
    pub cost: f64,
    /// Best cost so far (what the algorithm returns), on the evaluation roll-outs that
    /// chose it (optimistic).
    pub best_cost: f64,
    /// The best-so-far policy's mean cost on fresh roll-outs (stream `FreshEval`, the same
    /// for every method and iteration of a trial) that no selection has seen; the cap when
    /// no policy was returned yet.
    pub fresh_cost: f64,
    /// Share of this iteration's evaluation roll-outs that neither crashed nor diverged
    /// (0 when no policy could be built).
    pub stable_fraction: f64,
    /// Multi-step error of this iteration's model on its training trajectories (DaD's
    /// selection criterion; the same trajectories for both methods).
    pub validation_error: f64,
    /// Multi-step error on the trial's held-out test trajectories.
    pub test_error: f64,
    /// Training pairs (real transitions) behind the model.
    pub dataset_size: usize,
    /// `ok`, `crashed` (an evaluation roll-out failed), `diverged` (the model's roll-out
    /// blew up), or a short reason of a failed fit or synthesis.
    pub status: Status,
    /// Wall-clock seconds of this iteration.
    pub seconds: f64,
}

/// Runs DAgger for `method` on the trial's shared data; `tick` is called after each iteration.
pub fn run(
    spec: &ExperimentSpec,
    shared: &Shared,
    data: &TrialData,
    method: Method,
    tick: &(dyn Fn() + Sync),
) -> Vec<IterationRecord> {
    run_collecting(spec, shared, data, method, tick).0
}

/// As [`run`], also returning the roll-outs the loop collected on the true system, each
/// with the iteration whose data set first holds it (`dad run --save-trajectories`).
pub fn run_collecting(
    spec: &ExperimentSpec,
    shared: &Shared,
    data: &TrialData,
    method: Method,
    tick: &(dyn Fn() + Sync),
) -> (Vec<IterationRecord>, Vec<(usize, Trajectory)>) {
    let (records, collected) = run_labelled(spec, shared, data, method, tick);
    let collected = collected
        .into_iter()
        .map(|c| (c.iteration, c.trajectory))
        .collect();
    (records, collected)
}

/// A roll-out a DAgger loop added to its data set.
pub struct Collected {
    /// The iteration whose data set first holds it.
    pub iteration: usize,
    /// True when a learned policy drove it (the policy's own roll-outs, and ε-random ones
    /// once there is a learned policy); false for exploration.
    pub closed_loop: bool,
    /// The roll-out.
    pub trajectory: Trajectory,
}

/// As [`run_collecting`], with each roll-out's [`Collected::closed_loop`] label.
pub fn run_labelled(
    spec: &ExperimentSpec,
    shared: &Shared,
    data: &TrialData,
    method: Method,
    tick: &(dyn Fn() + Sync),
) -> (Vec<IterationRecord>, Vec<Collected>) {
    let mut runs = run_methods(spec, shared, data, &[method], tick).runs;
    runs.pop().unwrap_or_default()
}

/// Every method's DAgger loop of one trial, advanced in lockstep.
pub struct TrialRuns {
    /// Per method, in the order asked: its rows and collected roll-outs (as
    /// [`run_labelled`] returns them).
    pub runs: Vec<(Vec<IterationRecord>, Vec<Collected>)>,
    /// Method iterations that took another method's plan, evaluation and roll-outs
    /// instead of computing them.
    pub reused: usize,
}

/// One method's loop between iterations.
struct Loop {
    method: Method,
    trajectories: Vec<Trajectory>,
    /// Per trajectory: driven by a learned policy (`dad.sources`); the initial data is not.
    closed_loop: Vec<bool>,
    /// The iteration whose data set first holds each roll-out appended after the initial
    /// data; the roll-outs themselves are moved out of the data set at the end, not copied.
    labels: Vec<usize>,
    best: f64,
    /// The fresh-roll-out cost of the best-so-far policy, once there is one.
    returned: Option<f64>,
    current: Option<Arc<dyn Policy>>,
    records: Vec<IterationRecord>,
    /// Loops with the same group had the same model at every iteration so far, so they are
    /// in the same state.
    group: usize,
}

/// Runs DAgger for every method of `methods` on the trial's shared data; `tick` is called
/// after each method's iteration. The rows and roll-outs are those of [`run_labelled`]
/// for each method alone, bit for bit (`seconds` aside).
pub fn run_methods(
    spec: &ExperimentSpec,
    shared: &Shared,
    data: &TrialData,
    methods: &[Method],
    tick: &(dyn Fn() + Sync),
) -> TrialRuns {
    let e = &spec.config.experiment;
    let ctx = Context {
        spec,
        shared,
        trial: data.trial,
        test: &data.test,
    };
    let mut loops: Vec<Loop> = methods
        .iter()
        .map(|&method| Loop {
            method,
            trajectories: data.initial.clone(),
            closed_loop: vec![false; data.initial.len()],
            labels: Vec::new(),
            best: f64::INFINITY,
            returned: None,
            current: None,
            records: Vec::with_capacity(e.iterations),
            group: 0,
        })
        .collect();
    let mut reused = 0;
    for k in 0..e.iterations {
        let fits: Vec<(Fitted, f64)> = loops
            .par_iter()
            .map(|l| {
                let started = Instant::now();
                let f = ctx.fit(l.method, &l.trajectories, &l.closed_loop, k);
                (f, started.elapsed().as_secs_f64())
            })
            .collect();
        // Groups of loops in the same state with bit-identical models: (leader, members).
        let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
        for (i, (fit, _)) in fits.iter().enumerate() {
            let same = groups.iter_mut().find(|(lead, _)| {
                loops[*lead].group == loops[i].group && same_model(&fits[*lead].0, fit)
            });
            match same {
                Some((_, members)) => members.push(i),
                None => groups.push((i, vec![i])),
            }
        }
        let steps: Vec<(Step, f64)> = groups
            .par_iter()
            .map(|(lead, members)| {
                let started = Instant::now();
                let plain_error = members.iter().any(|&i| fits[i].0.own_error().is_none());
                let l = &loops[*lead];
                let state = step::State {
                    trajectories: &l.trajectories,
                    best: l.best,
                    returned: l.returned,
                    current: l.current.as_ref(),
                };
                let s = ctx.step(k, &state, &fits[*lead].0, plain_error);
                (s, started.elapsed().as_secs_f64())
            })
            .collect();
        for (g, ((_, members), (s, seconds))) in groups.iter().zip(&steps).enumerate() {
            reused += members.len() - 1;
            for &i in members {
                let (fit, fit_seconds) = &fits[i];
                loops[i].apply(&ctx, k, s, fit, fit_seconds + seconds);
                loops[i].group = g;
                tick();
            }
        }
    }
    let runs = loops.into_iter().map(Loop::finish).collect();
    TrialRuns { runs, reused }
}

/// True when both fits gave models and the models are bit-identical.
fn same_model(a: &Fitted, b: &Fitted) -> bool {
    match (a.model(), b.model()) {
        (Some(a), Some(b)) => Arc::ptr_eq(a, b) || a.bit_identical(b.as_ref()),
        _ => false,
    }
}

impl Loop {
    /// Records iteration `k` from its group's step and this loop's own fit, and appends the
    /// step's roll-outs.
    fn apply(&mut self, ctx: &Context<'_>, k: usize, s: &Step, fit: &Fitted, seconds: f64) {
        let transitions: usize = self.trajectories.iter().map(Trajectory::len).sum();
        if let Some(fresh) = s.fresh {
            self.returned = Some(fresh);
        }
        if let Some(p) = &s.policy {
            self.current = Some(p.clone());
        }
        self.best = self.best.min(s.cost);
        let validation_error = match fit {
            Fitted::Failed(_) => f64::NAN,
            _ => fit.own_error().unwrap_or(s.plain_validation_error),
        };
        self.records.push(IterationRecord {
            trial: ctx.trial,
            method: self.method.as_str().to_string(),
            iteration: k,
            cost: s.cost,
            best_cost: self.best,
            fresh_cost: self.returned.unwrap_or(ctx.spec.task.cost_cap),
            stable_fraction: s.stable,
            validation_error,
            test_error: s.test_error,
            dataset_size: transitions,
            status: s.status.clone(),
            seconds,
        });
        for (tr, closed) in &s.collected {
            self.trajectories.push(tr.clone());
            self.closed_loop.push(*closed);
            self.labels.push(k + 1);
        }
    }

    /// The rows and the roll-outs appended after the initial data, with their labels.
    fn finish(self) -> (Vec<IterationRecord>, Vec<Collected>) {
        let initial = self.trajectories.len() - self.labels.len();
        let collected = self
            .labels
            .into_iter()
            .zip(self.closed_loop.into_iter().skip(initial))
            .zip(self.trajectories.into_iter().skip(initial))
            .map(|((iteration, closed_loop), trajectory)| Collected {
                iteration,
                closed_loop,
                trajectory,
            })
            .collect();
        (self.records, collected)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{load_str, validate::validate};

    /// Rows without the timing column, bit for bit.
    fn bits(rows: &[IterationRecord]) -> Vec<(String, Vec<u64>, usize, Status)> {
        rows.iter()
            .map(|r| {
                let v = [
                    r.cost,
                    r.best_cost,
                    r.fresh_cost,
                    r.stable_fraction,
                    r.validation_error,
                    r.test_error,
                ];
                let v = v.iter().map(|x| x.to_bits()).collect();
                (r.method.clone(), v, r.dataset_size, r.status.clone())
            })
            .collect()
    }

    #[test]
    fn lockstep_methods_share_iterations_and_give_the_bits_of_each_method_alone() {
        // A small cartpole (coarse sub-steps, short horizon): DaD often returns its initial
        // model there, which is `dagger_half`'s.
        let text = "[experiment]\ntrials = 1\niterations = 4\neval_rollouts = 2\n\
                    initial_rollouts = 4\nmethods = [\"dagger\", \"dagger_half\", \"dagger+dad\"]\n\
                    [system.cartpole]\nmax_substep = 0.01\n[task]\nhorizon = 20\n\
                    nominal = { swing_steps = 10 }\n[controller.ilqr]\nmax_iterations = 5\n\
                    expert_max_iterations = 5\n[dad]\niterations = 3\n";
        let (config, source) = load_str("t.toml", text, &[]).unwrap();
        let spec = validate(config, &source).unwrap();
        let shared = Shared::build(&spec);
        let data = TrialData::build(&spec, &shared, 0);
        let methods = spec.config.experiment.methods.clone();
        let together = run_methods(&spec, &shared, &data, &methods, &|| ());
        assert!(together.reused > 0, "no iteration was shared");
        for (m, (rows, collected)) in methods.iter().zip(&together.runs) {
            let (alone, alone_collected) = run_labelled(&spec, &shared, &data, *m, &|| ());
            assert_eq!(bits(rows), bits(&alone), "{m:?}");
            let trs = |c: &[Collected]| {
                c.iter()
                    .map(|c| (c.iteration, c.closed_loop, c.trajectory.clone()))
                    .collect::<Vec<_>>()
            };
            assert_eq!(trs(collected), trs(&alone_collected), "{m:?}");
        }
    }
}

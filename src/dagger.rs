//! DAgger system identification (§2.2, Fig. 1 left) for one trial of one method:
//! (1) execute the latest policy, (2) aggregate its trajectories plus a constant number of
//! exploration roll-outs, (3) learn a model through the one [`Fitter`] — plain (`dagger`),
//! plain on DaD's training share (`dagger_half`, the split's null control) or with DaD
//! (`dagger+dad`), (4) optimise a new policy on it, (5) evaluate it on the true system and
//! track the best; the best-so-far policy is also scored on fresh roll-outs that no
//! selection has seen.

use std::sync::Arc;
use std::time::Instant;

use crate::config::{ExperimentSpec, Method};
use crate::dad::{learner_seed, multistep_error, ErrorMetric, Fitter, Validation};
use crate::data::Trajectory;
use crate::rng::{stream, Purpose};
use crate::rollout::{collect, evaluate};
use crate::trial::{Shared, TrialData};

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
    pub status: String,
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
    // The iteration whose data set first holds each roll-out appended after the initial
    // data; the roll-outs themselves are moved out of the data set at the end, not copied.
    let mut labels: Vec<usize> = Vec::new();
    // Per trajectory: driven by a learned policy (`dad.sources`); the initial data is not.
    let mut closed_loop: Vec<bool> = vec![false; data.initial.len()];
    let e = &spec.config.experiment;
    let (sys, task, seed, trial) = (spec.system.as_ref(), &spec.task, e.seed, data.trial);
    let project = |x: &mut [f64]| sys.project(x);
    let mut trajectories: Vec<Trajectory> = data.initial.clone();
    let mut best = f64::INFINITY;
    // The fresh-roll-out cost of the best-so-far policy, once there is one.
    let mut returned: Option<f64> = None;
    let mut records = Vec::with_capacity(e.iterations);
    let mut current: Option<Arc<dyn crate::control::Policy>> = None;
    for k in 0..e.iterations {
        let started = Instant::now();
        let transitions: usize = trajectories.iter().map(Trajectory::len).sum();
        let mut rng = stream(seed, trial, Purpose::Dad, k as u32);
        let fitter = Fitter {
            learner: spec.learner.as_ref(),
            dad: &spec.config.dad,
            project: &project,
        };
        let fitted = fitter
            .fit_labelled(
                method.fit_kind(),
                &trajectories,
                Some(&closed_loop),
                learner_seed(seed, trial, k),
                &mut rng,
            )
            .map_err(|e| e.to_string())
            .map(|f| {
                // The multi-step error on every trajectory collected so far (the same set for
                // every method); DaD measured it already when it selected on all of them.
                let dad = &spec.config.dad;
                let err = match &f.dad {
                    Some(r)
                        if dad.validation() == Validation::Train
                            && dad.selection_error() == ErrorMetric::Aligned =>
                    {
                        r.validation_error
                    }
                    _ => multistep_error(f.model.as_ref(), &trajectories, &project),
                };
                (f.model, err)
            });
        let n_eval = e.eval_rollouts;
        let (cost, status, validation_error, test_error, stable) = match fitted {
            Err(msg) => (
                task.cost_cap,
                format!("fit_failed: {msg}"),
                f64::NAN,
                f64::NAN,
                0.0,
            ),
            Ok((model, val_err)) => {
                let test_err = multistep_error(model.as_ref(), &data.test, &project);
                match spec.controller.synthesize(model.as_ref(), sys, task) {
                    Err(err) => {
                        let status = match err {
                            crate::control::ControlError::Diverged(_) => "diverged".to_string(),
                            other => other.to_string(),
                        };
                        (task.cost_cap, status, val_err, test_err, 0.0)
                    }
                    Ok(policy) => {
                        let policy: Arc<dyn crate::control::Policy> = Arc::from(policy);
                        let score = |purpose| {
                            evaluate(sys, policy.as_ref(), task, n_eval, seed, trial, purpose)
                        };
                        let (cost, failures) = score(Purpose::Eval);
                        // A new best-so-far policy (ties keep the earlier one; any policy
                        // beats none): score it on the fresh roll-outs.
                        if cost < best || (returned.is_none() && cost <= best) {
                            returned = Some(score(Purpose::FreshEval).0);
                        }
                        current = Some(policy);
                        let status = if failures > 0 { "crashed" } else { "ok" };
                        let stable = (n_eval - failures) as f64 / n_eval as f64;
                        (cost, status.to_string(), val_err, test_err, stable)
                    }
                }
            }
        };
        best = best.min(cost);
        records.push(IterationRecord {
            trial,
            method: method.as_str().to_string(),
            iteration: k,
            cost,
            best_cost: best,
            fresh_cost: returned.unwrap_or(task.cost_cap),
            stable_fraction: stable,
            validation_error,
            test_error,
            dataset_size: transitions,
            status: status.split_whitespace().collect::<Vec<_>>().join(" "),
            seconds: started.elapsed().as_secs_f64(),
        });
        // Aggregate: roll-outs of the new policy, plus the constant share of exploration.
        if k + 1 < e.iterations {
            let base = (k as u32) * 1000;
            let before = trajectories.len();
            let fallback = shared.explore.as_ref().unwrap_or(&shared.random);
            let policy = current.as_ref().unwrap_or(fallback);
            trajectories.extend(collect(
                sys,
                policy.as_ref(),
                task,
                e.policy_rollouts,
                seed,
                trial,
                Purpose::Collect,
                base,
            ));
            closed_loop.resize(trajectories.len(), current.is_some());
            let (explore, explore_learned) = match &spec.config.exploration {
                crate::control::explore::ExplorationConfig::EpsRandom(_) => (
                    spec.config.exploration.build(
                        spec.system.clone(),
                        shared.expert.as_ref().ok().cloned(),
                        current.clone(),
                    ),
                    current.is_some(),
                ),
                _ => (shared.explore.clone(), false),
            };
            // Without exploration (Fig. 6b) the same number of roll-outs come from the policy.
            let explore_learned = if explore.is_some() {
                explore_learned
            } else {
                current.is_some()
            };
            let explore = explore.unwrap_or_else(|| policy.clone());
            let at = trajectories.len();
            trajectories.extend(collect(
                sys,
                explore.as_ref(),
                task,
                e.explore_rollouts,
                seed,
                trial,
                Purpose::Explore,
                base,
            ));
            debug_assert_eq!(closed_loop.len(), at);
            closed_loop.resize(trajectories.len(), explore_learned);
            labels.extend(std::iter::repeat_n(k + 1, trajectories.len() - before));
        }
        tick();
    }
    let initial = trajectories.len() - labels.len();
    let collected = labels
        .into_iter()
        .zip(closed_loop.into_iter().skip(initial))
        .zip(trajectories.into_iter().skip(initial))
        .map(|((iteration, closed_loop), trajectory)| Collected {
            iteration,
            closed_loop,
            trajectory,
        })
        .collect();
    (records, collected)
}

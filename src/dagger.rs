//! DAgger system identification (§2.2, Fig. 1 left) for one trial of one method:
//! (1) execute the latest policy, (2) aggregate its trajectories plus a constant number of
//! exploration roll-outs, (3) learn a model — plain (`dagger`) or with DaD (`dagger+dad`),
//! (4) optimise a new policy on it, (5) evaluate it on the true system and track the best.

use std::sync::Arc;
use std::time::Instant;

use crate::config::{ExperimentSpec, Method};
use crate::dad::{multistep_error, Validation};
use crate::data::{PairSet, Trajectory};
use crate::learn::Model;
use crate::rng::{stream, Purpose};
use crate::rollout::{collect, evaluate};
use crate::trial::{Shared, TrialData};

/// One row of trials.csv.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationRecord {
    /// Trial index.
    pub trial: u32,
    /// `dagger`, `dagger+dad`, `expert` or `zero`.
    pub method: String,
    /// DAgger iteration (0 = the policy learned from the initial data).
    pub iteration: usize,
    /// Mean evaluation cost of this iteration's policy.
    pub cost: f64,
    /// Best cost so far (what the algorithm returns).
    pub best_cost: f64,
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

/// The learner's seed (RFF features) at DAgger iteration `k` of `trial`: the same for both
/// methods, so they draw the same features from the same data.
pub fn learner_seed(seed: u64, trial: u32, k: usize) -> u64 {
    seed ^ ((trial as u64) << 32) ^ (k as u64).wrapping_mul(0x9e37_79b9)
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
    // The iteration whose data set first holds each roll-out appended after the initial
    // data; the roll-outs themselves are moved out of the data set at the end, not copied.
    let mut labels: Vec<usize> = Vec::new();
    let e = &spec.config.experiment;
    let (sys, task, seed, trial) = (spec.system.as_ref(), &spec.task, e.seed, data.trial);
    let project = |x: &mut [f64]| sys.project(x);
    let mut trajectories: Vec<Trajectory> = data.initial.clone();
    let mut best = f64::INFINITY;
    let mut records = Vec::with_capacity(e.iterations);
    let mut current: Option<Arc<dyn crate::control::Policy>> = None;
    for k in 0..e.iterations {
        let started = Instant::now();
        let transitions: usize = trajectories.iter().map(Trajectory::len).sum();
        let learner_seed = learner_seed(seed, trial, k);
        let fitted: Result<(Arc<dyn Model>, f64), String> = match method {
            Method::Dagger => spec
                .learner
                .fit(
                    &PairSet::from_trajectories(
                        sys.observed_dim(),
                        sys.control_dim(),
                        &trajectories,
                    ),
                    learner_seed,
                )
                .map_err(|e| e.to_string())
                .map(|m| {
                    let m: Arc<dyn Model> = m.into();
                    let err = multistep_error(m.as_ref(), &trajectories, &project);
                    (m, err)
                }),
            Method::DaggerDad => {
                let mut rng = stream(seed, trial, Purpose::Dad, k as u32);
                let held;
                let (train, val): (&[Trajectory], &[Trajectory]) = match spec.config.dad.validation
                {
                    Validation::Train => (&trajectories, &trajectories),
                    Validation::Holdout => {
                        held = holdout_split(
                            &trajectories,
                            spec.config.dad.validation_fraction,
                            &mut rng,
                        );
                        (&held.0, &held.1)
                    }
                };
                spec.config
                    .dad
                    .run(
                        spec.learner.as_ref(),
                        train,
                        val,
                        &project,
                        learner_seed,
                        &mut rng,
                    )
                    .map_err(|e| e.to_string())
                    .map(|r| {
                        // With `train` validation DaD already measured this very error.
                        let err = match spec.config.dad.validation {
                            Validation::Train => r.validation_error,
                            Validation::Holdout => {
                                multistep_error(r.model.as_ref(), &trajectories, &project)
                            }
                        };
                        (r.model, err)
                    })
            }
        };
        let (cost, status, validation_error, test_error) = match fitted {
            Err(msg) => (
                task.cost_cap,
                format!("fit_failed: {msg}"),
                f64::NAN,
                f64::NAN,
            ),
            Ok((model, val_err)) => {
                let test_err = multistep_error(model.as_ref(), &data.test, &project);
                match spec.controller.synthesize(model.as_ref(), sys, task) {
                    Err(err) => {
                        let status = match err {
                            crate::control::ControlError::Diverged(_) => "diverged".to_string(),
                            other => other.to_string(),
                        };
                        (task.cost_cap, status, val_err, test_err)
                    }
                    Ok(policy) => {
                        let policy: Arc<dyn crate::control::Policy> = Arc::from(policy);
                        let (cost, failures) =
                            evaluate(sys, policy.as_ref(), task, e.eval_rollouts, seed, trial);
                        current = Some(policy);
                        let status = if failures > 0 { "crashed" } else { "ok" };
                        (cost, status.to_string(), val_err, test_err)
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
            let explore = match &spec.config.exploration {
                crate::control::explore::ExplorationConfig::EpsRandom(_) => {
                    spec.config.exploration.build(
                        spec.system.clone(),
                        shared.expert.as_ref().ok().cloned(),
                        current.clone(),
                    )
                }
                _ => shared.explore.clone(),
            };
            // Without exploration (Fig. 6b) the same number of roll-outs come from the policy.
            let explore = explore.unwrap_or_else(|| policy.clone());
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
            labels.extend(std::iter::repeat_n(k + 1, trajectories.len() - before));
        }
        tick();
    }
    let initial = trajectories.len() - labels.len();
    let collected = labels
        .into_iter()
        .zip(trajectories.into_iter().skip(initial))
        .collect();
    (records, collected)
}

/// `validation = "holdout"`: a seeded share `fraction` of the trajectories (at least one, and
/// at least one left to train on) is held out of DaD's fit to select its model.
fn holdout_split(
    trajectories: &[Trajectory],
    fraction: f64,
    rng: &mut crate::rng::TrialRng,
) -> (Vec<Trajectory>, Vec<Trajectory>) {
    let n = trajectories.len();
    if n < 2 {
        return (trajectories.to_vec(), trajectories.to_vec());
    }
    let k = ((n as f64 * fraction).round() as usize).clamp(1, n - 1);
    let held: std::collections::BTreeSet<usize> =
        rand::seq::index::sample(rng, n, k).into_iter().collect();
    let (val, train): (Vec<_>, Vec<_>) = trajectories
        .iter()
        .enumerate()
        .partition(|(i, _)| held.contains(i));
    let strip = |v: Vec<(usize, &Trajectory)>| v.into_iter().map(|(_, t)| t.clone()).collect();
    (strip(train), strip(val))
}

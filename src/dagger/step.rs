//! One DAgger iteration split in two: the fit (3), which is each method's own, and the
//! rest — synthesis (4), evaluation (5), the best-so-far's fresh score and the roll-outs
//! aggregated for the next iteration (1, 2) — which depends only on the loop's state and
//! the model, so loops in the same state with bit-identical models share one [`Step`].

use std::sync::Arc;

use super::Status;
use crate::config::{ExperimentSpec, Method};
use crate::control::{ControlError, Policy};
use crate::dad::{learner_seed, multistep_error, ErrorMetric, Fitter, Validation};
use crate::data::Trajectory;
use crate::learn::Model;
use crate::rng::{stream, Purpose};
use crate::rollout::{evaluate, score, trajectories, Batch};
use crate::trial::Shared;

/// What every iteration of a trial's loops reads.
pub(super) struct Context<'a> {
    pub spec: &'a ExperimentSpec,
    pub shared: &'a Shared,
    pub trial: u32,
    /// The trial's held-out test trajectories.
    pub test: &'a [Trajectory],
}

/// A method's fit at one iteration.
pub(super) enum Fitted {
    /// The model, with DaD's multi-step error on every training trajectory when DaD
    /// measured it already (validation on the training set, aligned selection).
    Model(Arc<dyn Model>, Option<f64>),
    /// Why the fit failed.
    Failed(String),
}

impl Fitted {
    /// The model, if the fit succeeded.
    pub fn model(&self) -> Option<&Arc<dyn Model>> {
        match self {
            Fitted::Model(m, _) => Some(m),
            Fitted::Failed(_) => None,
        }
    }
    /// The validation error the fit measured itself, if any.
    pub fn own_error(&self) -> Option<f64> {
        match self {
            Fitted::Model(_, e) => *e,
            Fitted::Failed(_) => None,
        }
    }
}

/// The state a [`Step`] depends on: the loop's data, best-so-far and current policy.
pub(super) struct State<'a> {
    pub trajectories: &'a [Trajectory],
    pub best: f64,
    pub returned: Option<f64>,
    pub current: Option<&'a Arc<dyn Policy>>,
}

/// The rest of an iteration after the fit.
pub(super) struct Step {
    /// Mean evaluation cost (the cap when no policy was built).
    pub cost: f64,
    /// `ok`, `crashed`, `diverged` or why the fit or the synthesis failed.
    pub status: Status,
    /// Multi-step error on the test trajectories (NaN without a model).
    pub test_error: f64,
    /// Multi-step error on the loop's trajectories, when asked for (else NaN).
    pub plain_validation_error: f64,
    /// Share of evaluation roll-outs that neither crashed nor diverged.
    pub stable: f64,
    /// The fresh-roll-out cost when this policy became the best so far.
    pub fresh: Option<f64>,
    /// The synthesised policy, the loop's new current one.
    pub policy: Option<Arc<dyn Policy>>,
    /// The roll-outs aggregated for the next iteration, each with its closed-loop label.
    pub collected: Vec<(Trajectory, bool)>,
}

impl Context<'_> {
    /// DAgger step (3): `method`'s model of `trajectories` (with `closed_loop[i]` true for
    /// those a learned policy drove) at iteration `k`.
    pub fn fit(
        &self,
        method: Method,
        trajectories: &[Trajectory],
        closed_loop: &[bool],
        k: usize,
    ) -> Fitted {
        let spec = self.spec;
        let (seed, trial) = (spec.config.experiment.seed, self.trial);
        let sys = spec.system.as_ref();
        let project = |x: &mut [f64]| sys.project(x);
        let mut rng = stream(seed, trial, Purpose::Dad, k as u32);
        let fitter = Fitter {
            learner: spec.learner.as_ref(),
            dad: &spec.config.dad,
            project: Some(&project),
        };
        let fitted = fitter.fit_labelled(
            method.fit_kind(),
            trajectories,
            Some(closed_loop),
            learner_seed(seed, trial, k),
            &mut rng,
        );
        match fitted {
            Err(e) => Fitted::Failed(e.to_string()),
            Ok(f) => {
                // DaD measured the multi-step error on every trajectory collected so far
                // already when it selected on all of them, in the aligned metric.
                let dad = &spec.config.dad;
                let own = match &f.dad {
                    Some(r)
                        if dad.validation() == Validation::Train
                            && dad.selection_error() == ErrorMetric::Aligned =>
                    {
                        Some(r.validation_error)
                    }
                    _ => None,
                };
                Fitted::Model(f.model, own)
            }
        }
    }

    /// DAgger steps (4), (5) and the aggregation (1, 2) at iteration `k` from `state` with
    /// `fit`; the multi-step error on the loop's trajectories only when `plain_error`. The
    /// evaluation roll-outs and the aggregated ones run as one lockstep batch (their streams
    /// are their own, so each has the bits it has alone).
    pub fn step(&self, k: usize, state: &State<'_>, fit: &Fitted, plain_error: bool) -> Step {
        let spec = self.spec;
        let e = &spec.config.experiment;
        let (sys, task, seed, trial) = (spec.system.as_ref(), &spec.task, e.seed, self.trial);
        let project = |x: &mut [f64]| sys.project(x);
        let n_eval = e.eval_rollouts;
        let mut s = Step {
            cost: task.cost_cap,
            status: Status::Ok,
            test_error: f64::NAN,
            plain_validation_error: f64::NAN,
            stable: 0.0,
            fresh: None,
            policy: None,
            collected: Vec::new(),
        };
        match fit {
            Fitted::Failed(msg) => s.status = Status::FitFailed(msg.clone()),
            Fitted::Model(model, _) => {
                if plain_error {
                    s.plain_validation_error =
                        multistep_error(model.as_ref(), state.trajectories, Some(&project));
                }
                s.test_error = multistep_error(model.as_ref(), self.test, Some(&project));
                match spec.controller.synthesize(model.as_ref(), sys, task) {
                    Err(ControlError::Diverged(_)) => s.status = Status::Diverged,
                    Err(other) => s.status = Status::SynthesisFailed(other.to_string()),
                    Ok(policy) => s.policy = Some(Arc::from(policy)),
                }
            }
        }
        let current = s.policy.as_ref().or(state.current);
        let aggregation = (k + 1 < e.iterations).then(|| self.aggregation_policies(current));
        let mut batch = Batch::new();
        let eval = s
            .policy
            .as_ref()
            .map(|p| batch.add(p.as_ref(), n_eval, seed, trial, Purpose::Eval, 0));
        let base = (k as u32) * 1000;
        let lanes = aggregation.as_ref().map(|((p, _), (x, _))| {
            (
                batch.add(
                    p.as_ref(),
                    e.policy_rollouts,
                    seed,
                    trial,
                    Purpose::Collect,
                    base,
                ),
                batch.add(
                    x.as_ref(),
                    e.explore_rollouts,
                    seed,
                    trial,
                    Purpose::Explore,
                    base,
                ),
            )
        });
        let mut results = batch.run(sys, task);
        if let Some(((_, learned), (_, explore_learned))) = aggregation {
            if let Some((own, explore)) = lanes {
                let more = trajectories(results.drain(explore).collect());
                let mine = trajectories(results.drain(own).collect());
                s.collected = mine.into_iter().map(|t| (t, learned)).collect();
                s.collected
                    .extend(more.into_iter().map(|t| (t, explore_learned)));
            }
        }
        if let (Some(range), Some(policy)) = (eval, &s.policy) {
            let (cost, failures) = score(&results[range]);
            // A new best-so-far policy (ties keep the earlier one; any policy beats none):
            // score it on the fresh roll-outs.
            if cost < state.best || (state.returned.is_none() && cost <= state.best) {
                let fresh = evaluate(
                    sys,
                    policy.as_ref(),
                    task,
                    n_eval,
                    seed,
                    trial,
                    Purpose::FreshEval,
                );
                s.fresh = Some(fresh.0);
            }
            s.cost = cost;
            s.status = if failures > 0 {
                Status::Crashed
            } else {
                Status::Ok
            };
            s.stable = (n_eval - failures) as f64 / n_eval as f64;
        }
        s
    }

    /// The policies of the aggregation with their closed-loop labels: the new policy
    /// (`current`; the fallback exploration policy before there is one) for its own
    /// roll-outs, and the exploration policy (the policy itself without exploration).
    #[allow(clippy::type_complexity)]
    fn aggregation_policies(
        &self,
        current: Option<&Arc<dyn Policy>>,
    ) -> ((Arc<dyn Policy>, bool), (Arc<dyn Policy>, bool)) {
        let spec = self.spec;
        let shared = self.shared;
        let fallback = shared.explore.as_ref().unwrap_or(&shared.random);
        let policy = current.unwrap_or(fallback).clone();
        let learned = current.is_some();
        let exploration = &spec.config.exploration;
        let (explore, explore_learned) = if exploration.follows_current() {
            let expert = shared.expert.as_ref().ok().cloned();
            let built = exploration.build(spec.system.clone(), expert, current.cloned());
            (built, learned)
        } else {
            (shared.explore.clone(), false)
        };
        // Without exploration (Fig. 6b) the same number of roll-outs come from the policy.
        let explore_learned = if explore.is_some() {
            explore_learned
        } else {
            learned
        };
        let explore = explore.unwrap_or_else(|| policy.clone());
        ((policy, learned), (explore, explore_learned))
    }
}

//! One trial: the data both methods share (initial exploration roll-outs, held-out test
//! trajectories) and the reference costs (`expert`, `zero`) on the trial's evaluation
//! roll-outs. Every stream derives from (seed, trial, purpose), never from the method.
//! The expert is `Controller::expert`: the controller on `TrueModel` when the system is fully
//! observed, and the open-loop plan simulated on the noise-free simulator for the Erratic.

use std::sync::Arc;

use crate::config::{ExperimentSpec, Reference, TestPolicy};
use crate::control::explore::random_policy;
use crate::control::{Policy, ZeroPolicy};
use crate::data::Trajectory;
use crate::rng::Purpose;
use crate::rollout::{collect, evaluate};

/// Policies fixed for the whole experiment: the expert and the exploration policy.
pub struct Shared {
    /// The controller on the true dynamics, or why it could not be built.
    pub expert: Result<Arc<dyn Policy>, String>,
    /// π_explore, `None` for `exploration.none`.
    pub explore: Option<Arc<dyn Policy>>,
    /// Random commands (initial random roll-outs).
    pub random: Arc<dyn Policy>,
}

impl Shared {
    /// Builds the expert (the configured controller on the noise-free true system, see
    /// [`crate::control::Controller::expert`]) once.
    pub fn build(spec: &ExperimentSpec) -> Shared {
        let expert: Result<Arc<dyn Policy>, String> = spec
            .controller
            .expert(spec.system.as_ref(), &spec.task)
            .map(Arc::from)
            .map_err(|e| e.to_string());
        let explore =
            spec.config
                .exploration
                .build(spec.system.clone(), expert.as_ref().ok().cloned(), None);
        let random = random_policy(spec.system.clone(), spec.config.exploration.std());
        Shared {
            expert,
            explore,
            random,
        }
    }
}

/// What both methods of one trial share.
pub struct TrialData {
    /// Trial index.
    pub trial: u32,
    /// The initial data set (DAgger line 1).
    pub initial: Vec<Trajectory>,
    /// Fresh trajectories (`experiment.test_policy`), used only to report multi-step
    /// prediction error.
    pub test: Vec<Trajectory>,
    /// The reference policies' results.
    pub references: Vec<ReferenceResult>,
}

/// A reference policy's results on one trial's evaluation and fresh roll-outs.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceResult {
    /// Which reference.
    pub reference: Reference,
    /// Mean cost on the evaluation roll-outs; NaN when unavailable.
    pub cost: f64,
    /// Failed evaluation roll-outs.
    pub failed: usize,
    /// Mean cost on the fresh roll-outs; NaN when unavailable.
    pub fresh_cost: f64,
}

/// Number of held-out test trajectories per trial.
pub const TEST_ROLLOUTS: usize = 5;

impl TrialData {
    /// Collects the initial data and test trajectories, and evaluates the references.
    pub fn build(spec: &ExperimentSpec, shared: &Shared, trial: u32) -> TrialData {
        let e = &spec.config.experiment;
        let (sys, task, seed) = (spec.system.as_ref(), &spec.task, e.seed);
        let explore = shared.explore.as_ref().unwrap_or(&shared.random);
        let mut initial = collect(
            sys,
            explore.as_ref(),
            task,
            e.initial_rollouts,
            seed,
            trial,
            Purpose::InitialData,
            0,
        );
        initial.extend(collect(
            sys,
            shared.random.as_ref(),
            task,
            e.initial_random_rollouts,
            seed,
            trial,
            Purpose::InitialData,
            1000,
        ));
        if let Ok(expert) = &shared.expert {
            initial.extend(collect(
                sys,
                expert.as_ref(),
                task,
                e.initial_expert_rollouts,
                seed,
                trial,
                Purpose::InitialData,
                2000,
            ));
        }
        let test_policy = match (e.test_policy, &shared.expert) {
            (TestPolicy::Expert, Ok(expert)) => expert,
            _ => explore,
        };
        let test = collect(
            sys,
            test_policy.as_ref(),
            task,
            TEST_ROLLOUTS,
            seed,
            trial,
            Purpose::Test,
            0,
        );
        let references = e
            .references
            .iter()
            .map(|&reference| {
                let zero = ZeroPolicy { system: sys };
                let policy: Option<&dyn Policy> = match reference {
                    Reference::Expert => shared.expert.as_ref().ok().map(|p| p.as_ref()),
                    Reference::Zero => Some(&zero),
                };
                let n = e.eval_rollouts;
                let (cost, failed, fresh_cost) = match policy {
                    Some(p) => {
                        let (cost, failed) = evaluate(sys, p, task, n, seed, trial, Purpose::Eval);
                        let fresh = evaluate(sys, p, task, n, seed, trial, Purpose::FreshEval);
                        (cost, failed, fresh.0)
                    }
                    None => (f64::NAN, 0, f64::NAN),
                };
                ReferenceResult {
                    reference,
                    cost,
                    failed,
                    fresh_cost,
                }
            })
            .collect();
        TrialData {
            trial,
            initial,
            test,
            references,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{load_str, validate::validate};
    use crate::data::PairSet;

    fn spec(text: &str) -> ExperimentSpec {
        let (config, source) = load_str("test.toml", text, &[]).unwrap();
        validate(config, &source).unwrap()
    }

    #[test]
    fn erratic_data_sets_hold_3d_observations_and_the_expert_beats_standing_still() {
        let spec = spec(
            "[experiment]\ntrials = 1\ninitial_rollouts = 2\neval_rollouts = 2\n\
             [system.erratic]\n[controller.open_loop]\n",
        );
        assert_eq!(
            (spec.system.state_dim(), spec.system.observed_dim()),
            (5, 3)
        );
        assert_eq!((spec.task.q.len(), spec.task.reference[0].nrows()), (3, 3));
        let shared = Shared::build(&spec);
        let data = TrialData::build(&spec, &shared, 0);
        assert_eq!((data.initial.len(), data.test.len()), (2, TEST_ROLLOUTS));
        for tr in data.initial.iter().chain(&data.test) {
            assert!(tr.states.iter().all(|x| x.nrows() == 3));
        }
        let pairs = PairSet::from_trajectories(3, 2, &data.initial);
        assert_eq!((pairs.input_dim(), pairs.len()), (5, 200));
        let cost = |r: Reference| {
            data.references
                .iter()
                .find(|x| x.reference == r)
                .map(|x| x.cost)
                .unwrap()
        };
        assert!(shared.expert.is_ok());
        assert!(cost(Reference::Expert) < 0.5 * cost(Reference::Zero));
    }

    #[test]
    fn expert_test_policy_gives_goal_directed_test_trajectories() {
        // The Erratic's goal is (1.5, 1) m from a start at the origin: the expert's test
        // drives end near it, the random-command ones do not; the initial data is the same.
        let text = |policy: &str| {
            format!(
                "[experiment]\ntrials = 1\ninitial_rollouts = 2\neval_rollouts = 1\n\
                 test_policy = \"{policy}\"\n[system.erratic]\n[controller.open_loop]\n"
            )
        };
        let final_distance = |policy: &str| {
            let spec = spec(&text(policy));
            let shared = Shared::build(&spec);
            let data = TrialData::build(&spec, &shared, 0);
            let goal = &spec.task.reference[0];
            let d: Vec<f64> = data
                .test
                .iter()
                .map(|tr| {
                    let x = &tr.states[tr.states.len() - 1];
                    (x[0] - goal[0]).hypot(x[1] - goal[1])
                })
                .collect();
            (d, data.initial)
        };
        let (expert, initial_e) = final_distance("expert");
        let (explore, initial_x) = final_distance("explore");
        assert_eq!(initial_e, initial_x);
        assert!(expert.iter().all(|d| *d < 0.3), "{expert:?}");
        // Measured: expert 0.013–0.11 m, explore 1.57–1.97 m.
        assert!(explore.iter().all(|d| *d > 1.0), "{explore:?}");
    }

    #[test]
    fn lqr_has_no_expert_on_a_system_with_hidden_state() {
        let spec = spec("[system.erratic]\n[controller.lqr]\n");
        let shared = Shared::build(&spec);
        let err = shared.expert.err().unwrap();
        assert!(err.contains("observes 3 of 5"), "{err}");
    }
}

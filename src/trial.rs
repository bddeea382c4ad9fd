//! One trial: the data both methods share (initial exploration roll-outs, held-out test
//! trajectories) and the reference costs (`expert`, `zero`) on the trial's evaluation
//! roll-outs. Every stream derives from (seed, trial, purpose), never from the method.
//! The expert is `Controller::expert`: the controller on `TrueModel` when the system is fully
//! observed, and the open-loop plan simulated on the noise-free simulator for the Erratic.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use serde::Serialize;

use crate::config::{ExperimentSpec, Reference, TestPolicy};
use crate::control::explore::random_policy;
use crate::control::{ControlError, Policy, ZeroPolicy};
use crate::data::Trajectory;
use crate::rng::Purpose;
use crate::rollout::{evaluate, trajectories, Batch};

/// Why a run has no expert.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExpertError {
    /// The controller could not be built on the true dynamics.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// Not built: the trials' loops of this run do not use it ([`Shared::without_expert`]).
    #[error("the expert is not built for the trials' loops")]
    NotBuilt,
}

/// Policies fixed for the whole experiment: the expert and the exploration policy.
pub struct Shared {
    /// The controller on the true dynamics, or why it could not be built.
    pub expert: Result<Arc<dyn Policy>, ExpertError>,
    /// How the expert's optimisation ended (iLQR: iterations, last relative decrease,
    /// converged or not, plan cost), for summary.txt; `None` when there is nothing to say.
    pub expert_note: Option<String>,
    /// π_explore, `None` for `exploration.none`.
    pub explore: Option<Arc<dyn Policy>>,
    /// Random commands (initial random roll-outs).
    pub random: Arc<dyn Policy>,
}

/// A built expert: the policy or why it failed, and its note.
#[derive(Clone)]
struct BuiltExpert {
    policy: Result<Arc<dyn Policy>, ExpertError>,
    note: Option<String>,
}

/// Experts built so far, keyed on what an expert depends on: the resolved `[system]`,
/// `[task]` and `[controller]` tables (the task's defaults follow from the system, and the
/// expert draws no random numbers, so nothing else enters). Experiments that share them
/// (the points of a sweep that vary the seed, the learner, DaD or the schedule) build the
/// expert once. In-process only; a key that is being built blocks the other askers until
/// it is done, so even concurrent points build it once. The key is the config: a spec whose
/// `system`, `task` or `controller` was replaced in code after validation must not share a
/// cache with one that was not.
#[derive(Default)]
pub struct ExpertCache {
    experts: Mutex<HashMap<String, Arc<OnceLock<BuiltExpert>>>>,
    builds: AtomicUsize,
}

/// The tables an expert depends on, as the key of [`ExpertCache`].
#[derive(Serialize)]
struct ExpertKey<'a> {
    system: &'a crate::registry::SystemConfig,
    task: &'a crate::config::TaskConfig,
    controller: &'a crate::registry::ControllerConfig,
}

impl ExpertCache {
    /// An empty cache.
    pub fn new() -> ExpertCache {
        ExpertCache::default()
    }

    /// How many experts this cache has built (not counting the ones it served again).
    pub fn builds(&self) -> usize {
        self.builds.load(Ordering::Relaxed)
    }

    fn get(&self, spec: &ExperimentSpec) -> BuiltExpert {
        let c = &spec.config;
        let key = ExpertKey {
            system: &c.system,
            task: &c.task,
            controller: &c.controller,
        };
        // A config that validated serialises; if this one did not, build without sharing.
        let Ok(key) = toml::to_string(&key) else {
            self.builds.fetch_add(1, Ordering::Relaxed);
            return build_expert(spec);
        };
        let slot = self
            .experts
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .entry(key)
            .or_default()
            .clone();
        slot.get_or_init(|| {
            self.builds.fetch_add(1, Ordering::Relaxed);
            build_expert(spec)
        })
        .clone()
    }
}

/// The configured controller on the noise-free true system, with its note.
fn build_expert(spec: &ExperimentSpec) -> BuiltExpert {
    match spec
        .controller
        .expert_report(spec.system.as_ref(), &spec.task)
    {
        Ok(e) => BuiltExpert {
            policy: Ok(Arc::from(e.policy)),
            note: e.note,
        },
        Err(e) => BuiltExpert {
            policy: Err(e.into()),
            note: None,
        },
    }
}

impl Shared {
    /// True when the trials' data or DAgger loops use the expert: expert or noisy-expert
    /// exploration, initial expert roll-outs, expert test trajectories. Otherwise only the
    /// `expert` reference rows need it, and a run builds it alongside the trials
    /// ([`Shared::without_expert`]).
    pub fn loops_need_expert(spec: &ExperimentSpec) -> bool {
        let e = &spec.config.experiment;
        spec.config.exploration.needs_expert()
            || e.initial_expert_rollouts > 0
            || e.test_policy == TestPolicy::Expert
    }

    /// The exploration and random policies, the expert not built (an error saying so):
    /// for the trials of a spec whose loops do not need it ([`Shared::loops_need_expert`]),
    /// which then give the same data and rows as with it.
    pub fn without_expert(spec: &ExperimentSpec) -> Shared {
        let explore = spec
            .config
            .exploration
            .build(spec.system.clone(), None, None);
        let random = random_policy(spec.system.clone(), spec.config.exploration.std());
        Shared {
            expert: Err(ExpertError::NotBuilt),
            expert_note: None,
            explore,
            random,
        }
    }

    /// Builds the expert (the configured controller on the noise-free true system, see
    /// [`crate::control::Controller::expert`]) once.
    pub fn build(spec: &ExperimentSpec) -> Shared {
        Shared::build_cached(spec, &ExpertCache::new())
    }

    /// As [`Shared::build`], taking the expert from `cache` when an experiment with the
    /// same system, task and controller built it already.
    pub fn build_cached(spec: &ExperimentSpec, cache: &ExpertCache) -> Shared {
        let BuiltExpert { policy, note } = cache.get(spec);
        let explore =
            spec.config
                .exploration
                .build(spec.system.clone(), policy.as_ref().ok().cloned(), None);
        let random = random_policy(spec.system.clone(), spec.config.exploration.std());
        Shared {
            expert: policy,
            expert_note: note,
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
        let mut data = TrialData::build_data(spec, shared, trial);
        data.references = reference_results(spec, shared, trial);
        data
    }

    /// [`TrialData::build`] without the references (left empty): the data the loops use.
    pub fn build_data(spec: &ExperimentSpec, shared: &Shared, trial: u32) -> TrialData {
        let e = &spec.config.experiment;
        let (sys, task, seed) = (spec.system.as_ref(), &spec.task, e.seed);
        let explore = shared.explore.as_ref().unwrap_or(&shared.random);
        let test_policy = match (e.test_policy, &shared.expert) {
            (TestPolicy::Expert, Ok(expert)) => expert,
            _ => explore,
        };
        // One lockstep batch: the initial data (exploration, random, expert roll-outs) and
        // the test trajectories, each on its own stream.
        let mut batch = Batch::new();
        let (ns, p) = (seed, Purpose::InitialData);
        batch.add(explore.as_ref(), e.initial_rollouts, ns, trial, p, 0);
        let random = shared.random.as_ref();
        batch.add(random, e.initial_random_rollouts, ns, trial, p, 1000);
        if let Ok(expert) = &shared.expert {
            batch.add(
                expert.as_ref(),
                e.initial_expert_rollouts,
                ns,
                trial,
                p,
                2000,
            );
        }
        let test_lanes = batch.add(
            test_policy.as_ref(),
            TEST_ROLLOUTS,
            ns,
            trial,
            Purpose::Test,
            0,
        );
        let mut results = batch.run(sys, task);
        let test = trajectories(results.drain(test_lanes).collect());
        let initial = trajectories(results);
        TrialData {
            trial,
            initial,
            test,
            references: Vec::new(),
        }
    }
}

/// The reference policies' results on `trial`'s evaluation and fresh roll-outs.
pub fn reference_results(
    spec: &ExperimentSpec,
    shared: &Shared,
    trial: u32,
) -> Vec<ReferenceResult> {
    let e = &spec.config.experiment;
    let (sys, task, seed) = (spec.system.as_ref(), &spec.task, e.seed);
    e.references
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
        .collect()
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
            assert!(tr.states.iter().all(|x| x.len() == 3));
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
        let err = shared.expert.err().unwrap().to_string();
        assert!(err.contains("observes 3 of 5"), "{err}");
    }
}

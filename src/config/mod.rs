//! Experiment configuration (TOML): the schema (this file), loading with `--set` overrides
//! and error locations (`load`), and validation into an [`ExperimentSpec`] (`validate`).
//!
//! Components are closed enums whose TOML key picks the variant (`[learner.ridge]`), so an
//! unknown kind or a misspelt key fails at parse time with its line and the valid names.

pub mod load;
pub mod validate;

use serde::{Deserialize, Serialize};

pub use load::{load, load_str, ConfigError};
pub use validate::ExperimentSpec;

use crate::control::explore::ExplorationConfig;
use crate::dad::Dad;
use crate::registry::{ControllerConfig, LearnerConfig, SystemConfig};
use crate::system::cartpole::Nominal;

/// A whole experiment file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// `[experiment]`: trials, seeds, DAgger schedule, methods.
    #[serde(default)]
    pub experiment: Experiment,
    /// `[system.<name>]`: the true plant.
    pub system: SystemConfig,
    /// `[task]`: horizon and the cost of Eq. 6.
    #[serde(default)]
    pub task: TaskConfig,
    /// `[learner.<name>]`.
    #[serde(default)]
    pub learner: LearnerConfig,
    /// `[controller.<name>]`.
    #[serde(default)]
    pub controller: ControllerConfig,
    /// `[exploration.<name>]`: π_explore of §2.2.
    #[serde(default)]
    pub exploration: ExplorationConfig,
    /// `[dad]`: Alg. 1.
    #[serde(default)]
    pub dad: Dad,
}

/// A learning method compared in an experiment.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Method {
    /// DAgger system identification with the plain learner.
    #[serde(rename = "dagger")]
    Dagger,
    /// The null control of DaD's split: DAgger with the plain learner fitted on DaD's
    /// training share only (the same split, zero DaD iterations). Equals `dagger` with
    /// `dad.validation = "train"`.
    #[serde(rename = "dagger_half")]
    DaggerHalf,
    /// DAgger with DaD (Alg. 1) wrapped around the learner.
    #[serde(rename = "dagger+dad")]
    DaggerDad,
}

impl Method {
    /// The name used in configs and CSV files.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Dagger => "dagger",
            Method::DaggerHalf => "dagger_half",
            Method::DaggerDad => "dagger+dad",
        }
    }

    /// What the method fits at each DAgger iteration.
    pub fn fit_kind(self) -> crate::dad::FitKind {
        match self {
            Method::Dagger => crate::dad::FitKind::Plain,
            Method::DaggerHalf => crate::dad::FitKind::PlainSplit,
            Method::DaggerDad => crate::dad::FitKind::Dad,
        }
    }
}

/// A reference policy reported next to the learned ones, constant across iterations.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Reference {
    /// The same controller built on the true (noise-free) dynamics.
    Expert,
    /// The do-nothing policy (zero or trim command).
    Zero,
}

impl Reference {
    /// The name used in CSV files.
    pub fn as_str(self) -> &'static str {
        match self {
            Reference::Expert => "expert",
            Reference::Zero => "zero",
        }
    }
}

/// `[experiment]`.
///
#[doc = include_str!("../keys/experiment.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Experiment {
    /// Output folder name.
    pub name: String,
    /// Number of trials.
    pub trials: usize,
    /// Experiment seed.
    pub seed: u64,
    /// DAgger iterations.
    pub iterations: usize,
    /// Methods compared.
    pub methods: Vec<Method>,
    /// Reference rows.
    pub references: Vec<Reference>,
    /// Evaluation roll-outs.
    pub eval_rollouts: usize,
    /// Initial exploration roll-outs.
    pub initial_rollouts: usize,
    /// Policy roll-outs per iteration.
    pub policy_rollouts: usize,
    /// Exploration roll-outs per iteration.
    pub explore_rollouts: usize,
    /// Extra random roll-outs in the initial data.
    pub initial_random_rollouts: usize,
    /// Extra expert roll-outs in the initial data.
    pub initial_expert_rollouts: usize,
    /// Policy of the held-out test trajectories.
    pub test_policy: TestPolicy,
}

crate::kind::keys!(Experiment, "../keys/experiment.md");

/// What drives the held-out test trajectories (`experiment.test_policy`).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TestPolicy {
    /// The exploration policy: the data distribution the models are trained on.
    Explore,
    /// The expert on the true system: the trajectories a good controller drives.
    Expert,
}

impl Default for Experiment {
    fn default() -> Self {
        Self {
            name: "experiment".into(),
            trials: 5,
            seed: 0,
            iterations: 10,
            methods: vec![Method::Dagger, Method::DaggerHalf, Method::DaggerDad],
            references: vec![Reference::Expert, Reference::Zero],
            eval_rollouts: 10,
            initial_rollouts: 10,
            policy_rollouts: 1,
            explore_rollouts: 1,
            initial_random_rollouts: 0,
            initial_expert_rollouts: 0,
            test_policy: TestPolicy::Explore,
        }
    }
}

/// `[task]`. Unset weights take the system's defaults (printed by `dad validate`).
///
#[doc = include_str!("../keys/task.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    /// T.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub horizon: Option<usize>,
    /// diag Q.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub q: Option<Vec<f64>>,
    /// diag R.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub r: Option<Vec<f64>>,
    /// diag Q_f.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qf: Option<Vec<f64>>,
    /// Constant goal state.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub goal: Option<Vec<f64>>,
    /// Cartpole nominal trajectory.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nominal: Option<Nominal>,
    /// Failure cost and cap.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost_cap: Option<f64>,
}

crate::kind::keys!(TaskConfig, "../keys/task.md");

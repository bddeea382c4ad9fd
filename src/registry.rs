//! The registry: the closed kind enums whose TOML key picks a component, one build `match`
//! each, and the `dad list` table. Adding a system is its file, a variant here, a `match`
//! arm, a `dad list` line and a config.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::control::ilqr::Ilqr;
use crate::control::lqr::Lqr;
use crate::control::open_loop::OpenLoop;
use crate::control::Controller;
use crate::learn::rff::Rff;
use crate::learn::ridge::Ridge;
use crate::learn::Learner;
use crate::system::arm::Arm;
use crate::system::cartpole::Cartpole;
use crate::system::erratic::Erratic;
use crate::system::helicopter::Helicopter;
use crate::system::System;

/// `[system.<name>]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum SystemConfig {
    /// Cartpole swing-up (Fig. 2).
    Cartpole(Cartpole),
    /// Helicopter hover, 21-D (Fig. 3, 6).
    Helicopter(Helicopter),
    /// Videre Erratic differential-drive base, pose observed (Fig. 4).
    Erratic(Erratic),
    /// Baxter left arm, 7 joints under torque control (Fig. 5).
    Baxter(Arm),
}

/// `[learner.<name>]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum LearnerConfig {
    /// Ridge regression on [x, u] (Eq. 5).
    Ridge(Ridge),
    /// Ridge on random Fourier features of [x, u] (§3.1, helicopter).
    Rff(Rff),
}

impl Default for LearnerConfig {
    fn default() -> Self {
        LearnerConfig::Ridge(Ridge::default())
    }
}

/// `[controller.<name>]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum ControllerConfig {
    /// iLQR about a nominal trajectory.
    Ilqr(Ilqr),
    /// Steady-state LQR about the goal (affine error-state).
    Lqr(Lqr),
    /// Open-loop plan: the model simulated under a proportional law toward the goal.
    OpenLoop(OpenLoop),
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig::Ilqr(Ilqr::default())
    }
}

pub use crate::check::Invalid;

impl SystemConfig {
    /// Registry name (the TOML key).
    pub fn name(&self) -> &'static str {
        match self {
            SystemConfig::Cartpole(_) => "cartpole",
            SystemConfig::Helicopter(_) => "helicopter",
            SystemConfig::Erratic(_) => "erratic",
            SystemConfig::Baxter(_) => "baxter",
        }
    }
    /// Checks the parameters.
    ///
    /// # Errors
    /// The first invalid key.
    pub fn validate(&self) -> Result<(), Invalid> {
        match self {
            SystemConfig::Cartpole(c) => c.validate(),
            SystemConfig::Helicopter(h) => h.validate(),
            SystemConfig::Erratic(e) => e.validate(),
            SystemConfig::Baxter(a) => a.validate(),
        }
    }
    /// Builds the simulator.
    pub fn build(&self) -> Arc<dyn System> {
        match self {
            SystemConfig::Cartpole(c) => Arc::new(c.clone()),
            SystemConfig::Helicopter(h) => Arc::new(h.clone()),
            SystemConfig::Erratic(e) => Arc::new(e.clone()),
            SystemConfig::Baxter(a) => Arc::new(a.clone()),
        }
    }
}

impl LearnerConfig {
    /// Registry name.
    pub fn name(&self) -> &'static str {
        match self {
            LearnerConfig::Ridge(_) => "ridge",
            LearnerConfig::Rff(_) => "rff",
        }
    }
    /// Checks the parameters.
    ///
    /// # Errors
    /// The first invalid key.
    pub fn validate(&self) -> Result<(), Invalid> {
        match self {
            LearnerConfig::Ridge(r) => r.validate(),
            LearnerConfig::Rff(r) => r.validate(),
        }
    }
    /// Fills in the learner's choices that follow `dad.preset` when not set explicitly
    /// (ridge: what α penalises).
    pub fn resolve_preset(&mut self, preset: crate::dad::Preset) {
        if let LearnerConfig::Ridge(r) = self {
            r.penalty.get_or_insert(preset.ridge_penalty());
        }
    }
    /// Builds the learner.
    pub fn build(&self) -> Arc<dyn Learner> {
        match self {
            LearnerConfig::Ridge(r) => Arc::new(r.clone()),
            LearnerConfig::Rff(r) => Arc::new(r.clone()),
        }
    }
}

impl ControllerConfig {
    /// Registry name.
    pub fn name(&self) -> &'static str {
        match self {
            ControllerConfig::Ilqr(_) => "ilqr",
            ControllerConfig::Lqr(_) => "lqr",
            ControllerConfig::OpenLoop(_) => "open_loop",
        }
    }
    /// Checks the parameters.
    ///
    /// # Errors
    /// The first invalid key.
    pub fn validate(&self) -> Result<(), Invalid> {
        match self {
            ControllerConfig::Ilqr(c) => c.validate(),
            ControllerConfig::Lqr(c) => c.validate(),
            ControllerConfig::OpenLoop(c) => c.validate(),
        }
    }
    /// Builds the controller.
    pub fn build(&self) -> Arc<dyn Controller> {
        match self {
            ControllerConfig::Ilqr(c) => Arc::new(c.clone()),
            ControllerConfig::Lqr(c) => Arc::new(c.clone()),
            ControllerConfig::OpenLoop(c) => Arc::new(c.clone()),
        }
    }
}

/// One `dad list` entry: kind, name, one-line description, and its default parameters as TOML.
pub struct Entry {
    /// `system`, `learner`, `controller` or `exploration`.
    pub kind: &'static str,
    /// Registry name.
    pub name: &'static str,
    /// What it is.
    pub about: &'static str,
    /// `[kind.name]` with every parameter at its default.
    pub defaults: String,
}

fn entry<T: Serialize>(
    kind: &'static str,
    name: &'static str,
    about: &'static str,
    value: &T,
) -> Entry {
    let mut outer = toml::Table::new();
    let mut inner = toml::Table::new();
    if let Ok(toml::Value::Table(t)) = toml::Value::try_from(value) {
        inner.insert(name.to_string(), toml::Value::Table(t));
    }
    outer.insert(kind.to_string(), toml::Value::Table(inner));
    Entry {
        kind,
        name,
        about,
        defaults: toml::to_string(&outer).unwrap_or_default(),
    }
}

/// `dad list`: one line per entry (kind, name, what it is), then its defaults indented.
pub fn list_text() -> String {
    let mut s = String::new();
    for e in entries() {
        s.push_str(&format!("{:<12} {:<14} {}\n", e.kind, e.name, e.about));
        for line in e.defaults.lines() {
            s.push_str(&format!("    {line}\n"));
        }
    }
    s
}

/// Every registered component with its defaults, for `dad list`.
pub fn entries() -> Vec<Entry> {
    use crate::control::explore::*;
    vec![
        entry(
            "system",
            "cartpole",
            "cartpole swing-up, RK4 (Fig. 2)",
            &Cartpole::default(),
        ),
        entry(
            "system",
            "helicopter",
            "helicopter hover, 21-D error-state (Fig. 3, 6)",
            &Helicopter::default(),
        ),
        entry(
            "system",
            "erratic",
            "Videre Erratic base: velocity lag, limits, wheel slip; pose (x, y, θ) observed (Fig. 4)",
            &Erratic::default(),
        ),
        entry(
            "system",
            "baxter",
            "Baxter left arm, 7 joints, torque control against gravity, actuator noise (Fig. 5)",
            &Arm::default(),
        ),
        entry(
            "learner",
            "ridge",
            "ridge regression of the delta model on [x, u] (Eq. 5)",
            &Ridge::default(),
        ),
        entry(
            "learner",
            "rff",
            "ridge on random Fourier features [cos(Wz + b), z, 1] (helicopter)",
            &Rff::default(),
        ),
        entry(
            "controller",
            "ilqr",
            "iLQR about the nominal trajectory, smooth force saturation",
            &Ilqr::default(),
        ),
        entry(
            "controller",
            "lqr",
            "steady-state LQR about the goal, affine error-state (helicopter, Baxter)",
            &Lqr::default(),
        ),
        entry(
            "controller",
            "open_loop",
            "open-loop plan: the model under a proportional law toward the goal (Erratic)",
            &OpenLoop::default(),
        ),
        entry(
            "exploration",
            "random",
            "Gaussian commands around the zero/trim command",
            &RandomExplore::default(),
        ),
        entry(
            "exploration",
            "expert",
            "the controller on the true dynamics",
            &ExpertExplore::default(),
        ),
        entry(
            "exploration",
            "expert_noisy",
            "the expert plus Gaussian command noise",
            &ExpertNoisyExplore::default(),
        ),
        entry(
            "exploration",
            "eps_random",
            "current policy, perturbed with probability epsilon",
            &EpsRandomExplore::default(),
        ),
        entry(
            "exploration",
            "none",
            "no exploration roll-outs (Fig. 6b)",
            &NoExplore::default(),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::explore::ExplorationConfig;

    /// Any one `[kind.name]` section.
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Section {
        system: Option<SystemConfig>,
        learner: Option<LearnerConfig>,
        controller: Option<ControllerConfig>,
        exploration: Option<ExplorationConfig>,
    }

    #[test]
    fn every_listed_component_parses_back_from_its_defaults() {
        let all = entries();
        for name in ["erratic", "baxter", "open_loop", "lqr", "helicopter"] {
            assert!(all.iter().any(|e| e.name == name), "{name} not listed");
        }
        for e in all {
            let s: Section = toml::from_str(&e.defaults)
                .unwrap_or_else(|err| panic!("{} {}: {err}", e.kind, e.name));
            let parsed = match e.kind {
                "system" => s.system.map(|c| c.name()),
                "learner" => s.learner.map(|c| c.name()),
                "controller" => s.controller.map(|c| c.name()),
                "exploration" => s.exploration.map(|c| c.name()),
                other => panic!("unknown kind {other}"),
            };
            assert_eq!(parsed, Some(e.name), "{}", e.defaults);
        }
    }

    #[test]
    fn robot_systems_build_with_their_names_and_dimensions() {
        let erratic: SystemConfig = toml::from_str::<toml::Table>("[erratic]")
            .unwrap()
            .try_into()
            .unwrap();
        let baxter: SystemConfig = toml::from_str::<toml::Table>("[baxter]")
            .unwrap()
            .try_into()
            .unwrap();
        for (cfg, name, dims) in [
            (erratic, "erratic", (5, 3, 2)),
            (baxter, "baxter", (14, 14, 7)),
        ] {
            assert_eq!(cfg.validate(), Ok(()));
            let sys = cfg.build();
            assert_eq!((cfg.name(), sys.name()), (name, name));
            assert_eq!(
                (sys.state_dim(), sys.observed_dim(), sys.control_dim()),
                dims
            );
        }
    }
}

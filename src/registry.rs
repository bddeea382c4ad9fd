//! The registry: the closed kind enums whose TOML key picks a component, written once each
//! in `registry!` below: the variant (and its TOML name), the `dad list` line, and from
//! them `name`, `validate`, `build` and the `dad list` table. Adding a system is its file
//! (the parameter struct, `validate`, `impl System`, `impl Registered`), a `mod` line in
//! `system/mod.rs`, and one line here.

use std::sync::Arc;

use faer::Col;
use serde::{Deserialize, Serialize};

use crate::control::ilqr::Ilqr;
use crate::control::lqr::Lqr;
use crate::control::open_loop::OpenLoop;
use crate::control::Controller;
use crate::learn::rff::Rff;
use crate::learn::ridge::Ridge;
use crate::learn::Learner;
use crate::system::arm::Arm;
use crate::system::cartpole::{Cartpole, Nominal};
use crate::system::defaults::Registered;
use crate::system::erratic::Erratic;
use crate::system::helicopter::Helicopter;
use crate::system::System;
use crate::task::Task;

pub use crate::check::Invalid;

/// One kind enum (`[kind.<name>]`) from its list of `Variant(Params) = "name", "about";`
/// lines: the enum (serde, the TOML key picks the variant), `name`, `validate` (each
/// parameter struct's own), `build` (an `Arc` of the kind's trait) and the kind's `dad list`
/// entries, in order. A line may carry `#[cfg(...)]` (the test-only toy system).
macro_rules! registry {
    (
        $(#[doc = $doc:literal])*
        $enum:ident: $kind:literal => $trait:ident, $params:path {
            $(
                $(#[doc = $vdoc:literal])*
                $(#[cfg($cfg:meta)])?
                $variant:ident($ty:ty) = $name:literal, $about:literal;
            )+
        }
    ) => {
        $(#[doc = $doc])*
        #[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
        pub enum $enum {
            $(
                $(#[doc = $vdoc])*
                $(#[cfg($cfg)])?
                #[serde(rename = $name)]
                $variant($ty),
            )+
        }

        impl $enum {
            /// Registry name (the TOML key).
            pub fn name(&self) -> &'static str {
                match self {
                    $( $(#[cfg($cfg)])? $enum::$variant(_) => $name, )+
                }
            }
            /// Checks the parameters.
            ///
            /// # Errors
            /// The first invalid key.
            pub fn validate(&self) -> Result<(), Invalid> {
                match self {
                    $( $(#[cfg($cfg)])? $enum::$variant(c) => c.validate(), )+
                }
            }
            /// Builds the component.
            pub fn build(&self) -> Arc<dyn $trait> {
                match self {
                    $( $(#[cfg($cfg)])? $enum::$variant(c) => Arc::new(c.clone()), )+
                }
            }
            /// The parameters, as the kind's parameter trait.
            pub fn params(&self) -> &dyn $params {
                match self {
                    $( $(#[cfg($cfg)])? $enum::$variant(c) => c, )+
                }
            }
            /// The `dad list` entries of this kind, each at its defaults.
            // One `push` per line: a `#[cfg]` can sit on a statement, not on a `vec![]` item.
            #[allow(clippy::vec_init_then_push)]
            fn entries() -> Vec<Entry> {
                let mut v = Vec::new();
                $(
                    $(#[cfg($cfg)])?
                    v.push(entry($kind, $name, $about, &<$ty>::default()));
                )+
                v
            }
        }
    };
}

registry! {
    /// `[system.<name>]`.
    SystemConfig: "system" => System, Registered {
        /// Cartpole swing-up (Fig. 2).
        Cartpole(Cartpole) = "cartpole", "cartpole swing-up, RK4 (Fig. 2)";
        /// Helicopter hover, 21-D (Fig. 3, 6).
        Helicopter(Helicopter) = "helicopter", "helicopter hover, 21-D error-state (Fig. 3, 6)";
        /// Videre Erratic differential-drive base, pose observed (Fig. 4).
        Erratic(Erratic) = "erratic", "Videre Erratic base: velocity lag, limits, wheel slip; pose (x, y, θ) observed (Fig. 4)";
        /// Baxter left arm, 7 joints under torque control (Fig. 5).
        Baxter(Arm) = "baxter", "Baxter left arm, 7 joints, torque control against gravity, actuator noise (Fig. 5)";
        /// A toy linear system (tests only: the one-file, one-line check of the registry).
        #[cfg(test)]
        Toy(crate::system::toy::Toy) = "toy", "a toy linear system (tests only)";
    }
}

registry! {
    /// `[learner.<name>]`.
    LearnerConfig: "learner" => Learner, Learner {
        /// Ridge regression on [x, u] (Eq. 5).
        Ridge(Ridge) = "ridge", "ridge regression of the delta model on [x, u] (Eq. 5)";
        /// Ridge on random Fourier features of [x, u] (§3.1, helicopter).
        Rff(Rff) = "rff", "ridge on random Fourier features [cos(Wz + b), z, 1] (helicopter)";
    }
}

registry! {
    /// `[controller.<name>]`.
    ControllerConfig: "controller" => Controller, Controller {
        /// iLQR about a nominal trajectory.
        Ilqr(Ilqr) = "ilqr", "iLQR about the nominal trajectory, smooth force saturation";
        /// Steady-state LQR about the goal (affine error-state).
        Lqr(Lqr) = "lqr", "steady-state LQR about the goal, affine error-state (helicopter, Baxter)";
        /// Open-loop plan: the model simulated under a proportional law toward the goal.
        OpenLoop(OpenLoop) = "open_loop", "open-loop plan: the model under a proportional law toward the goal (Erratic)";
    }
}

impl Default for LearnerConfig {
    fn default() -> Self {
        LearnerConfig::Ridge(Ridge::default())
    }
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig::Ilqr(Ilqr::default())
    }
}

impl SystemConfig {
    /// The system's default task over `horizon` steps ([`Registered::default_task`]).
    pub fn default_task(&self, horizon: usize) -> Task {
        self.params().default_task(horizon)
    }
    /// The reference tracked without `task.goal` ([`Registered::default_reference`]).
    pub fn default_reference(&self, horizon: usize, nominal: &Nominal) -> Vec<Col<f64>> {
        self.params().default_reference(horizon, nominal)
    }
    /// Whether `task.nominal` applies ([`Registered::has_nominal`]).
    pub fn has_nominal(&self) -> bool {
        self.params().has_nominal()
    }
}

impl LearnerConfig {
    /// Fills in the learner's choices that follow `dad.preset` when not set explicitly
    /// (ridge: what α penalises).
    pub fn resolve_preset(&mut self, preset: crate::dad::Preset) {
        if let LearnerConfig::Ridge(r) = self {
            r.penalty.get_or_insert(preset.ridge_penalty());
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

/// Every registered component with its defaults, for `dad list`: systems, learners,
/// controllers, then exploration policies.
pub fn entries() -> Vec<Entry> {
    use crate::control::explore::*;
    let mut v = SystemConfig::entries();
    v.extend(LearnerConfig::entries());
    v.extend(ControllerConfig::entries());
    v.extend([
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
    ]);
    v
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

//! The registry: the closed kind enums whose TOML key picks a component, each written once
//! as a block of `kind::registry!` lines (the variant and its TOML name, the `dad list`
//! line; from them `name`, `validate`, `build` and the `dad list` table). The learners' and
//! controllers' blocks are here; the systems' block is in `system/mod.rs`, where each line
//! also declares the system's module (adding a system is its file and one line there), and
//! the exploration policies' in `control/explore.rs`.

use faer::Col;

use crate::control::ilqr::Ilqr;
use crate::control::lqr::Lqr;
use crate::control::open_loop::OpenLoop;
use crate::control::Controller;
use crate::kind::registry;
use crate::learn::rff::Rff;
use crate::learn::ridge::Ridge;
use crate::learn::Learner;
use crate::system::cartpole::Nominal;
use crate::task::Task;

pub use crate::check::Invalid;
pub use crate::kind::Entry;
pub use crate::system::SystemConfig;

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
    /// The system's default task over `horizon` steps
    /// ([`crate::system::defaults::Registered::default_task`]).
    pub fn default_task(&self, horizon: usize) -> Task {
        self.params().default_task(horizon)
    }
    /// The reference tracked without `task.goal`
    /// ([`crate::system::defaults::Registered::default_reference`]).
    pub fn default_reference(&self, horizon: usize, nominal: &Nominal) -> Vec<Col<f64>> {
        self.params().default_reference(horizon, nominal)
    }
    /// Whether `task.nominal` applies
    /// ([`crate::system::defaults::Registered::has_nominal`]).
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
    use crate::control::explore::ExplorationConfig;
    let mut v = SystemConfig::entries();
    v.extend(LearnerConfig::entries());
    v.extend(ControllerConfig::entries());
    v.extend(ExplorationConfig::entries());
    v
}

#[cfg(test)]
mod tests {
    use serde::Deserialize;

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

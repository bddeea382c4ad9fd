//! A toy system, for tests only: the registry's promise that a system is one file plus one
//! registry line (`system/mod.rs`: `Toy(toy::Toy) = "toy", ...;` under `#[cfg(test)]`).
//! A damped double integrator x = (p, v), u = force, x_{t+1} = A x_t + B u_t + w_t,
//! dt = 0.1; the task drives it to rest at the origin. The test below runs the whole loop on it.

use faer::{Col, ColRef};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::cartpole::Nominal;
use super::defaults::Registered;
use super::plant::System;
use crate::check::{self, Invalid};
use crate::rng::TrialRng;
use crate::task::Task;

/// `[system.toy]`.
///
#[doc = include_str!("../keys/system.toy.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Toy {
    /// Velocity lost per second.
    pub damping: f64,
    /// Standard deviation of the transition noise.
    pub noise_std: f64,
}

crate::kind::keys!(Toy, "../keys/system.toy.md");

impl Default for Toy {
    fn default() -> Self {
        Toy {
            damping: 0.1,
            noise_std: 0.01,
        }
    }
}

const DT: f64 = 0.1;

impl Toy {
    /// Checks the parameters.
    ///
    /// # Errors
    /// The first invalid key.
    pub fn validate(&self) -> Result<(), Invalid> {
        check::in_range("damping", self.damping, 0.0, 10.0)?;
        check::non_negative("noise_std", self.noise_std)
    }
}

impl System for Toy {
    fn name(&self) -> &'static str {
        "toy"
    }
    fn state_dim(&self) -> usize {
        2
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn dt(&self) -> f64 {
        DT
    }
    fn sample_initial_state(&self, rng: &mut TrialRng) -> Col<f64> {
        Col::from_fn(2, |_| {
            let z: f64 = StandardNormal.sample(rng);
            z
        })
    }
    fn nominal_initial_state(&self) -> Col<f64> {
        Col::from_fn(2, |i| if i == 0 { 1.0 } else { 0.0 })
    }
    fn step(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, rng: Option<&mut TrialRng>) -> Col<f64> {
        let mut next = Col::from_fn(2, |i| match i {
            0 => x[0] + DT * x[1],
            _ => x[1] * (1.0 - self.damping * DT) + DT * u[0],
        });
        if let Some(rng) = rng {
            for i in 0..2 {
                let z: f64 = StandardNormal.sample(rng);
                next[i] += self.noise_std * z;
            }
        }
        next
    }
}

impl Registered for Toy {
    fn default_task(&self, horizon: usize) -> Task {
        Task {
            horizon,
            q: vec![1.0, 0.1],
            r: vec![0.01],
            qf: vec![10.0, 1.0],
            reference: self.default_reference(horizon, &Nominal::default()),
            cost_cap: 1e6,
        }
    }
    fn default_reference(&self, horizon: usize, _: &Nominal) -> Vec<Col<f64>> {
        vec![Col::zeros(2); horizon + 1]
    }
}

#[cfg(test)]
mod tests {
    use crate::dagger::Status;

    const CONFIG: &str = r#"
[experiment]
name = "toy"
trials = 2
seed = 0
iterations = 3
eval_rollouts = 3
initial_rollouts = 3
policy_rollouts = 1
explore_rollouts = 1

[system.toy]

[task]
horizon = 50

[learner.ridge]

[controller.lqr]

[exploration.random]

[dad]
iterations = 5
"#;

    #[test]
    fn a_system_in_one_file_and_one_registry_line_is_listed_validated_and_run_end_to_end() {
        assert!(crate::registry::list_text().contains("\nsystem       toy "));
        let (cfg, source) = crate::config::load_str("toy.toml", CONFIG, &[]).unwrap();
        let spec = crate::config::validate::validate(cfg, &source).unwrap();
        assert_eq!(spec.task.q, [1.0, 0.1], "the toy's default task");
        assert!(spec.resolved_toml.contains("[system.toy]"));
        let bad = crate::config::load_str("toy.toml", CONFIG, &["system.toy.damping=-1".into()])
            .and_then(|(cfg, source)| crate::config::validate::validate(cfg, &source).map(|_| ()))
            .unwrap_err()
            .to_string();
        assert!(
            bad.ends_with("system.toy.damping: must be in [0, 10] (got -1)"),
            "{bad}"
        );
        // Its trial jobs lend their workers: keep the pool's tests of the board apart.
        let _board = crate::pool::board_test();
        let result = crate::runner::run(&spec, &indicatif::ProgressBar::hidden(), false).unwrap();
        let last: Vec<_> = result
            .records
            .iter()
            .filter(|r| r.iteration == 2 && r.method.starts_with("dagger"))
            .collect();
        assert_eq!(last.len(), 2 * spec.config.experiment.methods.len());
        for r in last {
            assert_eq!(r.status, Status::Ok, "{r:?}");
            // At rest from x_0 ~ N(0, I), an LQR on a fitted linear model costs far below the
            // cap (a diverged or crashed roll-out would cost 1e6).
            assert!(r.best_cost.is_finite() && r.best_cost < 1e3, "{r:?}");
        }
    }
}

//! What a registered system supplies the config (`config/validate.rs`): its default task
//! (Eq. 6: Q, R, Q_f, the cost cap; the config's `[task]` overrides each) and the reference
//! x̄_0..x̄_T it tracks when `[task]` sets no goal. The four systems of the paper are here;
//! a new system implements [`Registered`] in its own file.

use faer::Col;

use super::arm::Arm;
use super::cartpole::{Cartpole, Nominal};
use super::erratic::Erratic;
use super::helicopter::Helicopter;
use super::plant::System;
use crate::task::Task;

/// A system the registry can build from its parameters: its defaults for the task.
pub trait Registered: System {
    /// The default task over `horizon` steps (its reference included).
    fn default_task(&self, horizon: usize) -> Task;
    /// The reference x̄_0..x̄_horizon when the config sets no `task.goal`; `nominal` is
    /// `task.nominal` (read only by systems whose [`Registered::has_nominal`]).
    fn default_reference(&self, horizon: usize, nominal: &Nominal) -> Vec<Col<f64>>;
    /// Whether `task.nominal` (the cartpole's swing-up shape) applies to this system.
    fn has_nominal(&self) -> bool {
        false
    }
}

impl Registered for Cartpole {
    fn default_task(&self, horizon: usize) -> Task {
        self.swing_up_task(horizon, &Nominal::default())
    }
    fn default_reference(&self, horizon: usize, nominal: &Nominal) -> Vec<Col<f64>> {
        self.nominal_trajectory(horizon, nominal)
    }
    fn has_nominal(&self) -> bool {
        true
    }
}

impl Registered for Helicopter {
    fn default_task(&self, horizon: usize) -> Task {
        self.hover_task(horizon)
    }
    fn default_reference(&self, horizon: usize, _: &Nominal) -> Vec<Col<f64>> {
        vec![self.trim_state(); horizon + 1]
    }
}

impl Registered for Erratic {
    fn default_task(&self, horizon: usize) -> Task {
        self.goal_task(horizon)
    }
    fn default_reference(&self, horizon: usize, _: &Nominal) -> Vec<Col<f64>> {
        vec![self.goal_state(); horizon + 1]
    }
}

impl Registered for Arm {
    fn default_task(&self, horizon: usize) -> Task {
        self.reach_task(horizon)
    }
    fn default_reference(&self, horizon: usize, _: &Nominal) -> Vec<Col<f64>> {
        vec![self.target_state(); horizon + 1]
    }
}

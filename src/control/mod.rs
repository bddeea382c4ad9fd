//! Controllers turn a learned [`Model`] and a [`Task`] into a [`Policy`] that runs on the
//! true system: iLQR about a nominal trajectory (cartpole), steady-state LQR (helicopter,
//! arm), an open-loop plan (Erratic), and the exploration policies.

pub mod dare;
pub mod explore;
pub mod ilqr;
pub mod lqr;
pub mod open_loop;
pub mod trim;

use faer::{Col, ColRef};

use crate::learn::oracle::TrueModel;
use crate::learn::Model;
use crate::rng::TrialRng;
use crate::system::System;
use crate::task::Task;

/// Why a controller could not be built.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ControlError {
    /// The model's predictions or derivatives became NaN or infinite.
    #[error("model diverged: {0}")]
    Diverged(String),
    /// A Riccati equation had no stabilising solution.
    #[error("riccati failure: {0}")]
    Riccati(String),
    /// An iterative optimiser failed to make progress.
    #[error("optimiser failed: {0}")]
    NoConvergence(String),
    /// The controller does not apply to this system, model or task (dimensions, goal).
    #[error("unsupported: {0}")]
    Unsupported(String),
}

/// A state-feedback law u_t = π(t, x_t).
pub trait Policy: Send + Sync {
    /// The command (m) at step t and state x (n).
    fn act(&self, t: usize, x: ColRef<'_, f64>, rng: &mut TrialRng) -> Col<f64>;
}

/// Builds a policy from a model of the system.
pub trait Controller: Send + Sync {
    /// Registry name, e.g. `ilqr`.
    fn name(&self) -> &'static str;
    /// Optimises a policy for `task` on `model`. `system` supplies the cost's state error,
    /// the control bounds and the nominal initial state, never the true dynamics.
    ///
    /// # Errors
    /// [`ControlError`] when the model diverges or the optimisation fails.
    fn synthesize(
        &self,
        model: &dyn Model,
        system: &dyn System,
        task: &Task,
    ) -> Result<Box<dyn Policy>, ControlError>;

    /// The expert: this controller built on the true, noise-free dynamics (the `expert`
    /// reference and exploration policies). By default [`Controller::synthesize`] on
    /// [`TrueModel`], which is a model of the whole simulator state and so only stands for
    /// the observation when nothing is hidden. A controller that can plan on the simulator
    /// itself (the open-loop plan) overrides this for systems with hidden state.
    ///
    /// # Errors
    /// As [`Controller::synthesize`]; [`ControlError::Unsupported`] when the system hides
    /// part of its state and the controller has no expert path for that.
    fn expert(&self, system: &dyn System, task: &Task) -> Result<Box<dyn Policy>, ControlError> {
        if system.observed_dim() != system.state_dim() {
            return Err(ControlError::Unsupported(format!(
                "{} has no expert for {}: it observes {} of {} simulator states, so the true \
                 dynamics are not a model of the observation",
                self.name(),
                system.name(),
                system.observed_dim(),
                system.state_dim()
            )));
        }
        self.synthesize(&TrueModel::new(system), system, task)
    }
}

/// Clips `u` into the system's control bounds, if any.
pub fn clip_to_bounds(system: &dyn System, u: &mut Col<f64>) {
    if let Some((lo, hi)) = system.control_bounds() {
        for i in 0..u.nrows() {
            u[i] = u[i].clamp(lo[i], hi[i]);
        }
    }
}

/// The `zero` reference: the system's do-nothing command at every state.
pub struct ZeroPolicy<'a> {
    /// The system whose `zero_control` is applied.
    pub system: &'a dyn System,
}

impl Policy for ZeroPolicy<'_> {
    fn act(&self, _t: usize, x: ColRef<'_, f64>, _rng: &mut TrialRng) -> Col<f64> {
        self.system.zero_control(x)
    }
}

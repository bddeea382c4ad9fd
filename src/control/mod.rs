//! Controllers turn a learned [`Model`] and a [`Task`] into a [`Policy`] that runs on the
//! true system: iLQR about a nominal trajectory (cartpole), steady-state LQR (helicopter,
//! arm), an open-loop plan (Erratic), and the exploration policies.

pub mod dare;
pub mod explore;
pub mod ilqr;
pub mod lqr;
pub mod open_loop;
pub mod oracle;
pub mod trim;

use faer::{Col, ColRef};

use crate::learn::Model;
use crate::rng::TrialRng;
use crate::system::System;
use crate::task::Task;
use oracle::TrueModel;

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
    /// How good each expert is:
    /// - **iLQR** (cartpole) is a local optimiser: it overrides this to run to convergence
    ///   with its own cap and tolerance (`expert_max_iterations`, `expert_tolerance`) on the
    ///   cartpole's exact dual-number Jacobians, and reports how it ended
    ///   ([`Controller::expert_report`]). The result is a local optimum of the plan cost from
    ///   the all-zero initial controls, not a certified global one.
    /// - **LQR** (helicopter, arm) is exact for its problem: the DARE solved to 1e-14 about
    ///   the goal ([`dare`]), on the true model linearised at the goal (central differences of
    ///   the simulator step, see [`lqr`]). It is the optimal policy of the linearised
    ///   problem, not of the nonlinear system away from the goal.
    /// - **Open-loop** (Erratic): the proportional law toward the goal simulated on the
    ///   noise-free simulator, hidden velocities included ([`open_loop::OpenLoop::plan_on_simulator`]),
    ///   and replayed open-loop. It is the paper's planner with the true dynamics in place
    ///   of the learned ones, a heuristic: nothing optimises the task's cost, so it is not
    ///   optimal for it, and noise is not corrected (no feedback).
    ///
    /// # Errors
    /// As [`Controller::synthesize`]; [`ControlError::Unsupported`] when the system hides
    /// part of its state and the controller has no expert path for that.
    fn expert(&self, system: &dyn System, task: &Task) -> Result<Box<dyn Policy>, ControlError> {
        require_full_observation(self.name(), system)?;
        self.synthesize(&TrueModel::new(system), system, task)
    }

    /// [`Controller::expert`] with a note on how its optimisation ended (for summary.txt).
    /// By default the expert with no note; iLQR reports its iterations, last relative
    /// decrease, whether it converged and its plan cost.
    ///
    /// # Errors
    /// As [`Controller::expert`].
    fn expert_report(&self, system: &dyn System, task: &Task) -> Result<Expert, ControlError> {
        self.expert(system, task)
            .map(|policy| Expert { policy, note: None })
    }
}

/// An expert policy and how it was obtained.
pub struct Expert {
    /// The policy.
    pub policy: Box<dyn Policy>,
    /// One line on how the expert's optimisation ended, when there is something to say.
    pub note: Option<String>,
}

/// The check of the default [`Controller::expert`]: [`TrueModel`] models the whole
/// simulator state, so it is a model of the observation only when nothing is hidden.
///
/// # Errors
/// [`ControlError::Unsupported`] when the system observes fewer coordinates than it has.
pub fn require_full_observation(controller: &str, system: &dyn System) -> Result<(), ControlError> {
    if system.observed_dim() != system.state_dim() {
        return Err(ControlError::Unsupported(format!(
            "{controller} has no expert for {}: it observes {} of {} simulator states, so the \
             true dynamics are not a model of the observation",
            system.name(),
            system.observed_dim(),
            system.state_dim()
        )));
    }
    Ok(())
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

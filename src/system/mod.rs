//! The true plants (simulators). A [`System`] holds no state: the trial owns the
//! trajectories. Simulators are deterministic given the random generator, and noise-free
//! when no generator is passed.

pub mod cartpole;
pub mod helicopter;

use std::sync::Arc;

use faer::{Col, ColRef};

use crate::rng::TrialRng;

/// An owned error-state map e = δ(x; x̄) (see [`System::state_error`]): arguments `(x, x_ref)`.
pub type StateErrorFn = Arc<dyn Fn(ColRef<'_, f64>, ColRef<'_, f64>) -> Col<f64> + Send + Sync>;

/// A simulated plant x_{t+1} = f(x_t, u_t) + w_t, one control period per step.
pub trait System: Send + Sync {
    /// Registry name, e.g. `cartpole`.
    fn name(&self) -> &'static str;
    /// Number of state coordinates n.
    fn state_dim(&self) -> usize;
    /// Number of control inputs m.
    fn control_dim(&self) -> usize;
    /// Control period in seconds.
    fn dt(&self) -> f64;
    /// A draw from the system's own initial-state distribution (n).
    fn sample_initial_state(&self, rng: &mut TrialRng) -> Col<f64>;
    /// The mean (nominal) initial state (n), used to plan.
    fn nominal_initial_state(&self) -> Col<f64>;
    /// One control period from `x` (n) under the command `u` (m). With `rng` the
    /// transition and actuation noise are drawn from it; with `None` the step is noise-free.
    fn step(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, rng: Option<&mut TrialRng>) -> Col<f64>;

    /// Box limits `(lower, upper)` on the command (m each), if the actuators saturate.
    fn control_bounds(&self) -> Option<(Col<f64>, Col<f64>)> {
        None
    }
    /// The "do nothing" command at `x` for the `zero` reference (zero force, trim, ...).
    fn zero_control(&self, _x: ColRef<'_, f64>) -> Col<f64> {
        Col::zeros(self.control_dim())
    }
    /// The deviation of `x` from the reference `x_ref` that the quadratic cost (Eq. 6)
    /// weighs, of length n. Plain difference by default; the helicopter uses its error-state.
    fn state_error(&self, x: ColRef<'_, f64>, x_ref: ColRef<'_, f64>) -> Col<f64> {
        Col::from_fn(x.nrows(), |i| x[i] - x_ref[i])
    }
    /// The inverse of [`System::state_error`]: the state x with `state_error(x, x_ref) = err`.
    /// Plain sum by default; override together with `state_error`.
    fn compose(&self, x_ref: ColRef<'_, f64>, err: ColRef<'_, f64>) -> Col<f64> {
        Col::from_fn(x_ref.nrows(), |i| x_ref[i] + err[i])
    }
    /// Index of an error-state coordinate that is identically 1 (an affine constant, as the
    /// helicopter's δ₂₀), if any. LQR drops it from the cost and uses it for the offset.
    fn state_error_constant(&self) -> Option<usize> {
        None
    }
    /// An owned copy of [`System::state_error`] that outlives the borrow of the system, for
    /// policies returned as `Box<dyn Policy>`. It must agree with `state_error`: override
    /// both together. Plain difference by default.
    fn state_error_fn(&self) -> StateErrorFn {
        Arc::new(|x, x_ref| Col::from_fn(x.nrows(), |i| x[i] - x_ref[i]))
    }
    /// True when `x` has left the region where the simulator is meaningful (a crash, a
    /// blow-up). A roll-out stops there and its cost is capped.
    fn is_failed(&self, x: ColRef<'_, f64>) -> bool {
        !x.iter().all(|v| v.is_finite())
    }
    /// Maps a predicted state back onto the state manifold (e.g. renormalises a
    /// quaternion). Identity by default.
    fn project(&self, _x: &mut Col<f64>) {}
}

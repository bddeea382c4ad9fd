//! The [`System`] trait: a true plant (simulator). A system holds no state: the trial owns
//! the trajectories. Simulators are deterministic given the random generator, and
//! noise-free when no generator is passed.
//!
//! # Simulator state and observation
//! A simulator may carry more state than the learner is allowed to see: the Erratic base
//! tracks its commanded velocities with a lag, so its simulator state is (x, y, θ, v, ω)
//! while the paper's learner, cost and controller work on (x, y, θ) alone — the lag is an
//! unmodelled effect, as on the real robot. The contract:
//!
//! - **Simulator state** s, of length [`System::state_dim`]: what [`System::step`],
//!   [`System::sample_initial_state`], [`System::nominal_initial_state`] and
//!   [`System::is_failed`] take and return. Only the trial loop handles it.
//! - **Observation** x = [`System::observe`]\(s), of length [`System::observed_dim`]: what
//!   trajectories record for learning, what models predict, what the task's reference and
//!   cost weights are sized for, and what policies receive in `act`. [`System::zero_control`],
//!   [`System::state_error`] and [`System::project`] take observations.
//!
//! The defaults make the two the same (identity `observe`, `observed_dim = state_dim`), so
//! a fully observed system (cartpole, helicopter, arm) needs nothing extra. A controller
//! plans from `observe(nominal_initial_state())`.

use std::sync::Arc;

use faer::{Col, ColRef, Mat};

use crate::rng::TrialRng;

/// An owned error-state map e = δ(x; x̄) (see [`System::state_error`]): arguments `(x, x_ref)`.
pub type StateErrorFn = Arc<dyn Fn(ColRef<'_, f64>, ColRef<'_, f64>) -> Col<f64> + Send + Sync>;

/// A simulated plant x_{t+1} = f(x_t, u_t) + w_t, one control period per step.
pub trait System: Send + Sync {
    /// Registry name, e.g. `cartpole`.
    fn name(&self) -> &'static str;
    /// Number of simulator state coordinates (see the module docs; the learner sees
    /// [`System::observed_dim`]).
    fn state_dim(&self) -> usize;
    /// Number of control inputs m.
    fn control_dim(&self) -> usize;
    /// Control period in seconds.
    fn dt(&self) -> f64;
    /// A draw from the system's own initial-state distribution (simulator state).
    fn sample_initial_state(&self, rng: &mut TrialRng) -> Col<f64>;
    /// The mean (nominal) initial simulator state; controllers plan from its observation.
    fn nominal_initial_state(&self) -> Col<f64>;
    /// One control period from the simulator state `x` under the command `u` (m). With
    /// `rng` the transition and actuation noise are drawn from it; with `None` the step is
    /// noise-free.
    fn step(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, rng: Option<&mut TrialRng>) -> Col<f64>;

    /// [`System::step`] of B simulator states at once: `x` holds them back to back (B ×
    /// `state_dim`) and is advanced in place under `u` (B × `control_dim`); with `rngs`, state
    /// k draws its noise from `rngs[k]` (B generators) exactly as `step` would, without it the
    /// step is noise-free. The same bits as B calls of `step`; systems override it to advance
    /// the states on lanes (lockstep roll-outs).
    fn step_batch(&self, x: &mut [f64], u: &[f64], mut rngs: Option<&mut [&mut TrialRng]>) {
        let (n, m) = (self.state_dim(), self.control_dim());
        if n == 0 {
            return;
        }
        for (k, s) in x.chunks_exact_mut(n).enumerate() {
            let uk = ColRef::from_slice(&u[k * m..(k + 1) * m]);
            let rng = rngs.as_deref_mut().map(|r| &mut *r[k]);
            let next = self.step(ColRef::from_slice(s), uk, rng);
            for (o, v) in s.iter_mut().zip(next.iter()) {
                *o = *v;
            }
        }
    }

    /// How many states [`System::step_batch`] advances for about the cost of one: the
    /// vector lanes of a system whose batch step runs on them, 1 (the default) for one that
    /// steps its states one by one. Planners may try that many candidates together;
    /// results never depend on it.
    fn batch_width(&self) -> usize {
        1
    }

    /// Number of observed coordinates n: the state the learner, the cost and the policies
    /// see. Defaults to [`System::state_dim`].
    fn observed_dim(&self) -> usize {
        self.state_dim()
    }
    /// The observation (n) of the simulator state `x`. Identity by default; otherwise a
    /// selection of coordinates, noise-free (observation noise, if any, belongs in `step`).
    fn observe(&self, x: ColRef<'_, f64>) -> Col<f64> {
        x.to_owned()
    }

    /// Box limits `(lower, upper)` on the command (m each), if the actuators saturate.
    fn control_bounds(&self) -> Option<(Col<f64>, Col<f64>)> {
        None
    }
    /// The "do nothing" command at the observation `x` for the `zero` reference (zero
    /// force, trim, ...).
    fn zero_control(&self, _x: ColRef<'_, f64>) -> Col<f64> {
        Col::zeros(self.control_dim())
    }
    /// The command that random exploration perturbs. The zero command by default; the
    /// helicopter returns the increment back to trim (u* − u_prev), so its random policy draws
    /// absolute controls u* + ε (docs/systems.md §7).
    fn explore_base(&self, x: ColRef<'_, f64>) -> Col<f64> {
        self.zero_control(x)
    }
    /// The deviation of the observation `x` from the reference `x_ref` that the quadratic
    /// cost (Eq. 6) weighs, of length n. Plain difference by default; the helicopter uses
    /// its error-state, the Erratic wraps its heading.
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
    /// True when the simulator state `x` has left the region where the simulator is
    /// meaningful (a crash, a blow-up). A roll-out stops there and its cost is capped.
    fn is_failed(&self, x: ColRef<'_, f64>) -> bool {
        !x.iter().all(|v| v.is_finite())
    }
    /// Exact Jacobians (∂s'/∂s (n × n), ∂s'/∂u (n × m)) of the noise-free step
    /// s' = `step(s, u, None)` at (s, u), if the system can give them. `None` by default:
    /// [`crate::control::oracle::TrueModel`] then falls back on central differences of `step`.
    /// The cartpole overrides it with dual numbers ([`super::dual`]).
    fn step_jacobians(
        &self,
        _x: ColRef<'_, f64>,
        _u: ColRef<'_, f64>,
    ) -> Option<(Mat<f64>, Mat<f64>)> {
        None
    }
    /// [`System::step_jacobians`] at every (s_t, u_t) of `xs` and `us`, in order, each with
    /// the bits of a single call; `None` when the system has no exact Jacobians. Systems
    /// override it to compute them on lanes.
    fn step_jacobians_along(
        &self,
        xs: &[Col<f64>],
        us: &[Col<f64>],
    ) -> Option<Vec<(Mat<f64>, Mat<f64>)>> {
        xs.iter()
            .zip(us)
            .map(|(x, u)| self.step_jacobians(x.as_ref(), u.as_ref()))
            .collect()
    }
    /// Maps a predicted observation back onto the state manifold (e.g. renormalises a
    /// quaternion); `x` holds its n entries. Identity by default.
    fn project(&self, _x: &mut [f64]) {}
}

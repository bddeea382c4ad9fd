//! Open-loop trajectory control for a wheeled base (the Erratic of Fig. 4, §3.2): "we compute the
//! control sequence by simulating the learned dynamics model f̂ with a simple proportional
//! controller" and apply it open-loop on the robot. From the system's nominal initial
//! observation the learned model is rolled forward under a proportional law toward the
//! goal position (the task's final reference, x̄_T), recording u_0 … u_{T−1}; the policy
//! then replays that sequence and ignores the measured state.
//!
//! Observations are (x, y, θ, …): the first two coordinates are the position and the third
//! the heading; commands are (v, ω).

use faer::{Col, ColRef};
use serde::{Deserialize, Serialize};

use super::{clip_to_bounds, ControlError, Controller, Policy};
use crate::check::Invalid;
use crate::learn::Model;
use crate::planar::wrap_angle;
use crate::rng::TrialRng;
use crate::system::System;
use crate::task::Task;

/// Gains and speed limits of the proportional law used to plan.
///
/// With ρ the distance to the goal and α the bearing of the goal relative to the heading
/// (wrapped to [−π, π)): v = clip(k_v ρ cos α, ±v_max), ω = clip(k_ω α, ±ω_max), then
/// clipped to the system's control bounds. cos α makes the robot turn on the spot when the
/// goal is abeam and back up when it is behind.
///
#[doc = include_str!("../keys/controller.open_loop.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct OpenLoop {
    /// Forward gain, (m/s)/m.
    pub k_v: f64,
    /// Turning gain, (rad/s)/rad.
    pub k_omega: f64,
    /// Forward speed limit, m/s.
    pub v_max: f64,
    /// Turn-rate limit, rad/s.
    pub omega_max: f64,
}

crate::kind::keys!(OpenLoop, "../keys/controller.open_loop.md");

impl Default for OpenLoop {
    fn default() -> Self {
        Self {
            k_v: 0.5,
            k_omega: 1.5,
            v_max: 0.4,
            omega_max: 0.8,
        }
    }
}

/// Replays a fixed command sequence: u_t = `controls[t]`, the zero command past its end.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenLoopPolicy {
    /// u_0 … u_{T−1}.
    pub controls: Vec<Col<f64>>,
    /// The command after the plan has run out (zeros).
    pub rest: Col<f64>,
}

impl Policy for OpenLoopPolicy {
    fn act(&self, t: usize, _x: ColRef<'_, f64>, _rng: &mut TrialRng) -> Col<f64> {
        self.controls.get(t).unwrap_or(&self.rest).clone()
    }
}

impl OpenLoop {
    /// Checks ranges; returns the offending key (relative to the section) and why.
    ///
    /// # Errors
    /// `(key, message)` for the first invalid parameter.
    pub fn validate(&self) -> Result<(), Invalid> {
        use crate::check::*;
        non_negative("k_v", self.k_v)?;
        non_negative("k_omega", self.k_omega)?;
        positive("v_max", self.v_max)?;
        positive("omega_max", self.omega_max)?;
        Ok(())
    }

    /// The proportional command (v, ω) at observation `x` toward the position `goal`.
    pub fn command(&self, x: ColRef<'_, f64>, goal: [f64; 2]) -> Col<f64> {
        let (dx, dy) = (goal[0] - x[0], goal[1] - x[1]);
        let rho = dx.hypot(dy);
        let alpha = wrap_angle(dy.atan2(dx) - x[2]);
        let v = (self.k_v * rho * alpha.cos()).clamp(-self.v_max, self.v_max);
        let w = (self.k_omega * alpha).clamp(-self.omega_max, self.omega_max);
        Col::from_fn(2, |i| [v, w][i])
    }

    /// The plan u_0 … u_{T−1}: the learned model rolled out from the nominal initial
    /// observation under [`OpenLoop::command`] toward the position of x̄_T.
    ///
    /// # Errors
    /// [`ControlError::Unsupported`] unless the model and system have 2 controls and at
    /// least 3 observed coordinates; [`ControlError::Diverged`] when a prediction is not
    /// finite.
    pub fn plan(
        &self,
        model: &dyn Model,
        system: &dyn System,
        task: &Task,
    ) -> Result<Vec<Col<f64>>, ControlError> {
        check_shapes(system)?;
        let n = system.observed_dim();
        if model.control_dim() != 2 || model.state_dim() != n {
            return Err(ControlError::Unsupported(format!(
                "open_loop: system {} observes {n} states with {} controls, the model has {} \
                 states and {} controls",
                system.name(),
                system.control_dim(),
                model.state_dim(),
                model.control_dim()
            )));
        }
        let x0 = system.observe(system.nominal_initial_state().as_ref());
        self.simulate(
            system,
            task,
            x0,
            |x, u| {
                let mut next = model.predict(x, u);
                system.project(crate::data::values_mut(&mut next));
                next
            },
            |x| x.to_owned(),
        )
    }

    /// The expert's plan: the same proportional law simulated on the noise-free simulator
    /// itself, from the nominal initial simulator state. The planner carries the hidden
    /// simulator state (a base's actual velocities) from step to step, and the law
    /// sees only its observation, exactly as it sees a learned model's prediction in
    /// [`OpenLoop::plan`]. So the expert differs from the learned plans only in the dynamics
    /// it plans with.
    ///
    /// # Errors
    /// As [`OpenLoop::plan`].
    pub fn plan_on_simulator(
        &self,
        system: &dyn System,
        task: &Task,
    ) -> Result<Vec<Col<f64>>, ControlError> {
        check_shapes(system)?;
        self.simulate(
            system,
            task,
            system.nominal_initial_state(),
            |s, u| system.step(s, u, None),
            |s| system.observe(s),
        )
    }

    /// Runs the proportional law for the task's horizon on the dynamics `step` from `s0`,
    /// the law seeing `observe(s)`; returns the commands.
    fn simulate(
        &self,
        system: &dyn System,
        task: &Task,
        s0: Col<f64>,
        step: impl Fn(ColRef<'_, f64>, ColRef<'_, f64>) -> Col<f64>,
        observe: impl Fn(ColRef<'_, f64>) -> Col<f64>,
    ) -> Result<Vec<Col<f64>>, ControlError> {
        let goal_ref = task.reference_at(task.horizon);
        if goal_ref.nrows() < 2 {
            return Err(ControlError::Unsupported(format!(
                "open_loop needs a goal position, the task's reference has {} entries",
                goal_ref.nrows()
            )));
        }
        let goal = [goal_ref[0], goal_ref[1]];
        let mut s = s0;
        let mut controls = Vec::with_capacity(task.horizon);
        for t in 0..task.horizon {
            let x = observe(s.as_ref());
            let mut u = self.command(x.as_ref(), goal);
            clip_to_bounds(system, &mut u);
            let next = step(s.as_ref(), u.as_ref());
            if !next.iter().all(|v| v.is_finite()) {
                return Err(ControlError::Diverged(format!(
                    "open-loop plan: the prediction at step {t} is not finite"
                )));
            }
            controls.push(u);
            s = next;
        }
        Ok(controls)
    }
}

/// The open-loop plan needs (x, y, θ, …) observations and (v, ω) commands.
fn check_shapes(system: &dyn System) -> Result<(), ControlError> {
    if system.control_dim() != 2 || system.observed_dim() < 3 {
        return Err(ControlError::Unsupported(format!(
            "open_loop needs (x, y, θ, …) observations and (v, ω) commands; system {} \
             observes {} states with {} controls",
            system.name(),
            system.observed_dim(),
            system.control_dim()
        )));
    }
    Ok(())
}

impl Controller for OpenLoop {
    fn name(&self) -> &'static str {
        "open_loop"
    }
    fn synthesize(
        &self,
        model: &dyn Model,
        system: &dyn System,
        task: &Task,
    ) -> Result<Box<dyn Policy>, ControlError> {
        let controls = self.plan(model, system, task)?;
        Ok(Box::new(OpenLoopPolicy {
            controls,
            rest: Col::zeros(system.control_dim()),
        }))
    }
    /// The plan made with the noise-free simulator ([`OpenLoop::plan_on_simulator`]); works
    /// whether or not the system hides state.
    fn expert(&self, system: &dyn System, task: &Task) -> Result<Box<dyn Policy>, ControlError> {
        let controls = self.plan_on_simulator(system, task)?;
        Ok(Box::new(OpenLoopPolicy {
            controls,
            rest: Col::zeros(system.control_dim()),
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_row_is_validated() {
        assert_eq!(OpenLoop::default().validate(), Ok(()));
        type Bad = fn(&mut OpenLoop);
        let cases: [(&str, Bad); 4] = [
            ("k_v", |c| c.k_v = -1.0),
            ("k_omega", |c| c.k_omega = f64::NAN),
            ("v_max", |c| c.v_max = 0.0),
            ("omega_max", |c| c.omega_max = -0.5),
        ];
        for (key, bad) in cases {
            let mut c = OpenLoop::default();
            bad(&mut c);
            assert_eq!(c.validate().map_err(|e| e.field), Err(key.to_string()));
        }
    }
}

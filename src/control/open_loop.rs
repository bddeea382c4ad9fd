//! Open-loop trajectory control for the Erratic base (Fig. 4, §3.2): "we compute the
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
use crate::rng::TrialRng;
use crate::system::erratic::wrap_angle;
use crate::system::System;
use crate::task::Task;

/// Gains and speed limits of the proportional law used to plan.
///
/// With ρ the distance to the goal and α the bearing of the goal relative to the heading
/// (wrapped to [−π, π)): v = clip(k_v ρ cos α, ±v_max), ω = clip(k_ω α, ±ω_max), then
/// clipped to the system's control bounds. cos α makes the robot turn on the spot when the
/// goal is abeam and back up when it is behind.
///
/// | name | default | meaning | valid range |
/// |---|---|---|---|
/// | `k_v` | 0.5 | forward gain, (m/s)/m | ≥ 0 |
/// | `k_omega` | 1.5 | turning gain, (rad/s)/rad | ≥ 0 |
/// | `v_max` | 0.4 | forward speed limit of the plan, m/s | > 0 |
/// | `omega_max` | 0.8 | turn-rate limit of the plan, rad/s | > 0 |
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
    /// simulator state (the Erratic's actual velocities) from step to step, and the law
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
    use crate::system::erratic::{unicycle_arc, Erratic};
    use faer::Mat;
    use rand::SeedableRng;

    /// The exact kinematic unicycle as a "learned" model, or one that blows up.
    struct Unicycle {
        dt: f64,
        controls: usize,
        broken: bool,
    }

    impl Model for Unicycle {
        fn state_dim(&self) -> usize {
            3
        }
        fn control_dim(&self) -> usize {
            self.controls
        }
        fn predict(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64> {
            if self.broken {
                return Col::from_fn(3, |_| f64::NAN);
            }
            let p = unicycle_arc([x[0], x[1], x[2]], u[0], u[1], self.dt);
            Col::from_fn(3, |i| p[i])
        }
        fn jacobians(&self, _x: ColRef<'_, f64>, _u: ColRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
            (Mat::identity(3, 3), Mat::zeros(3, self.controls))
        }
    }

    fn task(goal: Col<f64>, horizon: usize) -> Task {
        Task {
            horizon,
            q: vec![1.0, 1.0, 0.0],
            r: vec![0.0, 0.0],
            qf: vec![1.0, 1.0, 0.0],
            reference: vec![goal; horizon + 1],
            cost_cap: 1e6,
        }
    }

    fn model(sys: &Erratic) -> Unicycle {
        Unicycle {
            dt: sys.dt,
            controls: 2,
            broken: false,
        }
    }

    #[test]
    fn plan_on_the_exact_model_reaches_the_goal() {
        let sys = Erratic::default();
        let t = task(sys.goal_state(), 120);
        let plan = OpenLoop::default().plan(&model(&sys), &sys, &t).unwrap();
        assert_eq!(plan.len(), 120);
        let end = model(&sys).rollout(Col::<f64>::zeros(3).as_ref(), &plan);
        let miss = (end[120][0] - 1.5).hypot(end[120][1] - 1.0);
        // Measured miss 6.4e-3 m after 12 s (1.8 m away, approach time constant 1/k_v = 2 s).
        assert!(miss < 0.02, "missed the goal by {miss} m");
        let (lo, hi) = sys.control_bounds().unwrap();
        assert!(plan
            .iter()
            .all(|u| (0..2).all(|i| u[i] >= lo[i] && u[i] <= hi[i])));
    }

    #[test]
    fn policy_replays_the_plan_whatever_the_state() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<(OpenLoop, OpenLoopPolicy)>();
        let sys = Erratic::default();
        let t = task(sys.goal_state(), 30);
        let ctl = OpenLoop::default();
        let plan = ctl.plan(&model(&sys), &sys, &t).unwrap();
        let policy = ctl.synthesize(&model(&sys), &sys, &t).unwrap();
        let mut rng = TrialRng::seed_from_u64(0);
        let far = Col::from_fn(3, |i| [5.0, -3.0, 2.0][i]);
        for (k, u) in plan.iter().enumerate() {
            assert_eq!(&policy.act(k, Col::<f64>::zeros(3).as_ref(), &mut rng), u);
            assert_eq!(&policy.act(k, far.as_ref(), &mut rng), u);
        }
        assert_eq!(policy.act(30, far.as_ref(), &mut rng), Col::<f64>::zeros(2));
    }

    #[test]
    fn replaying_on_the_ideal_robot_matches_the_plan_and_the_lag_degrades_it() {
        let ideal = Erratic {
            time_constant: vec![0.0, 0.0],
            accel_limit: vec![f64::INFINITY; 2],
            speed_limit: vec![f64::INFINITY; 2],
            ..Erratic::default()
        };
        let t = task(ideal.goal_state(), 120);
        let plan = OpenLoop::default()
            .plan(&model(&ideal), &ideal, &t)
            .unwrap();
        let planned = model(&ideal).rollout(Col::<f64>::zeros(3).as_ref(), &plan)[120].clone();
        let run = |sys: &Erratic| {
            let mut s = sys.nominal_initial_state();
            for u in &plan {
                s = sys.step(s.as_ref(), u.as_ref(), None);
            }
            (s[0] - planned[0]).hypot(s[1] - planned[1])
        };
        // Measured: 8e-16 m on the ideal robot; 1.0e-2 m off the plan with the default lag and
        // limits (the plan itself ends 6.4e-3 m from the goal).
        assert!(run(&ideal) < 1e-12);
        assert!(run(&Erratic::default()) > 5e-3);
    }

    #[test]
    fn diverging_model_and_wrong_shapes_are_errors() {
        let sys = Erratic::default();
        let t = task(sys.goal_state(), 10);
        let broken = Unicycle {
            broken: true,
            ..model(&sys)
        };
        assert!(matches!(
            OpenLoop::default().plan(&broken, &sys, &t),
            Err(ControlError::Diverged(_))
        ));
        let one_input = Unicycle {
            controls: 1,
            ..model(&sys)
        };
        assert!(matches!(
            OpenLoop::default().plan(&one_input, &sys, &t),
            Err(ControlError::Unsupported(_))
        ));
    }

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

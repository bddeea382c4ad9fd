//! The open-loop planner (`control::open_loop`) on the Erratic base: it reaches the goal on
//! the exact kinematic model, replays its plan whatever the state, and the robot's hidden
//! velocity lag degrades the replay. Here, above both the controller and the plant.

use dad::control::open_loop::{OpenLoop, OpenLoopPolicy};
use dad::control::{ControlError, Controller};
use dad::learn::Model;
use dad::planar::unicycle_arc;
use dad::rng::TrialRng;
use dad::system::erratic::Erratic;
use dad::system::System;
use dad::task::Task;
use faer::{Col, ColRef, Mat};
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

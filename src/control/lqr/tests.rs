//! Tests of [`super`].

use super::*;
use crate::control::oracle::TrueModel;
use crate::rng::{stream, Purpose};
use faer::mat;

/// x⁺ = A x + B u + d with plain-difference error and optional bounds.
struct Affine {
    a: Mat<f64>,
    b: Mat<f64>,
    d: Col<f64>,
    bound: Option<f64>,
}
impl System for Affine {
    fn name(&self) -> &'static str {
        "affine"
    }
    fn state_dim(&self) -> usize {
        self.a.nrows()
    }
    fn control_dim(&self) -> usize {
        self.b.ncols()
    }
    fn dt(&self) -> f64 {
        0.1
    }
    fn sample_initial_state(&self, _rng: &mut TrialRng) -> Col<f64> {
        Col::zeros(self.state_dim())
    }
    fn nominal_initial_state(&self) -> Col<f64> {
        Col::zeros(self.state_dim())
    }
    fn step(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, _: Option<&mut TrialRng>) -> Col<f64> {
        &self.a * x + &self.b * u + &self.d
    }
    fn control_bounds(&self) -> Option<(Col<f64>, Col<f64>)> {
        let m = self.control_dim();
        self.bound
            .map(|b| (Col::from_fn(m, |_| -b), Col::from_fn(m, |_| b)))
    }
}

/// A damped double integrator pair (position, velocity) × 2 with 2 inputs.
fn plant(d: [f64; 4]) -> Affine {
    let (h, k) = (0.1, 0.98);
    let a = mat![
        [1.0, h, 0.0, 0.0],
        [0.0, k, 0.3, 0.0],
        [0.0, 0.0, 1.0, h],
        [0.0, 0.0, 0.2, 1.01],
    ];
    let b = mat![[0.0, 0.0], [h, 0.0], [0.0, 0.0], [0.02, h]];
    Affine {
        a,
        b,
        d: Col::from_fn(4, |i| d[i]),
        bound: None,
    }
}
fn task(goal: [f64; 4]) -> Task {
    Task {
        horizon: 10,
        q: vec![1.0, 0.1, 2.0, 0.1],
        r: vec![0.5, 0.2],
        qf: vec![0.0; 4],
        reference: vec![Col::from_fn(4, |i| goal[i])],
        cost_cap: 1e6,
    }
}
fn exact() -> Lqr {
    Lqr {
        r_ridge: 0.0,
        ..Lqr::default()
    }
}
fn rng() -> TrialRng {
    stream(0, 0, Purpose::Control, 0)
}

#[test]
fn linear_plant_gets_the_dare_gain_and_no_offset() {
    let sys = plant([0.0; 4]);
    let t = task([0.0; 4]);
    let pi = exact().solve(&TrueModel::new(&sys), &sys, &t).unwrap();
    let q = Mat::from_fn(4, 4, |i, j| if i == j { t.q[i] } else { 0.0 });
    let r = Mat::from_fn(2, 2, |i, j| if i == j { t.r[i] } else { 0.0 });
    let sol = dare::solve(
        sys.a.as_ref(),
        sys.b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
        &DareOptions::default(),
    )
    .unwrap();
    assert!(
        (&pi.feedback + &sol.k).norm_max() < 1e-8,
        "{:?}",
        (&pi.feedback + &sol.k).norm_max()
    );
    assert!((&pi.p - &sol.x).norm_max() < 1e-8 * sol.x.norm_max());
    assert!(pi.feedforward.norm_max() < 1e-12 && pi.residual < 1e-12 && pi.rho < 1.0);
    assert!(
        pi.act(0, Col::<f64>::zeros(4).as_ref(), &mut rng())
            .norm_max()
            < 1e-12
    );
}

#[test]
fn drift_without_a_constant_coordinate_gives_the_augmented_recursion_limit() {
    let sys = plant([0.01, -0.05, 0.0, 0.03]);
    let goal = [1.0, 0.0, -0.5, 0.0];
    let t = task(goal);
    let pi = exact().solve(&TrueModel::new(&sys), &sys, &t).unwrap();
    // Finite-horizon Riccati recursion on z = [x − x̄; 1], Ā = [[A, c], [0, 1]].
    let xg = Col::from_fn(4, |i| goal[i]);
    let c = &sys.a * &xg + &sys.d - &xg;
    let abar = Mat::from_fn(5, 5, |i, j| match (i, j) {
        (4, 4) => 1.0,
        (4, _) => 0.0,
        (_, 4) => c[i],
        _ => sys.a[(i, j)],
    });
    let bbar = Mat::from_fn(5, 2, |i, j| if i < 4 { sys.b[(i, j)] } else { 0.0 });
    let qbar = Mat::from_fn(5, 5, |i, j| if i == j && i < 4 { t.q[i] } else { 0.0 });
    let r = Mat::from_fn(2, 2, |i, j| if i == j { t.r[i] } else { 0.0 });
    let (mut p, mut k) = (Mat::<f64>::zeros(5, 5), Mat::<f64>::zeros(2, 5));
    for _ in 0..3000 {
        let m = &r + bbar.transpose() * &p * &bbar;
        k = -m
            .llt(Side::Lower)
            .unwrap()
            .solve(bbar.transpose() * &p * &abar);
        let acl = &abar + &bbar * &k;
        p = &qbar + k.transpose() * &r * &k + acl.transpose() * &p * &acl;
    }
    for i in 0..2 {
        for j in 0..4 {
            assert!((pi.feedback[(i, j)] - k[(i, j)]).abs() < 1e-9);
        }
        assert!(
            (pi.feedforward[i] - k[(i, 4)]).abs() < 1e-9,
            "{} vs {}",
            pi.feedforward[i],
            k[(i, 4)]
        );
    }
    assert!(pi.feedforward.norm_max() > 1e-3);
    // The affine closed loop settles at a fixed point of the true (affine) plant.
    let mut x = Col::<f64>::zeros(4);
    for s in 0..2000 {
        x = sys.step(x.as_ref(), pi.act(s, x.as_ref(), &mut rng()).as_ref(), None);
    }
    let x2 = sys.step(x.as_ref(), pi.act(0, x.as_ref(), &mut rng()).as_ref(), None);
    assert!((&x2 - &x).norm_max() < 1e-10);
}

#[test]
fn clips_to_bounds_and_reports_bad_inputs() {
    let mut sys = plant([0.0; 4]);
    sys.bound = Some(0.1);
    let pi = exact()
        .synthesize(&TrueModel::new(&sys), &sys, &task([0.0; 4]))
        .unwrap();
    let u = pi.act(0, Col::from_fn(4, |_| 100.0).as_ref(), &mut rng());
    assert!(u.iter().all(|v| v.abs() <= 0.1) && u.norm_max() == 0.1);
    let mut t = task([0.0; 4]);
    t.q.pop();
    assert!(matches!(
        exact().solve(&TrueModel::new(&sys), &sys, &t),
        Err(ControlError::Riccati(_))
    ));
    // Uncontrollable unstable mode: no stabilising solution.
    let mut bad = plant([0.0; 4]);
    bad.a[(0, 0)] = 1.5;
    bad.a[(0, 1)] = 0.0;
    let e = exact().solve(&TrueModel::new(&bad), &bad, &task([0.0; 4]));
    assert!(matches!(e, Err(ControlError::Riccati(_))), "{:?}", e.err());
    let nan = Affine {
        d: Col::from_fn(4, |_| f64::NAN),
        ..plant([0.0; 4])
    };
    let e = exact().solve(&TrueModel::new(&nan), &nan, &task([0.0; 4]));
    assert!(matches!(e, Err(ControlError::Diverged(_))));
    assert_eq!(Lqr::default().name(), "lqr");
}

#[test]
fn policy_and_parameters_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Lqr>();
    check::<LqrPolicy>();
    check::<TrueModel<'static>>();
}

#[test]
fn defaults_validate_and_each_bad_key_is_named() {
    assert_eq!(Lqr::default().validate(), Ok(()));
    let d = Lqr::default;
    let bad = [
        (
            "r_ridge",
            Lqr {
                r_ridge: -1.0,
                ..d()
            },
        ),
        (
            "error_map_step",
            Lqr {
                error_map_step: 0.0,
                ..d()
            },
        ),
        (
            "error_map_step",
            Lqr {
                error_map_step: 0.1,
                ..d()
            },
        ),
        (
            "stability_margin",
            Lqr {
                stability_margin: 0.6,
                ..d()
            },
        ),
    ];
    for (key, l) in bad {
        assert_eq!(l.validate().unwrap_err().field, key);
    }
    let l: Lqr = toml::from_str("r_ridge = 0.0").unwrap();
    assert_eq!(
        l,
        Lqr {
            r_ridge: 0.0,
            ..d()
        }
    );
    assert!(toml::from_str::<Lqr>("ridge = 1.0").is_err());
    let l: Lqr = toml::from_str("trim = \"least_squares\"").unwrap();
    assert_eq!(l.trim, Trim::LeastSquares);
    assert!(toml::from_str::<Lqr>("trim = \"gravity\"").is_err());
}

#[test]
fn least_squares_trim_removes_a_drift_the_inputs_can_cancel() {
    // d = B w: holding the goal 0 needs ū = −w, after which the drift is 0 and so is k.
    let mut sys = plant([0.0; 4]);
    let w = Col::from_fn(2, |i| [0.3, -0.2][i]);
    sys.d = &sys.b * &w;
    let t = task([0.0; 4]);
    let ctl = Lqr {
        trim: Trim::LeastSquares,
        ..exact()
    };
    let pi = ctl.solve(&TrueModel::new(&sys), &sys, &t).unwrap();
    assert!((&pi.u_ref + &w).norm_max() < 1e-9, "{:?}", pi.u_ref);
    assert!(pi.feedforward.norm_max() < 1e-9);
    // With the default trim the same plant needs a non-zero affine term.
    let zero = exact().solve(&TrueModel::new(&sys), &sys, &t).unwrap();
    assert!(zero.feedforward.norm_max() > 1e-3);
}

#[test]
fn ignoring_the_drift_drops_the_feed_forward_and_keeps_the_gain() {
    // A drift no input cancels exactly (d not in the range of B): the affine policy
    // feeds forward against it, the `ignore` policy does not; K is the same.
    let mut sys = plant([0.0; 4]);
    sys.d = Col::from_fn(sys.a.nrows(), |i| 0.05 * (i as f64 + 1.0));
    let t = task([0.0; 4]);
    let affine = exact().solve(&TrueModel::new(&sys), &sys, &t).unwrap();
    let ignore = Lqr {
        drift: Drift::Ignore,
        ..exact()
    }
    .solve(&TrueModel::new(&sys), &sys, &t)
    .unwrap();
    assert!(affine.feedforward.norm_max() > 1e-3);
    assert_eq!(ignore.feedforward.norm_max(), 0.0);
    assert!((&affine.feedback - &ignore.feedback).norm_max() < 1e-12);
    let l: Lqr = toml::from_str("drift = \"ignore\"").unwrap();
    assert_eq!(l.drift, Drift::Ignore);
    assert!(toml::from_str::<Lqr>("drift = \"cancel\"").is_err());
}

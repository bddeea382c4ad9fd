//! The helicopter's reference checks that need the linearisation and the expert LQR
//! (docs/systems.md, the helicopter's sanity checks): B at hover, the open-loop spectrum, the
//! expert gains, basin and cost. They sit above the plant and the controller, so here.

use faer::prelude::*;
use faer::{Col, ColRef, Mat};

use dad::control::lqr::{linearize, Lqr, LqrPolicy};
use dad::control::oracle::TrueModel;
use dad::control::Policy;
use dad::learn::Model;
use dad::rng::{stream, Purpose};
use dad::system::helicopter::*;
use dad::system::System;

fn heli() -> Helicopter {
    Helicopter::default()
}
fn zero4() -> Col<f64> {
    Col::zeros(4)
}
fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter().zip(b).all(|(a, b)| (a - b).abs() <= tol)
}

#[test]
fn b_at_hover_matches_the_control_derivatives() {
    let h = heli();
    let xs = h.trim_state();
    let lin = linearize(&TrueModel::new(&h), &h, xs.as_ref(), zero4().as_ref(), 1e-6).unwrap();
    assert_eq!(lin.keep.len(), 20);
    let b = &lin.b;
    for j in 0..4 {
        for i in 0..8 {
            let want = if i % 4 == j { 1.0 } else { 0.0 };
            assert!(
                (b[(i, j)] - want).abs() < 1e-9,
                "b[{i},{j}] = {}",
                b[(i, j)]
            );
        }
    }
    let phi = Helicopter::trim_roll();
    let want = [
        (14, 0, 0.66),
        (15, 1, -0.4605),
        (16, 2, 0.742),
        (10, 3, 0.05 * FZ[2] * phi.cos() / MASS),
        (9, 3, -0.05 * FZ[2] * phi.sin() / MASS),
    ];
    for (i, j, v) in want {
        assert!(
            (b[(i, j)] - v).abs() < 1e-8 * v.abs().max(1.0),
            "b[{i},{j}]"
        );
    }
    assert!((b[(10, 3)] + 1.372677).abs() < 1e-6 && (b[(9, 3)] - 0.079893).abs() < 1e-6);
    assert!(
        lin.c.norm_max() < 1e-12,
        "offset at trim {}",
        lin.c.norm_max()
    );
}

#[test]
fn open_loop_is_marginally_unstable_with_a_defective_unit_eigenvalue() {
    let h = heli();
    let xs = h.trim_state();
    let lin = linearize(&TrueModel::new(&h), &h, xs.as_ref(), zero4().as_ref(), 1e-6).unwrap();
    let a = &lin.a;
    // Ordered u_prev, ω, q, v, p, u_delta_prev, A is block lower triangular (each group
    // feeds only later ones), so its spectrum is the union of the diagonal blocks'. A
    // general eigensolver cannot resolve a defective eigenvalue 1 better than eps^(1/3).
    let groups: [(usize, usize); 6] = [(0, 4), (14, 3), (17, 3), (8, 3), (11, 3), (4, 4)];
    for (gi, &(r0, rn)) in groups.iter().enumerate() {
        for &(c0, cn) in &groups[gi + 1..] {
            let blk = a.submatrix(r0, c0, rn, cn);
            assert!(
                blk.norm_max() <= 1e-12,
                "block ({r0}, {c0}) = {}",
                blk.norm_max()
            );
        }
    }
    let block = |g: (usize, usize)| a.submatrix(g.0, g.0, g.1, g.1).to_owned();
    let eye = |k: usize| Mat::<f64>::identity(k, k);
    for g in [groups[0], groups[2], groups[4]] {
        assert!(
            (block(g) - eye(g.1)).norm_max() < 1e-9,
            "integrator block at {}",
            g.0
        );
    }
    assert!(block(groups[5]).norm_max() < 1e-12);
    let moduli = |g: (usize, usize)| {
        let mut m: Vec<f64> = block(g)
            .eigenvalues()
            .unwrap()
            .iter()
            .map(|z| z.norm())
            .collect();
        m.sort_by(f64::total_cmp);
        m
    };
    // Rate damping 1 + dt·T·₁/I and drag 1 + dt·F/m (a rotation does not change them).
    let rates = [
        1.0 + 0.05 * TX[1] / 0.3,
        1.0 + 0.05 * TY[1] / 0.3,
        1.0 + 0.05 * TZ[1] / 0.3,
    ];
    assert!(close(&moduli(groups[1]), &[0.8265, 0.847, 0.871], 1e-9));
    assert!(close(&moduli(groups[1]), &rates, 1e-9));
    let drag = [
        1.0 + 0.05 * FY[1] / MASS,
        1.0 + 0.05 * FX / MASS,
        1.0 + 0.05 * FZ[1] / MASS,
    ];
    assert!(close(&moduli(groups[3]), &drag, 1e-9));
    assert!(close(&drag, &[0.994, 0.9976, 0.999975], 1e-12));
    let rho = groups.iter().flat_map(|&g| moduli(g)).fold(0.0, f64::max);
    assert!((rho - 1.0).abs() < 1e-9, "rho = {rho}");
    let loose = a
        .eigenvalues()
        .unwrap()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    assert!((loose - 1.0).abs() < 1e-4, "eigensolver rho = {loose}");
    // Eigenvalue 1: algebraic multiplicity 10 (the three identity blocks), geometric 4.
    let sv = (a - eye(20)).singular_values().unwrap();
    assert_eq!(sv.iter().filter(|s| **s > 1e-7).count(), 16);
    let norm2 = |m: &Mat<f64>| m.singular_values().unwrap().into_iter().fold(0.0, f64::max);
    let mut ak = eye(20);
    let mut at100 = 0.0;
    for k in 1..=1000 {
        ak = &ak * a;
        if k == 100 {
            at100 = norm2(&ak);
        }
    }
    let at1000 = norm2(&ak);
    assert!((at100 / 6.9e2 - 1.0).abs() < 0.02, "|A^100| = {at100}");
    assert!((at1000 / 3.7e5 - 1.0).abs() < 0.02, "|A^1000| = {at1000}");
}

fn expert(h: &Helicopter) -> LqrPolicy {
    Lqr::default()
        .solve(&TrueModel::new(h), h, &h.hover_task(100))
        .unwrap()
}

/// States x_0..x_T and controls of the policy on the true system.
fn run(
    h: &Helicopter,
    pi: &dyn Policy,
    x0: Col<f64>,
    steps: usize,
    mut rng: Option<&mut dad::rng::TrialRng>,
) -> (Vec<Col<f64>>, Vec<Col<f64>>) {
    let mut dummy = stream(0, 0, Purpose::Test, 99);
    let (mut xs, mut us) = (vec![x0], Vec::new());
    for t in 0..steps {
        let x = &xs[t];
        let u = pi.act(t, x.as_ref(), &mut dummy);
        let next = h.step(x.as_ref(), u.as_ref(), rng.as_deref_mut());
        xs.push(next);
        us.push(u);
    }
    (xs, us)
}

fn pos_norm(x: &Col<f64>) -> f64 {
    (0..3).map(|i| x[P0 + i] * x[P0 + i]).sum::<f64>().sqrt()
}

#[test]
fn expert_lqr_reproduces_the_reference_gains() {
    let h = heli();
    let pi = expert(&h);
    assert!((pi.rho - 0.97508).abs() < 5e-5, "rho = {}", pi.rho);
    assert!(pi.residual <= 1e-9, "residual {}", pi.residual);
    let k = &pi.feedback;
    // (row: ail 0, ele 1, rud 2, col 3; column: error-state index; value) from §9.7.
    let want = [
        (0, 0, -0.2796),
        (3, 3, -0.2892),
        (1, 11, -0.02704),
        (0, 12, -0.02680),
        (3, 13, 0.02662),
        (0, 17, -0.7252),
        (1, 18, 0.8295),
        (2, 19, -0.0331),
    ];
    for (i, j, v) in want {
        let rel = (k[(i, j)] - v).abs() / v.abs();
        assert!(rel < 1e-3, "K[{i},{j}] = {} vs {v}", k[(i, j)]);
    }
    assert!(pi.feedforward.norm_max() < 1e-9);
    assert!(k.col(20).norm_max() == 0.0);
}

#[test]
fn expert_matches_the_riccati_recursion_from_zero() {
    // §6: K = −(R + BᵀPB)⁻¹BᵀPA, P ← Q + KᵀRK + (A+BK)ᵀP(A+BK) until max|ΔK| < 1e-10.
    let h = heli();
    let xs = h.trim_state();
    let lin = linearize(&TrueModel::new(&h), &h, xs.as_ref(), zero4().as_ref(), 1e-6).unwrap();
    let (a, b) = (&lin.a, &lin.b);
    let q = Mat::from_fn(
        20,
        20,
        |i, j| if i == j { h.dt * HOVER_WEIGHTS[i] } else { 0.0 },
    );
    let r = Mat::<f64>::identity(4, 4) * faer::Scale(1e-9);
    let mut p = Mat::<f64>::zeros(20, 20);
    let mut k = Mat::<f64>::zeros(4, 20);
    let mut iters = 0;
    for it in 1..=5000 {
        let m = &r + b.transpose() * &p * b;
        let knew = -m
            .llt(faer::Side::Lower)
            .unwrap()
            .solve(b.transpose() * &p * a);
        let acl = a + b * &knew;
        p = &q + knew.transpose() * &r * &knew + acl.transpose() * &p * &acl;
        let dk = (&knew - &k).norm_max();
        k = knew;
        if it > 1 && dk < 1e-10 {
            iters = it;
            break;
        }
    }
    assert!(
        iters > 0 && iters < 1000,
        "recursion took {iters} iterations"
    );
    let pi = expert(&h);
    let full = Mat::from_fn(4, 20, |i, j| pi.feedback[(i, j)]);
    assert!(
        (&full - &k).norm_max() < 1e-7,
        "dare vs recursion {}",
        (&full - &k).norm_max()
    );
}

#[test]
fn expert_returns_from_10m_along_each_axis() {
    let h = heli();
    let pi = expert(&h);
    for axis in 0..3 {
        for sign in [-10.0, 10.0] {
            let mut p = [0.0; 3];
            p[axis] = sign;
            let (xs, _) = run(&h, &pi, h.hover_at(p), 200, None);
            assert!(
                pos_norm(&xs[100]) < 0.3,
                "axis {axis} {sign}: {}",
                pos_norm(&xs[100])
            );
            assert!(
                pos_norm(&xs[200]) < 0.01,
                "axis {axis} {sign}: {}",
                pos_norm(&xs[200])
            );
        }
    }
}

#[test]
fn expert_cost_from_10m_north_is_the_reference() {
    let h = heli();
    let pi = expert(&h);
    let task = h.hover_task(100);
    let (xs, us) = run(&h, &pi, h.hover_at([10.0, 0.0, 0.0]), 100, None);
    let cost: f64 = (0..100)
        .map(|t| task.stage_cost(&h, t, xs[t].as_ref(), us[t].as_ref()))
        .sum();
    assert!((cost - 208.6).abs() < 0.1, "cost {cost}");
}

#[test]
fn expert_holds_noisy_random_starts_within_3m() {
    let h = heli();
    let pi = expert(&h);
    for s in 0..20 {
        let mut rng = stream(5, s, Purpose::Eval, 0);
        let x0 = h.sample_initial_state(&mut rng);
        let (xs, _) = run(&h, &pi, x0, 300, Some(&mut rng));
        assert!(xs.iter().all(|x| !h.is_failed(x.as_ref())));
        assert!(
            pos_norm(&xs[300]) < 3.0,
            "start {s}: {}",
            pos_norm(&xs[300])
        );
    }
}

/// The true helicopter with a constant bias added to every prediction.
struct Biased<'a>(TrueModel<'a>, Col<f64>);
impl Model for Biased<'_> {
    fn state_dim(&self) -> usize {
        21
    }
    fn control_dim(&self) -> usize {
        4
    }
    fn predict(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64> {
        self.0.predict(x, u) + &self.1
    }
    fn jacobians(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
        self.0.jacobians(x, u)
    }
}

#[test]
fn constant_coordinate_absorbs_a_model_drift_at_the_goal() {
    let h = Helicopter::default();
    // A model that wrongly predicts a sink of 0.01 m/s per step and a yaw-rate drift.
    let bias = Col::from_fn(21, |i| match i {
        10 => 0.01,
        16 => -0.02,
        _ => 0.0,
    });
    let model = Biased(TrueModel::new(&h), bias.clone());
    let task = h.hover_task(100);
    let xs = h.trim_state();
    let lin = linearize(&model, &h, xs.as_ref(), Col::<f64>::zeros(4).as_ref(), 1e-6).unwrap();
    assert!((lin.c[10] - 0.01).abs() < 1e-12 && (lin.c[16] + 0.02).abs() < 1e-12);
    let pi = Lqr::default().solve(&model, &h, &task).unwrap();
    assert!(pi.feedforward.norm_max() > 1e-3);
    // On the biased model the policy still settles at hover (u_prev absorbs the bias).
    let mut x = xs.clone();
    for t in 0..600 {
        let u = pi.act(t, x.as_ref(), &mut stream(0, 0, Purpose::Control, 0));
        x = model.predict(x.as_ref(), u.as_ref());
        h.project(dad::data::values_mut(&mut x));
    }
    let e = h.state_error(x.as_ref(), xs.as_ref());
    assert!((4..20).all(|i| e[i].abs() < 1e-3), "settled error {:?}", e);
}

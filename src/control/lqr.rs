//! Steady-state LQR about the task's goal (the paper's helicopter controller; also usable
//! for the arm). The model is linearised in the system's error-state coordinates about
//! (x̄, ū), x̄ = the reference at the horizon and ū = `System::zero_control(x̄)` or, with
//! `trim = "least_squares"`, the command that holds x̄ on the model ([`super::trim`]):
//!
//! ẽ_{t+1} ≈ A ẽ_t + B (u_t − ū) + c,  ẽ = δ(x; x̄) − δ(x̄; x̄) without the constant coordinate,
//!
//! with A = D_E·∂f̂/∂x·D_C and B = D_E·∂f̂/∂u: the model's own [`Model::jacobians`] chained with
//! central differences of the error-state maps (D_C of `compose` at δ(x̄; x̄), D_E of
//! `state_error ∘ project` at f̂(x̄, ū)). The drift c = δ(f̂(x̄, ū); x̄) − δ(x̄; x̄) is the
//! model's own offset at the goal, so no trim solve is needed. The policy is affine,
//! u = ū − K ẽ + k. K solves the DARE for (A, B, Q, R) (Q = diag(task.q) without the
//! constant, R = diag(task.r) + ridge); k is the limit of the finite-horizon Riccati
//! recursion for the augmented state [ẽ; 1] (§6's constant column):
//! (I − A_clᵀ) w = P c, k = −(R + BᵀPB)⁻¹ Bᵀ w. For the helicopter (true model) c = 0 and k = 0.

use faer::prelude::*;
use faer::{Col, ColRef, Mat, Side};
use serde::{Deserialize, Serialize};

use super::dare::{self, DareOptions};
use super::{ControlError, Controller, Policy};
use crate::check::Invalid;
use crate::learn::oracle::central_jacobian;
use crate::learn::Model;
use crate::rng::TrialRng;
use crate::system::{StateErrorFn, System};
use crate::task::Task;

/// Steady-state LQR parameters.
///
/// | name | default | meaning | valid range |
/// |---|---|---|---|
/// | `r_ridge` | 1e-9 | added to R's diagonal: the hover R is 0 (HELICOPTER.md §6 allows 1e-9·I); needed only when R + BᵀQB is singular (see [`Lqr::solve`]) | ≥ 0 |
/// | `error_map_step` | 1e-6 | relative central-difference step for the error-state maps' Jacobians | (0, 1e-2] |
/// | `stability_margin` | 1e-9 | reject a solution with ρ(A − BK) ≥ 1 − margin | [0, 0.5] |
/// | `trim` | "zero" | the nominal command ū: `zero` = `System::zero_control(x̄)` (the helicopter's hold), `least_squares` = the command that holds x̄ on the model ([`super::trim`]; the arm's trim torque) | `zero`, `least_squares` |
/// | `drift` | "affine" | what the policy does with the model's drift c at (x̄, ū): `affine` = the feed-forward k of the augmented Riccati recursion (HELICOPTER.md §6's constant column), `ignore` = k = 0, the plain u = ū − K ẽ about the trim | `affine`, `ignore` |
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Lqr {
    /// Ridge added to R.
    pub r_ridge: f64,
    /// Step for the error-map differences.
    pub error_map_step: f64,
    /// Closed-loop stability margin.
    pub stability_margin: f64,
    /// How the nominal command ū is chosen.
    pub trim: Trim,
    /// Whether the model's drift at the goal becomes a feed-forward term.
    pub drift: Drift,
}

/// What the policy does with the drift c the trim leaves at the goal.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Drift {
    /// k = −(R + BᵀPB)⁻¹ Bᵀ (I − A_clᵀ)⁻¹ P c: optimal for the model, so a drift that only
    /// the model has (where the data never went) becomes a command the true system gets.
    Affine,
    /// k = 0: the policy trusts the trim to hold the goal and feeds back on the error only.
    Ignore,
}

/// The nominal command ū the LQR linearises about.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Trim {
    /// ū = `System::zero_control(x̄)`; the model's drift there goes into the affine term.
    Zero,
    /// ū = argmin_u ‖δ(f̂(x̄, u); x̄) − δ(x̄; x̄)‖² on the model ([`super::trim`]).
    LeastSquares,
}

impl Default for Lqr {
    fn default() -> Self {
        Self {
            r_ridge: 1e-9,
            error_map_step: 1e-6,
            stability_margin: 1e-9,
            trim: Trim::Zero,
            drift: Drift::Affine,
        }
    }
}

/// The affine error-state model ẽ⁺ ≈ A ẽ + B (u − ū) + c about (x̄, ū).
#[derive(Debug, Clone)]
pub struct Linearization {
    /// Goal state x̄ (n).
    pub x_ref: Col<f64>,
    /// Nominal control ū (m).
    pub u_ref: Col<f64>,
    /// δ(x̄; x̄) (n): ẽ is measured from it.
    pub e_ref: Col<f64>,
    /// The error coordinates kept (all but the constant one), in order.
    pub keep: Vec<usize>,
    /// A (n_e × n_e).
    pub a: Mat<f64>,
    /// B (n_e × m).
    pub b: Mat<f64>,
    /// c (n_e), the model's drift at (x̄, ū).
    pub c: Col<f64>,
}

fn finite(m: &Mat<f64>) -> bool {
    m.is_all_finite()
}

/// Linearises `model` in `system`'s error-state coordinates about (x̄, ū) (module doc).
///
/// # Errors
/// [`ControlError::Diverged`] when the prediction or its derivatives are not finite;
/// [`ControlError::Riccati`] when the model and system dimensions differ.
pub fn linearize(
    model: &dyn Model,
    system: &dyn System,
    x_ref: ColRef<'_, f64>,
    u_ref: ColRef<'_, f64>,
    step: f64,
) -> Result<Linearization, ControlError> {
    let (n, m) = (system.observed_dim(), system.control_dim());
    if model.state_dim() != n || model.control_dim() != m || x_ref.nrows() != n {
        return Err(ControlError::Riccati(format!(
            "model is {}x{} but system {} is {n}x{m}",
            model.state_dim(),
            model.control_dim(),
            system.name()
        )));
    }
    let e_ref = system.state_error(x_ref, x_ref);
    let keep: Vec<usize> = (0..n)
        .filter(|&i| Some(i) != system.state_error_constant())
        .collect();
    let y = model.predict(x_ref, u_ref);
    let (jx, ju) = model.jacobians(x_ref, u_ref);
    if !y.is_all_finite() || !finite(&jx) || !finite(&ju) {
        return Err(ControlError::Diverged(
            "model prediction or jacobian at the goal is not finite".into(),
        ));
    }
    let out = |z: ColRef<'_, f64>| {
        let mut z = z.to_owned();
        system.project(crate::data::values_mut(&mut z));
        system.state_error(z.as_ref(), x_ref)
    };
    let e_next = out(y.as_ref());
    let d_e = central_jacobian(y.as_ref(), step, n, out);
    let d_c = central_jacobian(e_ref.as_ref(), step, n, |e| system.compose(x_ref, e));
    let a_full = &d_e * &jx * &d_c;
    let b_full = &d_e * &ju;
    let ne = keep.len();
    let lin = Linearization {
        a: Mat::from_fn(ne, ne, |i, j| a_full[(keep[i], keep[j])]),
        b: Mat::from_fn(ne, m, |i, j| b_full[(keep[i], j)]),
        c: Col::from_fn(ne, |i| e_next[keep[i]] - e_ref[keep[i]]),
        x_ref: x_ref.to_owned(),
        u_ref: u_ref.to_owned(),
        e_ref,
        keep,
    };
    if !finite(&lin.a) || !finite(&lin.b) || !lin.c.is_all_finite() {
        return Err(ControlError::Diverged(
            "error-state linearisation is not finite".into(),
        ));
    }
    Ok(lin)
}

/// The affine state feedback u = ū + F (δ(x; x̄) − δ(x̄; x̄)) + k, clipped to the bounds.
pub struct LqrPolicy {
    /// Goal state x̄ (n).
    pub x_ref: Col<f64>,
    /// Nominal control ū (m).
    pub u_ref: Col<f64>,
    /// δ(x̄; x̄) (n).
    pub e_ref: Col<f64>,
    /// F = −K in full error-state columns (m × n); zero in the constant column.
    pub feedback: Mat<f64>,
    /// k (m), the affine term (HELICOPTER.md §6's constant column of K_ss).
    pub feedforward: Col<f64>,
    /// ρ(A − BK) of the linearisation.
    pub rho: f64,
    /// Relative residual of the DARE for (A, B, Q, R) at P.
    pub residual: f64,
    /// P (n_e × n_e), the DARE solution.
    pub p: Mat<f64>,
    error: StateErrorFn,
    bounds: Option<(Col<f64>, Col<f64>)>,
}

impl Policy for LqrPolicy {
    fn act(&self, _t: usize, x: ColRef<'_, f64>, _rng: &mut TrialRng) -> Col<f64> {
        let e = (self.error)(x, self.x_ref.as_ref()) - &self.e_ref;
        let mut u = &self.u_ref + &self.feedback * &e + &self.feedforward;
        if let Some((lo, hi)) = &self.bounds {
            for i in 0..u.nrows() {
                u[i] = u[i].clamp(lo[i], hi[i]);
            }
        }
        u
    }
}

impl Lqr {
    /// Checks ranges.
    ///
    /// # Errors
    /// `(key, reason)` for the first invalid parameter.
    pub fn validate(&self) -> Result<(), Invalid> {
        use crate::check::*;
        non_negative("r_ridge", self.r_ridge)?;
        positive("error_map_step", self.error_map_step)?;
        in_range("error_map_step", self.error_map_step, 0.0, 1e-2)?;
        in_range("stability_margin", self.stability_margin, 0.0, 0.5)
    }

    /// Linearises at the goal, solves the DARE and builds the affine policy (module doc).
    ///
    /// # Errors
    /// As [`linearize`]; [`ControlError::Riccati`] when the weights do not match the
    /// dimensions or the DARE has no stabilising solution.
    #[allow(non_snake_case)]
    pub fn solve(
        &self,
        model: &dyn Model,
        system: &dyn System,
        task: &Task,
    ) -> Result<LqrPolicy, ControlError> {
        let (n, m) = (system.observed_dim(), system.control_dim());
        if task.q.len() != n || task.r.len() != m {
            return Err(ControlError::Riccati(format!(
                "task weights have {} + {} entries, expected {n} + {m}",
                task.q.len(),
                task.r.len()
            )));
        }
        let x_ref = task.reference_at(task.horizon);
        let u_ref = match self.trim {
            Trim::Zero => system.zero_control(x_ref.as_ref()),
            Trim::LeastSquares => {
                super::trim::least_squares_trim(model, system, x_ref.as_ref(), self.error_map_step)?
            }
        };
        let lin = linearize(
            model,
            system,
            x_ref.as_ref(),
            u_ref.as_ref(),
            self.error_map_step,
        )?;
        // The policy owns `state_error_fn`; check it against `state_error` off the goal.
        let error = system.state_error_fn();
        let probe_err = Col::from_fn(n, |i| {
            lin.e_ref[i] + if lin.keep.contains(&i) { 1e-2 } else { 0.0 }
        });
        let probe = system.compose(x_ref.as_ref(), probe_err.as_ref());
        let gap = (error(probe.as_ref(), x_ref.as_ref())
            - system.state_error(probe.as_ref(), x_ref.as_ref()))
        .norm_max();
        if gap.is_nan() || gap > 1e-12 {
            return Err(ControlError::Riccati(format!(
                "{}: state_error_fn disagrees with state_error (by {gap:e})",
                system.name()
            )));
        }
        let (A, B, ne) = (&lin.a, &lin.b, lin.keep.len());
        let Q = Mat::from_fn(
            ne,
            ne,
            |i, j| if i == j { task.q[lin.keep[i]] } else { 0.0 },
        );
        let R = Mat::from_fn(m, m, |i, j| {
            if i == j {
                task.r[i] + self.r_ridge
            } else {
                0.0
            }
        });
        // Solve the equivalent problem for the cost from t = 1 on: stage cost
        // (Ax + Bu)ᵀQ(Ax + Bu) + uᵀRu, i.e. Q' = AᵀQA, S' = AᵀQB, R' = R + BᵀQB, and P = Q + X'.
        // Same K; R' ≻ 0 when Q weighs what B moves (the helicopter's u_delta_prev), so the
        // hover R = 0 needs no large 1/ridge in the doubling. Measured on the expert: direct
        // with R = 1e-9·I, residual 1.7e-12 after the polish; shifted, 2e-16.
        let qb = &Q * B;
        let opts = DareOptions {
            margin: self.stability_margin,
            ..DareOptions::default()
        };
        let sol = dare::solve(
            A.as_ref(),
            B.as_ref(),
            (A.transpose() * &Q * A).as_ref(),
            (&R + B.transpose() * &qb).as_ref(),
            Some((A.transpose() * &qb).as_ref()),
            &opts,
        )?;
        let P = &Q + &sol.x;
        let residual = dare::riccati_residual(
            A.as_ref(),
            B.as_ref(),
            Q.as_ref(),
            R.as_ref(),
            None,
            P.as_ref(),
        )?;
        let K = &sol.k;
        let acl = A - B * K;
        let w = (Mat::<f64>::identity(ne, ne) - acl.transpose())
            .partial_piv_lu()
            .solve(&P * &lin.c);
        let M = &R + B.transpose() * &P * B;
        let k = match self.drift {
            Drift::Affine => -M
                .llt(Side::Lower)
                .map_err(|_| ControlError::Riccati("r + b'pb is not positive definite".into()))?
                .solve(B.transpose() * &w),
            Drift::Ignore => Col::zeros(m),
        };
        if !w.is_all_finite() || !k.is_all_finite() {
            return Err(ControlError::Riccati("affine term is not finite".into()));
        }
        let mut feedback = Mat::zeros(m, n);
        for (jj, &j) in lin.keep.iter().enumerate() {
            for i in 0..m {
                feedback[(i, j)] = -K[(i, jj)];
            }
        }
        Ok(LqrPolicy {
            x_ref: lin.x_ref,
            u_ref: lin.u_ref,
            e_ref: lin.e_ref,
            feedback,
            feedforward: k,
            rho: sol.rho,
            residual,
            p: P,
            error,
            bounds: system.control_bounds(),
        })
    }
}

impl Controller for Lqr {
    fn name(&self) -> &'static str {
        "lqr"
    }
    fn synthesize(
        &self,
        model: &dyn Model,
        system: &dyn System,
        task: &Task,
    ) -> Result<Box<dyn Policy>, ControlError> {
        crate::profile::SYNTHESES.add(0);
        Ok(Box::new(self.solve(model, system, task)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::oracle::TrueModel;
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
        fn step(
            &self,
            x: ColRef<'_, f64>,
            u: ColRef<'_, f64>,
            _: Option<&mut TrialRng>,
        ) -> Col<f64> {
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
}

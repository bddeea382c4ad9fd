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
use crate::control::oracle::central_jacobian;
use crate::learn::Model;
use crate::rng::TrialRng;
use crate::system::{StateErrorFn, System};
use crate::task::Task;

/// Steady-state LQR parameters.
///
#[doc = include_str!("../../keys/controller.lqr.md")]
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

crate::kind::keys!(Lqr, "../../keys/controller.lqr.md");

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
    /// k (m), the affine term (docs/systems.md §6's constant column of K_ss).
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
mod tests;

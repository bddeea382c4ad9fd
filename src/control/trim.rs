//! The trim command of a model at a goal state: the control that holds x̄ as well as the
//! model allows, ū = argmin_u ‖δ(f̂(x̄, u); x̄) − δ(x̄; x̄)‖² (least squares on the model,
//! the Baxter controller of `configs/baxter.toml`: "LQR about the target with the trim torque that holds it").
//! On the true arm it is the gravity torque; on a learned model it is whatever the model
//! believes holds the arm.
//!
//! Gauss–Newton from the system's zero command: J = D_E·∂f̂/∂u, with D_E the central-
//! difference Jacobian of `state_error ∘ project` at the prediction (as in
//! [`super::lqr::linearize`]), and the step solves (JᵀJ + λI) Δu = −Jᵀr with a tiny
//! relative λ so that a control the model says does nothing keeps its zero-command value.
//! For a model linear in u (ridge) one step is exact.

use faer::prelude::*;
use faer::{Col, ColRef, Mat, Side};

use super::{clip_to_bounds, ControlError};
use crate::control::oracle::central_jacobian;
use crate::learn::Model;
use crate::system::System;

/// Gauss–Newton iterations at most.
pub const MAX_ITERATIONS: usize = 30;

/// λ relative to the largest diagonal entry of JᵀJ.
const RELATIVE_RIDGE: f64 = 1e-12;

/// The least-squares trim command (m) of `model` at `x_ref` (module doc), clipped to the
/// system's control bounds; `step` is the relative central-difference step of the error map.
///
/// # Errors
/// [`ControlError::Diverged`] when a prediction, a Jacobian or a step is not finite.
pub fn least_squares_trim(
    model: &dyn Model,
    system: &dyn System,
    x_ref: ColRef<'_, f64>,
    step: f64,
) -> Result<Col<f64>, ControlError> {
    let n = x_ref.nrows();
    let e_ref = system.state_error(x_ref, x_ref);
    let keep: Vec<usize> = (0..n)
        .filter(|&i| Some(i) != system.state_error_constant())
        .collect();
    let out = |z: ColRef<'_, f64>| {
        let mut z = z.to_owned();
        system.project(crate::data::values_mut(&mut z));
        system.state_error(z.as_ref(), x_ref)
    };
    let mut u = system.zero_control(x_ref);
    let m = u.nrows();
    for _ in 0..MAX_ITERATIONS {
        let y = model.predict(x_ref, u.as_ref());
        let (_, ju) = model.jacobians(x_ref, u.as_ref());
        if !y.is_all_finite() || !ju.is_all_finite() {
            return Err(ControlError::Diverged(
                "trim: model prediction or jacobian at the goal is not finite".into(),
            ));
        }
        let e = out(y.as_ref());
        let d_e = central_jacobian(y.as_ref(), step, n, out);
        let j_full = &d_e * &ju;
        let j = Mat::from_fn(keep.len(), m, |i, c| j_full[(keep[i], c)]);
        let r = Col::from_fn(keep.len(), |i| e[keep[i]] - e_ref[keep[i]]);
        let mut g = j.transpose() * &j;
        let scale = (0..m).map(|i| g[(i, i)]).fold(0.0, f64::max);
        if scale == 0.0 {
            break; // the model says the command does nothing: keep it
        }
        for i in 0..m {
            g[(i, i)] += RELATIVE_RIDGE * scale;
        }
        let du = -g
            .llt(Side::Lower)
            .map_err(|_| ControlError::Diverged("trim: JᵀJ is not positive definite".into()))?
            .solve(j.transpose() * &r);
        if !du.is_all_finite() {
            return Err(ControlError::Diverged("trim: step is not finite".into()));
        }
        let before = u.clone();
        u += &du;
        clip_to_bounds(system, &mut u);
        if (&u - &before).norm_max() <= 1e-12 * (1.0 + u.norm_max()) {
            break;
        }
    }
    Ok(u)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::oracle::TrueModel;
    use crate::system::arm::Arm;

    #[test]
    fn trim_on_the_true_arm_is_the_gravity_torque() {
        let arm = Arm::default();
        let x = arm.target_state();
        let u = least_squares_trim(&TrueModel::new(&arm), &arm, x.as_ref(), 1e-6).unwrap();
        let g = arm.trim_torque(x.as_ref());
        // Measured agreement 1e-9 N·m against torques of up to 30 N·m.
        assert!(
            (&u - &g).norm_max() < 1e-6 * (1.0 + g.norm_max()),
            "{u:?} vs {g:?}"
        );
        let held = arm.step(x.as_ref(), u.as_ref(), None);
        assert!((&held - &x).norm_max() < 1e-9);
    }

    /// x⁺ = x + B u + d: the trim solves B u = −d in the least-squares sense.
    struct Linear {
        b: Mat<f64>,
        d: Col<f64>,
    }
    impl Model for Linear {
        fn state_dim(&self) -> usize {
            self.b.nrows()
        }
        fn control_dim(&self) -> usize {
            self.b.ncols()
        }
        fn predict(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64> {
            x.to_owned() + &self.b * u + &self.d
        }
        fn jacobians(&self, x: ColRef<'_, f64>, _u: ColRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
            (Mat::identity(x.nrows(), x.nrows()), self.b.clone())
        }
    }

    #[test]
    fn trim_of_a_linear_model_satisfies_the_normal_equations() {
        let arm = Arm::default();
        let b = Mat::from_fn(14, 7, |i, j| ((i * 7 + j) as f64 * 0.37).sin());
        let d = Col::from_fn(14, |i| (i as f64 * 0.91).cos() * 1e-2);
        let model = Linear { b, d };
        let x = arm.target_state();
        let u = least_squares_trim(&model, &arm, x.as_ref(), 1e-6).unwrap();
        let r = &model.b * &u + &model.d;
        let normal = model.b.transpose() * &r;
        assert!(normal.norm_max() < 1e-9, "{normal:?}");
    }
}

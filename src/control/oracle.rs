//! The true dynamics seen as a [`Model`]: the noise-free simulator step. A controller
//! synthesised on it is the paper's *expert* (e.g. "LQR on the true dynamics" for the
//! helicopter), and it is the reference the learned models are compared with. It models the
//! whole simulator state, so it stands for the observation only when nothing is hidden;
//! for the Erratic (hidden velocities) the expert is planned on the simulator itself
//! (`Controller::expert`, `OpenLoop::plan_on_simulator`).

use faer::{Col, ColRef, Mat};

use crate::learn::Model;
use crate::system::System;

/// A [`System`] as a [`Model`]: `predict` is the noise-free `step`; `jacobians` are the
/// system's exact ones ([`System::step_jacobians`], the cartpole's by dual numbers) when it
/// has them, and central differences of `step` otherwise ([`TrueModel::central_jacobians`]).
///
/// Central differences:
/// Coordinate j of z = (x, u) is moved by ±h_j with h_j = `step`·max(1, |z_j|); the
/// divisor is the difference of the two perturbed values as stored, so linear maps come
/// out exact up to round-off of the outputs. The default step 1e-5 balances truncation
/// (∝ h²) against round-off (∝ eps/h), both ≈ 1e-10 for O(1) derivatives.
#[derive(Clone, Copy)]
pub struct TrueModel<'a> {
    /// The simulator.
    pub system: &'a dyn System,
    /// Relative central-difference step (unused when the system has exact Jacobians).
    pub step: f64,
}

impl<'a> TrueModel<'a> {
    /// The default step, 1e-5.
    pub const DEFAULT_STEP: f64 = 1e-5;

    /// Wraps `system` with the default step.
    pub fn new(system: &'a dyn System) -> Self {
        Self {
            system,
            step: Self::DEFAULT_STEP,
        }
    }

    /// Central-difference Jacobians (∂f/∂x, ∂f/∂u) of the noise-free step, whatever the
    /// system provides: the fallback of [`Model::jacobians`], and the check of exact ones.
    pub fn central_jacobians(
        &self,
        x: ColRef<'_, f64>,
        u: ColRef<'_, f64>,
    ) -> (Mat<f64>, Mat<f64>) {
        let n = x.nrows();
        let a = central_jacobian(x, self.step, n, |xp| self.system.step(xp, u, None));
        let b = central_jacobian(u, self.step, n, |up| self.system.step(x, up, None));
        (a, b)
    }
}

/// Central-difference Jacobian of `f` at `z` (columns = coordinates of `z`), with the
/// perturbation rule of [`TrueModel`].
pub fn central_jacobian(
    z: ColRef<'_, f64>,
    step: f64,
    n_out: usize,
    mut f: impl FnMut(ColRef<'_, f64>) -> Col<f64>,
) -> Mat<f64> {
    let mut jac = Mat::zeros(n_out, z.nrows());
    let mut zp = z.to_owned();
    for j in 0..z.nrows() {
        let h = step * z[j].abs().max(1.0);
        let (hi, lo) = (z[j] + h, z[j] - h);
        zp[j] = hi;
        let fp = f(zp.as_ref());
        zp[j] = lo;
        let fm = f(zp.as_ref());
        zp[j] = z[j];
        let den = hi - lo;
        for i in 0..n_out {
            jac[(i, j)] = (fp[i] - fm[i]) / den;
        }
    }
    jac
}

impl Model for TrueModel<'_> {
    fn state_dim(&self) -> usize {
        self.system.state_dim()
    }
    fn control_dim(&self) -> usize {
        self.system.control_dim()
    }
    fn predict(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64> {
        self.system.step(x, u, None)
    }
    fn jacobians(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
        self.system
            .step_jacobians(x, u)
            .unwrap_or_else(|| self.central_jacobians(x, u))
    }
    /// The noise-free [`System::step_batch`]: every state on lanes at once.
    fn predict_batch(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        out.copy_from_slice(x);
        self.system.step_batch(out, u, None);
    }
    /// The system's ([`System::batch_width`]).
    fn batch_width(&self) -> usize {
        self.system.batch_width()
    }
    /// In parallel over the time steps (rayon): a simulator's Jacobians cost whole
    /// control periods, and each is computed alone, so the result does not depend on the
    /// number of threads.
    fn jacobians_along(&self, xs: &[Col<f64>], us: &[Col<f64>]) -> Vec<(Mat<f64>, Mat<f64>)> {
        use rayon::prelude::*;
        if let Some(exact) = self.system.step_jacobians_along(xs, us) {
            return exact;
        }
        xs.par_iter()
            .zip(us)
            .map(|(x, u)| self.jacobians(x.as_ref(), u.as_ref()))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::cartpole::{tests::POINTS, Cartpole};
    use crate::system::System;

    #[test]
    fn true_model_predicts_the_noise_free_step() {
        let sys = Cartpole::default();
        let m = TrueModel::new(&sys);
        let x = Col::from_fn(4, |i| [0.1, -0.2, 3.0, 0.5][i]);
        let u = Col::from_fn(1, |_| 2.0);
        assert_eq!(
            m.predict(x.as_ref(), u.as_ref()),
            sys.step(x.as_ref(), u.as_ref(), None)
        );
        assert_eq!((m.state_dim(), m.control_dim()), (4, 1));
    }

    #[test]
    fn jacobians_match_a_directional_difference_and_linear_maps_to_round_off() {
        let sys = Cartpole::default();
        let m = TrueModel::new(&sys);
        let x = Col::from_fn(4, |i| [0.1, -0.2, 2.0, 0.5][i]);
        let u = Col::from_fn(1, |_| 1.5);
        let (a, b) = m.jacobians(x.as_ref(), u.as_ref());
        let e = 1e-4;
        let up = Col::from_fn(1, |_| 1.5 + e);
        let um = Col::from_fn(1, |_| 1.5 - e);
        let d = (sys.step(x.as_ref(), up.as_ref(), None) - sys.step(x.as_ref(), um.as_ref(), None))
            * (0.5 / e);
        assert!((&d - b.col(0)).norm_max() < 1e-6 * d.norm_max());
        // A along a direction v versus a small two-sided difference along v.
        let v = Col::from_fn(4, |i| [0.3, -0.1, 0.2, 0.4][i]);
        let fp = sys.step((&x + e * &v).as_ref(), u.as_ref(), None);
        let fm = sys.step((&x - e * &v).as_ref(), u.as_ref(), None);
        let dir = (fp - fm) * (0.5 / e);
        assert!((&a * &v - &dir).norm_max() < 1e-6 * dir.norm_max());
        // A linear map comes out exact.
        let j = central_jacobian(x.as_ref(), 1e-5, 2, |z| {
            Col::from_fn(2, |i| 3.0 * z[i] - 0.5 * z[3])
        });
        assert!((j[(0, 0)] - 3.0).abs() < 1e-10 && (j[(1, 3)] + 0.5).abs() < 1e-10);
        assert_eq!(j[(0, 1)], 0.0);
    }

    #[test]
    fn the_cartpoles_dual_jacobians_match_central_differences_to_1e_7() {
        let c = Cartpole::default();
        let cd = TrueModel::new(&c);
        for (s, u) in POINTS {
            let x = Col::from_fn(4, |i| s[i]);
            let uc = Col::from_fn(1, |_| u);
            let (a, b) = c.step_jacobians(x.as_ref(), uc.as_ref()).unwrap();
            let (a_cd, b_cd) = cd.central_jacobians(x.as_ref(), uc.as_ref());
            // Relative to the size of the Jacobian's row (the state coordinate's scale).
            for i in 0..4 {
                let scale = (0..4)
                    .map(|j| a_cd[(i, j)].abs())
                    .fold(b_cd[(i, 0)].abs(), f64::max);
                for j in 0..5 {
                    let (got, want) = if j < 4 {
                        (a[(i, j)], a_cd[(i, j)])
                    } else {
                        (b[(i, 0)], b_cd[(i, 0)])
                    };
                    let rel = (got - want).abs() / scale;
                    assert!(
                        rel < 1e-7,
                        "{s:?} {u}: entry ({i}, {j}) {got} vs {want}, {rel:e}"
                    );
                }
            }
            if u.abs() > c.force_limit {
                assert_eq!(b, Mat::<f64>::zeros(4, 1));
            }
        }
        // At the limit itself (a kink) ∂s'/∂u is the one-sided derivative from inside.
        let x = Col::from_fn(4, |i| [0.2, 0.3, 4.0, -3.0][i]);
        let at = |u: f64| c.step(x.as_ref(), Col::from_fn(1, |_| u).as_ref(), None);
        let (_, _, b) = c.step_with_jacobians([0.2, 0.3, 4.0, -3.0], c.force_limit);
        let e = 1e-6;
        let inside = (at(c.force_limit) - at(c.force_limit - e)) * (1.0 / e);
        assert!((&inside - b.col(0)).norm_max() < 1e-5 * inside.norm_max());
    }
}

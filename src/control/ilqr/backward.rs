//! The iLQR backward pass: the Riccati-like recursion of the local quadratic model of the
//! cost along a plan, with Levenberg–Marquardt regularisation μ on Q_uu (Li & Todorov 2004).

use faer::prelude::*;
use faer::{Col, Mat, Side};

use super::{Gains, Ilqr, Plan, Squash};
use crate::task::Task;

impl Ilqr {
    /// Backward pass with the model's Jacobians `jac` along `plan`
    /// ([`crate::learn::Model::jacobians_along`]); returns (k_t, K_t, expected decrease) or
    /// None if Q_uu is not SPD.
    #[allow(non_snake_case)]
    pub(super) fn backward(
        &self,
        jac: &[(Mat<f64>, Mat<f64>)],
        task: &Task,
        squash: &Squash,
        plan: &Plan,
        mu: f64,
    ) -> Option<Gains> {
        let horizon = plan.vs.len();
        let n = plan.xs[0].nrows();
        let m = plan.vs[0].nrows();
        let diag = |w: &[f64]| {
            Mat::from_fn(
                w.len(),
                w.len(),
                |i, j| if i == j { 2.0 * w[i] } else { 0.0 },
            )
        };
        let err = |t: usize, x: &Col<f64>| x - task.reference_at(t);
        let eT = err(horizon, &plan.xs[horizon]);
        let mut Vx = Col::from_fn(n, |i| 2.0 * task.qf[i] * eT[i]);
        let mut Vxx = diag(&task.qf);
        let mut ks = vec![Col::zeros(m); horizon];
        let mut gains = vec![Mat::zeros(m, n); horizon];
        let mut expected = 0.0;
        let p = self.saturation_penalty;
        for t in (0..horizon).rev() {
            let (u, du) = squash.apply(&plan.vs[t]);
            let (A, B) = &jac[t];
            let Bv = Mat::from_fn(n, m, |i, j| B[(i, j)] * du[j]);
            let e = err(t, &plan.xs[t]);
            let lx = Col::from_fn(n, |i| 2.0 * task.q[i] * e[i]);
            let lv = Col::from_fn(m, |j| {
                2.0 * task.r[j] * u[j] * du[j] + 2.0 * p * (plan.vs[t][j] - u[j]) * (1.0 - du[j])
            });
            let lvv = Mat::from_fn(m, m, |i, j| {
                if i == j {
                    2.0 * task.r[i] * du[i] * du[i] + 2.0 * p * (1.0 - du[i]) * (1.0 - du[i])
                } else {
                    0.0
                }
            });
            let Qx = &lx + A.transpose() * &Vx;
            let Qu = &lv + Bv.transpose() * &Vx;
            let VxxA = &Vxx * A;
            let Qxx = diag(&task.q) + A.transpose() * &VxxA;
            let Qux = Bv.transpose() * &VxxA;
            let mut Quu = &lvv + Bv.transpose() * (&Vxx * &Bv);
            for i in 0..m {
                Quu[(i, i)] += mu;
            }
            let llt = Quu.llt(Side::Lower).ok()?;
            let k = -llt.solve(&Qu);
            let K = -llt.solve(&Qux);
            if !k.is_all_finite() || !K.is_all_finite() {
                return None;
            }
            expected += -(Qu.transpose() * &k);
            Vx = &Qx + K.transpose() * (&Quu * &k) + K.transpose() * &Qu + Qux.transpose() * &k;
            let vxx =
                &Qxx + K.transpose() * (&Quu * &K) + K.transpose() * &Qux + Qux.transpose() * &K;
            Vxx = Scale(0.5) * (&vxx + vxx.transpose());
            ks[t] = k;
            gains[t] = K;
        }
        Some((ks, gains, expected))
    }
}

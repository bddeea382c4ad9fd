//! The true dynamics as a [`Model`]: the noise-free simulator step, with Jacobians by
//! central differences. The `expert` reference is the configured controller built on it.

use faer::{Col, ColRef, Mat};

use super::Model;
use crate::system::System;

/// The noise-free true system seen as a model.
pub struct TrueModel<'a> {
    system: &'a dyn System,
    /// Relative central-difference step (scaled by 1 + |x_i|).
    pub step: f64,
}

impl<'a> TrueModel<'a> {
    /// Wraps `system` with difference step 1e-5.
    pub fn new(system: &'a dyn System) -> Self {
        Self { system, step: 1e-5 }
    }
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
        let (n, m) = (x.nrows(), u.nrows());
        let mut a = Mat::zeros(n, n);
        let mut b = Mat::zeros(n, m);
        for j in 0..n + m {
            let (mut xp, mut xm, mut up, mut um) =
                (x.to_owned(), x.to_owned(), u.to_owned(), u.to_owned());
            let h = if j < n {
                let h = self.step * (1.0 + x[j].abs());
                xp[j] += h;
                xm[j] -= h;
                h
            } else {
                let h = self.step * (1.0 + u[j - n].abs());
                up[j - n] += h;
                um[j - n] -= h;
                h
            };
            let fp = self.predict(xp.as_ref(), up.as_ref());
            let fm = self.predict(xm.as_ref(), um.as_ref());
            for i in 0..n {
                let d = (fp[i] - fm[i]) / (2.0 * h);
                if j < n {
                    a[(i, j)] = d;
                } else {
                    b[(i, j - n)] = d;
                }
            }
        }
        (a, b)
    }
}

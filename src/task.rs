//! The control task: horizon, the quadratic cost of Eq. 6 about a reference (a goal or a
//! nominal trajectory), and the cost of a roll-out.

use faer::{Col, ColRef};

use crate::system::plant::System;

/// Horizon, reference trajectory and quadratic cost weights.
///
/// Stage cost c_t = e_tᵀ Q e_t + u_tᵀ R u_t with e_t = `System::state_error(x_t, x̄_t)`,
/// terminal cost e_Tᵀ Q_f e_T (Eq. 6). Q, R, Q_f are diagonal.
#[derive(Debug, Clone)]
pub struct Task {
    /// Number of control steps T.
    pub horizon: usize,
    /// Diagonal of Q (n).
    pub q: Vec<f64>,
    /// Diagonal of R (m).
    pub r: Vec<f64>,
    /// Diagonal of Q_f (n).
    pub qf: Vec<f64>,
    /// Reference states x̄_0..x̄_T (T + 1 states of n).
    pub reference: Vec<Col<f64>>,
    /// Cost charged to a roll-out that fails (crash, blow-up), and the cap on any roll-out.
    pub cost_cap: f64,
}

impl Task {
    /// Stage cost at step t.
    pub fn stage_cost(
        &self,
        sys: &dyn System,
        t: usize,
        x: ColRef<'_, f64>,
        u: ColRef<'_, f64>,
    ) -> f64 {
        let e = sys.state_error(x, self.reference_at(t).as_ref());
        quad(&self.q, e.as_ref()) + quad(&self.r, u)
    }
    /// Terminal cost at x_T.
    pub fn terminal_cost(&self, sys: &dyn System, x: ColRef<'_, f64>) -> f64 {
        let e = sys.state_error(x, self.reference_at(self.horizon).as_ref());
        quad(&self.qf, e.as_ref())
    }
    /// x̄_t, holding the last reference state past the end.
    pub fn reference_at(&self, t: usize) -> &Col<f64> {
        &self.reference[t.min(self.reference.len() - 1)]
    }
}

/// vᵀ diag(w) v.
pub fn quad(w: &[f64], v: ColRef<'_, f64>) -> f64 {
    w.iter().zip(v.iter()).map(|(w, v)| w * v * v).sum()
}

//! The sufficient statistics of a regression linear in its features (Eq. 5 with Δ ≈ WᵀΦ):
//! G = ΦᵀΦ, C = ΦᵀΔ and the number of rows, and the penalised Cholesky solve of
//! (G + diag(penalty)) W = C. [`super::ridge`] (Φ = [z, 1]) and [`super::rff`]
//! (Ψ = [φ(z); z; 1]) both accumulate one; each adds its rows in its own blocks.

use faer::prelude::*;
use faer::{Mat, Side};

use super::FitError;

/// G = ΦᵀΦ (p × p) and C = ΦᵀΔ (p × n) of the rows added, for features Φ whose last column
/// is the constant 1 (the intercept, never penalised). The solve reads G's lower triangle only.
#[derive(Debug, Clone)]
pub struct NormalEquations {
    /// G = ΦᵀΦ, p × p.
    pub gram: Mat<f64>,
    /// C = ΦᵀΔ, p × n.
    pub cross: Mat<f64>,
    /// Rows added. A learner that holds back a partial block (RFF) counts its rows here and
    /// adds them to G and C only for the solve.
    pub rows: usize,
}

impl NormalEquations {
    /// No rows: G and C zero, for p features and n outputs.
    pub fn zeros(p: usize, n: usize) -> Self {
        Self {
            gram: Mat::zeros(p, p),
            cross: Mat::zeros(p, n),
            rows: 0,
        }
    }

    /// Solves (G + diag(penalty)) W = C for W (p × n) with the intercept free:
    /// [`solve_penalized_owned`] on these statistics, given up (G is not copied).
    ///
    /// # Errors
    /// As [`solve_penalized`].
    pub fn solve(self, penalty: &[f64]) -> Result<Mat<f64>, FitError> {
        crate::profile::SOLVES.add(self.gram.nrows());
        solve_penalized_owned(self.gram, &self.cross, penalty, true)
    }
}

/// Solves (G + λ·D) W = C for W (p × k), D = I with, when `last_free`, the last diagonal
/// entry (the intercept) 0: [`solve_penalized`] with λ on every penalised entry.
///
/// # Errors
/// As [`solve_penalized`].
pub fn solve_ridge(
    gram: &Mat<f64>,
    cross: &Mat<f64>,
    lambda: f64,
    last_free: bool,
) -> Result<Mat<f64>, FitError> {
    solve_penalized(gram, cross, &vec![lambda; gram.nrows()], last_free)
}

/// Solves (G + diag(penalty)) W = C for W (p × k); `penalty` has p entries, and with
/// `last_free` the last column (the intercept) is not penalised. On a failed Cholesky
/// factorisation every penalised entry is raised (×10, to at least 1e-10·tr(G)/p) up to
/// four times.
///
/// # Errors
/// [`FitError::Singular`] when no penalty tried gives a positive-definite system, and
/// [`FitError::NonFinite`] when the solution is not finite.
pub fn solve_penalized(
    gram: &Mat<f64>,
    cross: &Mat<f64>,
    penalty: &[f64],
    last_free: bool,
) -> Result<Mat<f64>, FitError> {
    solve_penalized_owned(gram.clone(), cross, penalty, last_free)
}

/// [`solve_penalized`] on a G the caller gives up (no copy of it is made; its diagonal is
/// restored between attempts, so each attempt factors exactly G + diag(penalty)).
///
/// # Errors
/// As [`solve_penalized`].
pub fn solve_penalized_owned(
    mut gram: Mat<f64>,
    cross: &Mat<f64>,
    penalty: &[f64],
    last_free: bool,
) -> Result<Mat<f64>, FitError> {
    let p = gram.nrows();
    if !gram.is_all_finite() || !cross.is_all_finite() || !penalty.iter().all(|v| v.is_finite()) {
        return Err(FitError::NonFinite("sufficient statistics"));
    }
    let penalised = if last_free { p.saturating_sub(1) } else { p };
    let trace: f64 = (0..p).map(|i| gram[(i, i)]).sum::<f64>() / p as f64;
    let diagonal: Vec<f64> = (0..p).map(|i| gram[(i, i)]).collect();
    let mut lam = penalty.to_vec();
    for _ in 0..5 {
        for (i, l) in lam.iter().enumerate().take(penalised) {
            gram[(i, i)] = diagonal[i] + l;
        }
        if let Ok(llt) = gram.llt(Side::Lower) {
            let w = llt.solve(cross);
            if w.is_all_finite() {
                return Ok(w);
            }
            return Err(FitError::NonFinite("ridge solution"));
        }
        for l in &mut lam {
            *l = (*l * 10.0).max(1e-10 * trace.max(1e-300));
        }
    }
    Err(FitError::Singular { dim: p })
}

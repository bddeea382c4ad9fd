//! The sufficient statistics of a regression linear in its features (Eq. 5 with Δ ≈ WᵀΦ):
//! G = ΦᵀΦ, C = ΦᵀΔ and the number of rows, and the penalised Cholesky solve of
//! (G + diag(penalty)) W = C. [`super::ridge`] (Φ = [z, 1]) and [`super::rff`]
//! (Ψ = [φ(z); z; 1]) both accumulate one; each adds its rows in its own blocks.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt;
use faer::{Conj, Mat, MatMut};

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
    /// [`solve_penalized_owned`] on these statistics, given up (G is factored in place);
    /// `fresh` gives G again should a retry with a larger penalty be needed.
    ///
    /// # Errors
    /// As [`solve_penalized`].
    pub fn solve(
        self,
        penalty: &[f64],
        fresh: &dyn Fn() -> Mat<f64>,
    ) -> Result<Mat<f64>, FitError> {
        crate::profile::SOLVES.add(self.gram.nrows());
        solve_penalized_owned(self.gram, &self.cross, penalty, true, fresh)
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
/// four times. Reads G's lower triangle only.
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
    solve_penalized_owned(gram.clone(), cross, penalty, last_free, &|| gram.clone())
}

/// [`solve_penalized`] on a G the caller gives up: it is factored in place (faer's
/// `cholesky_in_place` and `solve_in_place_with_conj`, the steps and bits of `Mat::llt`
/// without its copy of G). A failed factorisation leaves G overwritten, so each retry
/// starts from `fresh()`, a new copy of the same G.
///
/// # Errors
/// As [`solve_penalized`].
pub fn solve_penalized_owned(
    mut gram: Mat<f64>,
    cross: &Mat<f64>,
    penalty: &[f64],
    last_free: bool,
    fresh: &dyn Fn() -> Mat<f64>,
) -> Result<Mat<f64>, FitError> {
    let p = gram.nrows();
    if !gram.is_all_finite() || !cross.is_all_finite() || !penalty.iter().all(|v| v.is_finite()) {
        return Err(FitError::NonFinite("sufficient statistics"));
    }
    let penalised = if last_free { p.saturating_sub(1) } else { p };
    let trace: f64 = (0..p).map(|i| gram[(i, i)]).sum::<f64>() / p as f64;
    let mut lam = penalty.to_vec();
    for attempt in 0..5 {
        if attempt > 0 {
            gram = fresh();
        }
        for (i, l) in lam.iter().enumerate().take(penalised) {
            gram[(i, i)] += l;
        }
        if factor_in_place(gram.as_mut()) {
            let w = solve_factored(&gram, cross);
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

/// Overwrites the lower triangle of `a` with its Cholesky factor L (faer's defaults, as
/// `Mat::llt` uses them); false when `a` is not positive definite (`a` is then garbage).
fn factor_in_place(a: MatMut<'_, f64>) -> bool {
    let par = faer::get_global_parallelism();
    let n = a.nrows();
    let mut mem = MemBuffer::new(llt::factor::cholesky_in_place_scratch::<f64>(
        n,
        par,
        Default::default(),
    ));
    llt::factor::cholesky_in_place(
        a,
        Default::default(),
        par,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .is_ok()
}

/// W = (L Lᵀ)⁻¹ C from the factor L in the lower triangle of `l` (faer's steps and defaults,
/// as `Llt::solve` takes them).
fn solve_factored(l: &Mat<f64>, cross: &Mat<f64>) -> Mat<f64> {
    let par = faer::get_global_parallelism();
    let mut w = cross.clone();
    let mut mem = MemBuffer::new(llt::solve::solve_in_place_scratch::<f64>(
        l.nrows(),
        w.ncols(),
        par,
    ));
    llt::solve::solve_in_place_with_conj(
        l.as_ref(),
        Conj::No,
        w.as_mut(),
        par,
        MemStack::new(&mut mem),
    );
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::prelude::Solve;
    use faer::Side;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn bits(m: &Mat<f64>) -> Vec<u64> {
        (0..m.ncols())
            .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)].to_bits()))
            .collect()
    }

    #[test]
    fn the_in_place_solve_has_the_bits_of_faers_llt_and_reads_only_the_lower_triangle() {
        // p = 150: faer's blocked factorisation, not only its small-matrix path.
        let (p, k) = (150, 3);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let a = Mat::<f64>::from_fn(p, 2 * p, |_, _| rng.random_range(-1.0..1.0));
        let c = Mat::<f64>::from_fn(p, k, |_, _| rng.random_range(-1.0..1.0));
        let g = &a * a.transpose();
        let penalty: Vec<f64> = (0..p).map(|i| 0.1 + i as f64 * 1e-3).collect();
        let mut penalised = g.clone();
        for (i, l) in penalty.iter().enumerate().take(p - 1) {
            penalised[(i, i)] += l;
        }
        let want = penalised.llt(Side::Lower).unwrap().solve(&c);
        // The strict upper triangle poisoned: a factorisation that read it would differ.
        let mut lower = g.clone();
        for j in 1..p {
            for i in 0..j {
                lower[(i, j)] = 1e300;
            }
        }
        let got = solve_penalized_owned(lower.clone(), &c, &penalty, true, &|| lower.clone());
        assert_eq!(bits(&got.unwrap()), bits(&want));
    }

    #[test]
    fn a_failed_factorisation_is_retried_on_a_fresh_copy_with_a_larger_penalty() {
        // One eigenvalue −1e-12: no penalty fails, the first raise (1e-10 · tr(G)/p) works.
        let p = 3;
        let g = Mat::<f64>::from_fn(p, p, |i, j| match (i, j) {
            (2, 2) => -1e-12,
            (i, j) if i == j => 1.0,
            _ => 0.0,
        });
        let c = Mat::<f64>::from_fn(p, 1, |i, _| 1.0 + i as f64);
        let raised = 1e-10 * (2.0 - 1e-12) / 3.0;
        let mut want_g = g.clone();
        for i in 0..p {
            want_g[(i, i)] += raised;
        }
        let want = want_g.llt(Side::Lower).unwrap().solve(&c);
        let got = solve_penalized(&g, &c, &[0.0; 3], false).unwrap();
        assert_eq!(bits(&got), bits(&want));
    }
}

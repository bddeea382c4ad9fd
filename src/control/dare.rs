//! The discrete algebraic Riccati equation (DARE) behind steady-state LQR:
//!
//! X = AᵀXA − (AᵀXB + S)(R + BᵀXB)⁻¹(BᵀXA + Sᵀ) + Q,  K = (R + BᵀXB)⁻¹(BᵀXA + Sᵀ),
//!
//! for the stage cost xᵀQx + 2xᵀSu + uᵀRu and the law u = −Kx. Solved by the
//! structure-preserving doubling algorithm (SDA, docs/method.md, "Numerics: the discrete algebraic Riccati equation"), then checked:
//! the closed loop A − BK must have spectral radius < 1 − margin (this is what rejects a
//! unit-circle mode that B cannot reach and Q cannot see, to which SDA still converges),
//! and the relative residual is reported. One Newton–Kleinman step polishes X when the
//! residual is above a threshold.

use faer::prelude::*;
use faer::{Mat, MatRef, Side};

use super::ControlError;

/// Why the DARE has no usable solution.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum DareError {
    /// Inconsistent matrix sizes.
    #[error("dare: shape mismatch: {0}")]
    Shape(String),
    /// NaN or infinity in an input.
    #[error("dare: {0} has non-finite entries")]
    NonFinite(&'static str),
    /// R is not symmetric positive definite.
    #[error("dare: r is not positive definite")]
    RNotPositive,
    /// Q − S R⁻¹ Sᵀ is not positive semi-definite.
    #[error("dare: q - s r^-1 s' is not positive semi-definite (min eigenvalue {0:e})")]
    QNotPsd(f64),
    /// The doubling iterates blew up: (A, B) is not stabilisable.
    #[error("dare: doubling diverged after {0} iterations; (a, b) is not stabilisable")]
    NotStabilizable(usize),
    /// The doubling did not meet its tolerance.
    #[error("dare: no convergence in {0} doubling iterations")]
    NoConvergence(usize),
    /// The solution does not stabilise the closed loop.
    #[error("dare: closed loop not stable (spectral radius {0})")]
    Unstable(f64),
    /// An eigenvalue or linear solve failed.
    #[error("dare: {0}")]
    Numerical(&'static str),
}

impl From<DareError> for ControlError {
    fn from(e: DareError) -> Self {
        ControlError::Riccati(e.to_string())
    }
}

/// Solver settings.
#[derive(Debug, Clone, PartialEq)]
pub struct DareOptions {
    /// Stop when ‖H_{k+1} − H_k‖_F ≤ `tol`·‖H_{k+1}‖_F.
    pub tol: f64,
    /// Maximum number of doubling steps (each squares the convergence factor).
    pub max_iter: usize,
    /// Accept only ρ(A − BK) < 1 − `margin`.
    pub margin: f64,
    /// Apply one Newton–Kleinman step when the relative residual is above this.
    pub polish_above: f64,
}

impl Default for DareOptions {
    fn default() -> Self {
        Self {
            tol: 1e-14,
            max_iter: 100,
            margin: 1e-9,
            polish_above: 1e-13,
        }
    }
}

/// A stabilising solution.
#[derive(Debug, Clone)]
pub struct DareSolution {
    /// X (n × n), symmetric positive semi-definite.
    pub x: Mat<f64>,
    /// K (m × n) of u = −Kx.
    pub k: Mat<f64>,
    /// ρ(A − BK).
    pub rho: f64,
    /// ‖Res(X)‖_F / max(1, ‖X‖_F).
    pub residual: f64,
    /// Doubling steps taken.
    pub iterations: usize,
    /// Whether the Newton–Kleinman polish was applied (and kept).
    pub polished: bool,
}

fn sym(m: MatRef<'_, f64>) -> Mat<f64> {
    Scale(0.5) * (m + m.transpose())
}

/// Largest eigenvalue modulus of a square matrix.
///
/// # Errors
/// [`DareError::Numerical`] when the eigenvalue iteration fails.
pub fn spectral_radius(m: MatRef<'_, f64>) -> Result<f64, DareError> {
    let ev = m
        .eigenvalues()
        .map_err(|_| DareError::Numerical("eigenvalues did not converge"))?;
    Ok(ev.iter().map(|z| z.norm()).fold(0.0, f64::max))
}

/// The standard-form problem (S folded into A and Q) and what maps back.
#[allow(non_snake_case)]
struct Reduced {
    A: Mat<f64>,
    Q: Mat<f64>,
    /// R⁻¹Sᵀ (m × n), zero without S: K = K̄ + R⁻¹Sᵀ.
    rinv_st: Mat<f64>,
    /// R⁻¹Bᵀ (m × n).
    rinv_bt: Mat<f64>,
}

/// The gain K̄ = (R + BᵀXB)⁻¹BᵀXA and the residual of the standard-form equation.
#[allow(non_snake_case)]
fn gain_and_residual(
    A: MatRef<'_, f64>,
    B: MatRef<'_, f64>,
    Q: MatRef<'_, f64>,
    R: MatRef<'_, f64>,
    X: MatRef<'_, f64>,
) -> Result<(Mat<f64>, Mat<f64>), DareError> {
    let xb = X * B;
    let m = sym((R + B.transpose() * &xb).as_ref());
    let bxa = xb.transpose() * A;
    let k = m
        .llt(Side::Lower)
        .map_err(|_| DareError::Numerical("r + b'xb is not positive definite"))?
        .solve(&bxa);
    let res = A.transpose() * X * A - X - bxa.transpose() * &k + Q;
    Ok((k, sym(res.as_ref())))
}

fn relative(res: &Mat<f64>, x: MatRef<'_, f64>) -> f64 {
    res.norm_l2() / x.norm_l2().max(1.0)
}

/// The relative residual ‖AᵀXA − X − (AᵀXB + S)(R + BᵀXB)⁻¹(BᵀXA + Sᵀ) + Q‖_F / max(1, ‖X‖_F),
/// evaluated directly in the given (cross-term) form, as an independent check.
///
/// # Errors
/// [`DareError::Numerical`] when R + BᵀXB is not positive definite.
#[allow(non_snake_case)]
pub fn riccati_residual(
    A: MatRef<'_, f64>,
    B: MatRef<'_, f64>,
    Q: MatRef<'_, f64>,
    R: MatRef<'_, f64>,
    S: Option<MatRef<'_, f64>>,
    X: MatRef<'_, f64>,
) -> Result<f64, DareError> {
    let mut c = (X * B).transpose() * A;
    if let Some(s) = S {
        c += s.transpose();
    }
    let m = sym((R + B.transpose() * X * B).as_ref());
    let k = m
        .llt(Side::Lower)
        .map_err(|_| DareError::Numerical("r + b'xb is not positive definite"))?
        .solve(&c);
    let res = A.transpose() * X * A - X - c.transpose() * k + Q;
    Ok(relative(&res, X))
}

#[allow(non_snake_case)]
fn reduce(
    A: MatRef<'_, f64>,
    B: MatRef<'_, f64>,
    Q: MatRef<'_, f64>,
    R: MatRef<'_, f64>,
    S: Option<MatRef<'_, f64>>,
) -> Result<Reduced, DareError> {
    let (n, m) = (A.nrows(), B.ncols());
    let shape = |what: &str, got: (usize, usize), want: (usize, usize)| {
        if got == want {
            Ok(())
        } else {
            Err(DareError::Shape(format!(
                "{what} is {got:?}, expected {want:?}"
            )))
        }
    };
    shape("a", (A.nrows(), A.ncols()), (n, n))?;
    shape("b", (B.nrows(), B.ncols()), (n, m))?;
    shape("q", (Q.nrows(), Q.ncols()), (n, n))?;
    shape("r", (R.nrows(), R.ncols()), (m, m))?;
    for (name, mat) in [("a", A), ("b", B), ("q", Q), ("r", R)] {
        if !mat.is_all_finite() {
            return Err(DareError::NonFinite(name));
        }
    }
    let llt = sym(R)
        .llt(Side::Lower)
        .map_err(|_| DareError::RNotPositive)?;
    let rinv_bt = llt.solve(B.transpose().to_owned());
    let (mut a, mut q, mut rinv_st) = (A.to_owned(), sym(Q), Mat::zeros(m, n));
    if let Some(s) = S {
        shape("s", (s.nrows(), s.ncols()), (n, m))?;
        if !s.is_all_finite() {
            return Err(DareError::NonFinite("s"));
        }
        rinv_st = llt.solve(s.transpose().to_owned());
        a = &a - B * &rinv_st;
        q = sym((&q - s * &rinv_st).as_ref());
    }
    let evd = q
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| DareError::Numerical("eigen-decomposition of q did not converge"))?;
    let lam = evd.S().column_vector();
    let min = (0..n).map(|i| lam[i]).fold(f64::INFINITY, f64::min);
    if min < 0.0 {
        // Round-off in Q − SR⁻¹Sᵀ: clip tiny negative eigenvalues so that I + GH stays
        // nonsingular; a clearly indefinite Q is an input error.
        if min < -1e-10 * q.norm_l2().max(1e-300) {
            return Err(DareError::QNotPsd(min));
        }
        let u = evd.U();
        let d = Mat::from_fn(n, n, |i, j| if i == j { lam[i].max(0.0) } else { 0.0 });
        q = sym((u * d * u.transpose()).as_ref());
    }
    Ok(Reduced {
        A: a,
        Q: q,
        rinv_st,
        rinv_bt,
    })
}

/// The doubling iteration (docs/method.md, "Numerics: the discrete algebraic Riccati equation") on the standard form; returns (X, iterations).
#[allow(non_snake_case)]
fn sda(
    A: MatRef<'_, f64>,
    G: Mat<f64>,
    H: Mat<f64>,
    opts: &DareOptions,
) -> Result<(Mat<f64>, usize), DareError> {
    let n = A.nrows();
    let (mut ak, mut g, mut h) = (A.to_owned(), G, H);
    let mut rhs = Mat::<f64>::zeros(n, 2 * n);
    for it in 1..=opts.max_iter {
        let w = Mat::<f64>::identity(n, n) + &g * &h;
        rhs.as_mut().subcols_mut(0, n).copy_from(&ak);
        rhs.as_mut().subcols_mut(n, n).copy_from(&g);
        w.partial_piv_lu().solve_in_place(&mut rhs);
        let (wa, wg) = (rhs.subcols(0, n), rhs.subcols(n, n));
        let dh = ak.transpose() * (&h * wa);
        g = sym((&g + &ak * wg * ak.transpose()).as_ref());
        ak = &ak * wa;
        h = sym((&h + &dh).as_ref());
        let hn = h.norm_l2();
        if !hn.is_finite() || hn > 1e150 {
            return Err(DareError::NotStabilizable(it));
        }
        if dh.norm_l2() <= opts.tol * hn {
            return Ok((h, it));
        }
    }
    Err(DareError::NoConvergence(opts.max_iter))
}

/// Solves the Stein equation E = FᵀEF + C by Smith doubling (ρ(F) < 1).
#[allow(non_snake_case)]
fn stein(F: MatRef<'_, f64>, C: Mat<f64>) -> Mat<f64> {
    let (mut f, mut e) = (F.to_owned(), C);
    for _ in 0..64 {
        let de = f.transpose() * &e * &f;
        e = sym((&e + &de).as_ref());
        f = &f * &f;
        if de.norm_l2() <= 1e-17 * e.norm_l2() {
            break;
        }
    }
    e
}

/// Solves the DARE for the stabilising X and K (u = −Kx); `S` (n × m) is the optional
/// cross weight. Shapes: A n × n, B n × m, Q n × n (⪰ 0 after folding S in), R m × m (≻ 0).
///
/// # Errors
/// [`DareError`] for bad inputs, a non-stabilisable pair, no convergence, or a closed loop
/// with ρ(A − BK) ≥ 1 − margin.
#[allow(non_snake_case)]
pub fn solve(
    A: MatRef<'_, f64>,
    B: MatRef<'_, f64>,
    Q: MatRef<'_, f64>,
    R: MatRef<'_, f64>,
    S: Option<MatRef<'_, f64>>,
    opts: &DareOptions,
) -> Result<DareSolution, DareError> {
    let red = reduce(A, B, Q, R, S)?;
    let G = sym((B * &red.rinv_bt).as_ref());
    let (mut X, iterations) = sda(red.A.as_ref(), G, red.Q.clone(), opts)?;
    let (mut kbar, res) = gain_and_residual(red.A.as_ref(), B, red.Q.as_ref(), R, X.as_ref())?;
    let mut residual = relative(&res, X.as_ref());
    let acl = &red.A - B * &kbar;
    let mut rho = spectral_radius(acl.as_ref())?;
    let mut polished = false;
    if residual > opts.polish_above && rho < 1.0 {
        // One Newton–Kleinman step in correction form: E = A_clᵀ E A_cl + Res(X).
        let x2 = sym((&X + stein(acl.as_ref(), res)).as_ref());
        let (k2, res2) = gain_and_residual(red.A.as_ref(), B, red.Q.as_ref(), R, x2.as_ref())?;
        let r2 = relative(&res2, x2.as_ref());
        if r2 < residual {
            let rho2 = spectral_radius((&red.A - B * &k2).as_ref())?;
            if rho2 < 1.0 {
                (X, kbar, residual, rho, polished) = (x2, k2, r2, rho2, true);
            }
        }
    }
    if !rho.is_finite() || rho >= 1.0 - opts.margin {
        return Err(DareError::Unstable(rho));
    }
    Ok(DareSolution {
        k: kbar + &red.rinv_st,
        x: X,
        rho,
        residual,
        iterations,
        polished,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Purpose};
    use crate::system::cartpole::Cartpole;
    use faer::mat;
    use rand_distr::{Distribution, StandardNormal};

    fn randn(r: usize, c: usize, scale: f64, seed: u32) -> Mat<f64> {
        let mut rng = stream(11, seed, Purpose::Test, 0);
        Mat::from_fn(r, c, |_, _| {
            let z: f64 = StandardNormal.sample(&mut rng);
            scale * z
        })
    }
    fn eye(n: usize) -> Mat<f64> {
        Mat::identity(n, n)
    }
    fn spd(n: usize, seed: u32) -> Mat<f64> {
        let m = randn(n, n, 1.0, seed);
        m.transpose() * &m + Scale(0.1) * eye(n)
    }
    /// Checks the identities a stabilising solution satisfies and returns it.
    fn checked(
        a: &Mat<f64>,
        b: &Mat<f64>,
        q: &Mat<f64>,
        r: &Mat<f64>,
        s: Option<&Mat<f64>>,
    ) -> DareSolution {
        let sv = s.map(|s| s.as_ref());
        let sol = solve(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            sv,
            &DareOptions::default(),
        )
        .unwrap();
        let x = &sol.x;
        assert!(sol.residual <= 1e-9, "residual {}", sol.residual);
        let indep = riccati_residual(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            sv,
            x.as_ref(),
        )
        .unwrap();
        assert!(indep <= 1e-9, "independent residual {indep}");
        assert!((x - x.transpose()).norm_max() <= 1e-12 * x.norm_max());
        let lam = x.self_adjoint_eigenvalues(Side::Lower).unwrap();
        assert!(lam[0] >= -1e-9 * x.norm_l2(), "X not PSD: {}", lam[0]);
        let rho = spectral_radius((a - b * &sol.k).as_ref()).unwrap();
        assert!(rho < 1.0 && (rho - sol.rho).abs() < 1e-12);
        // K = (R + BᵀXB)⁻¹(BᵀXA + Sᵀ).
        let mut c = b.transpose() * x * a;
        if let Some(s) = s {
            c += s.transpose();
        }
        let lhs = (r + b.transpose() * x * b) * &sol.k;
        assert!((&lhs - &c).norm_max() <= 1e-9 * c.norm_max().max(1.0));
        sol
    }

    #[test]
    fn double_integrator_matches_value_iteration() {
        let a = mat![[1.0, 0.1], [0.0, 1.0]];
        let b = mat![[0.005], [0.1]];
        let (q, r) = (eye(2), eye(1));
        let sol = checked(&a, &b, &q, &r, None);
        // Riccati (value) iteration from X = 0 converges to the stabilising solution.
        let mut x = Mat::<f64>::zeros(2, 2);
        for _ in 0..5000 {
            let m = &r + b.transpose() * &x * &b;
            let k = m.llt(Side::Lower).unwrap().solve(b.transpose() * &x * &a);
            x = &q + a.transpose() * &x * &a - (a.transpose() * &x * &b) * &k;
        }
        assert!((&x - &sol.x).norm_max() <= 1e-9 * sol.x.norm_max());
        assert!(sol.iterations < 20);
    }

    #[test]
    fn open_loop_unstable_systems_are_stabilised() {
        // Cart-pole upright, Euler dt = 0.02 on the continuous Jacobian.
        let cp = Cartpole::default();
        let f = |s: [f64; 4], u: f64| cp.derivative(s, u);
        let h = 1e-6;
        let mut a = eye(4);
        for j in 0..4 {
            let (mut sp, mut sm) = ([0.0; 4], [0.0; 4]);
            (sp[j], sm[j]) = (h, -h);
            let (fp, fm) = (f(sp, 0.0), f(sm, 0.0));
            for i in 0..4 {
                a[(i, j)] += 0.02 * (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        let fu = f([0.0; 4], 1.0);
        let b = Mat::from_fn(4, 1, |i, _| 0.02 * fu[i]);
        assert!(spectral_radius(a.as_ref()).unwrap() > 1.05);
        checked(&a, &b, &eye(4), &eye(1), None);
        // An unstable upper-triangular pair with a rank-one Q.
        let a = mat![[2.0, 1.0], [0.0, 0.5]];
        let b = mat![[0.0], [1.0]];
        let q = mat![[1.0, 0.0], [0.0, 0.0]];
        checked(&a, &b, &q, &eye(1), None);
    }

    #[test]
    fn random_21_state_systems_solve_to_small_residual() {
        let a = randn(21, 21, 1.1 / 21f64.sqrt(), 1);
        let b = randn(21, 4, 1.0, 2);
        assert!(spectral_radius(a.as_ref()).unwrap() > 1.0);
        checked(&a, &b, &eye(21), &eye(4), None);
        let c = randn(3, 21, 1.0, 3);
        let q = Scale(1e4) * (c.transpose() * &c);
        let sol = checked(&a, &b, &q, &(Scale(1e-3) * eye(4)), None);
        assert!(
            sol.residual <= 1e-12,
            "badly scaled case residual {}",
            sol.residual
        );
        let a = randn(21, 21, 1.6 / 21f64.sqrt(), 4);
        checked(&a, &b, &spd(21, 5), &spd(4, 6), None);
    }

    #[test]
    fn cross_term_solution_satisfies_the_cross_term_equation() {
        let (n, m) = (6, 2);
        let a = randn(n, n, 1.3 / (n as f64).sqrt(), 7);
        let b = randn(n, m, 1.0, 8);
        // [Q S; Sᵀ R] = MᵀM + εI is positive definite, so Q − SR⁻¹Sᵀ ⪰ 0.
        let w = spd(n + m, 9);
        let q = w.submatrix(0, 0, n, n).to_owned();
        let s = w.submatrix(0, n, n, m).to_owned();
        let r = w.submatrix(n, n, m, m).to_owned();
        checked(&a, &b, &q, &r, Some(&s));
    }

    #[test]
    fn non_stabilisable_pair_is_reported() {
        let a = mat![[1.5, 0.0], [0.0, 0.5]];
        let b = mat![[0.0], [1.0]];
        let e = solve(
            a.as_ref(),
            b.as_ref(),
            eye(2).as_ref(),
            eye(1).as_ref(),
            None,
            &DareOptions::default(),
        );
        assert!(matches!(e, Err(DareError::NotStabilizable(_))), "{e:?}");
        let ce: ControlError = e.unwrap_err().into();
        assert!(matches!(ce, ControlError::Riccati(_)));
    }

    #[test]
    fn unreachable_unit_circle_mode_is_rejected_by_the_rho_check() {
        let a = mat![[1.0, 0.0], [0.0, 0.5]];
        let b = mat![[0.0], [1.0]];
        let q = mat![[0.0, 0.0], [0.0, 1.0]];
        let e = solve(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            eye(1).as_ref(),
            None,
            &DareOptions::default(),
        );
        match e {
            Err(DareError::Unstable(rho)) => assert!((rho - 1.0).abs() < 1e-9),
            other => panic!("expected Unstable, got {other:?}"),
        }
    }

    #[test]
    fn bad_inputs_are_rejected() {
        let opts = DareOptions::default();
        let (a, b) = (eye(2), mat![[0.0], [1.0]]);
        let e = solve(
            a.as_ref(),
            b.as_ref(),
            eye(2).as_ref(),
            mat![[0.0]].as_ref(),
            None,
            &opts,
        );
        assert_eq!(e.unwrap_err(), DareError::RNotPositive);
        let q = mat![[1.0, 0.0], [0.0, -1.0]];
        let e = solve(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            eye(1).as_ref(),
            None,
            &opts,
        );
        assert!(matches!(e, Err(DareError::QNotPsd(_))));
        let e = solve(
            a.as_ref(),
            b.as_ref(),
            eye(3).as_ref(),
            eye(1).as_ref(),
            None,
            &opts,
        );
        assert!(matches!(e, Err(DareError::Shape(_))));
        let q = mat![[f64::NAN, 0.0], [0.0, 1.0]];
        let e = solve(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            eye(1).as_ref(),
            None,
            &opts,
        );
        assert_eq!(e.unwrap_err(), DareError::NonFinite("q"));
    }
}

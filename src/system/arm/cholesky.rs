//! The 7 × 7 Cholesky solve M x = b of the arm's forward dynamics on lanes, with the bits
//! of faer 0.24's `m.llt(Side::Lower)?.solve(b)` in every lane.
//!
//! faer's kernels for this size are reproduced operation for operation (read from its
//! source and checked bit for bit by the tests below), so the lockstep simulator
//! ([`super::lanes`]) and the scalar reference ([`super::dynamics::Chain::forward_dynamics`])
//! agree exactly:
//!
//! - **factor** (`simd_cholesky`, one row batch, left-looking): for each column j and row
//!   i ≥ j, a_ij ← fma(−l_jk, l_ik, a_ij) for k = 0, 1, …, j−1 in order; then
//!   d_j = √a_jj and l_ij = a_ij · (1 / d_j) for i ≥ j — the stored diagonal is a_jj · (1/d_j),
//!   not d_j. It fails (`NonPositivePivot`) unless a_jj > 0 and d_j is finite and non-zero.
//! - **forward solve** L y = b (`solve_lower_triangular_in_place`, 7 = 4 + 3): the 4 × 4 and
//!   3 × 3 base cases y_i = b_i · (1/l_ii) + Σ_k ((−l_ik) · (1/l_ii)) · y_k summed left to
//!   right without fusion, and between them the column-major `matvec`
//!   b_i ← fma(l_ik, −y_k, b_i) for k = 0..3 in order.
//! - **back solve** Lᵀ x = y (the same routine on the reversed transpose, 7 = 4 + 3): base
//!   cases on rows 6..3 and 2..0, and between them the row-major `matvec`
//!   y_i ← y_i + (−((p₃ + p₅) + (p₄ + p₆))), p_k = fma(l_ki, x_k, 0), for i = 0, 1, 2: the
//!   four-lane dot product with its pairwise reduction (pulp's AVX2 `reduce_sum`, the
//!   instruction set faer dispatches to on x86-64 without the nightly `x86-v4` feature).

use crate::simd::lanes::Lanes;

/// Matrix size.
pub const N: usize = 7;

/// The forward-solve base case: y_i = b_i·(1/t_ii) + Σ_{k<i} ((−t_ik)·(1/t_ii))·y_k, left
/// to right, for the lower triangle `t`.
#[inline(always)]
fn base_case<V: Lanes, const K: usize>(t: &[[V; K]; K], y: &mut [V; K]) {
    let one = V::splat(1.0);
    for i in 0..K {
        let inv = one.div(t[i][i]);
        let mut acc = y[i].mul(inv);
        for k in 0..i {
            acc = acc.add(t[i][k].neg().mul(inv).mul(y[k]));
        }
        y[i] = acc;
    }
}

/// The K × K block t_ik = l\[rows\[i\]\]\[cols\[k\]\] of `l`.
#[inline(always)]
fn block<V: Lanes, const K: usize>(
    l: &[[V; N]; N],
    rows: [usize; K],
    cols: [usize; K],
) -> [[V; K]; K] {
    let mut t = [[l[0][0]; K]; K];
    for i in 0..K {
        for k in 0..K {
            t[i][k] = l[rows[i]][cols[k]];
        }
    }
    t
}

/// tᵀ.
#[inline(always)]
fn transposed<V: Lanes, const K: usize>(t: &[[V; K]; K]) -> [[V; K]; K] {
    let mut out = *t;
    for i in 0..K {
        for k in 0..K {
            out[i][k] = t[k][i];
        }
    }
    out
}

/// Solves M x = b for the symmetric positive definite `m` (its lower triangle, m\[i\]\[j\] for
/// i ≥ j, is read) on lanes. A lane whose factorisation fails as faer's would, or whose
/// solution is not finite, gets NaN in every entry (the scalar reference's `None`).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // triangular index loops
pub fn solve<V: Lanes>(m: &[[V; N]; N], b: [V; N]) -> [V; N] {
    let zero = V::splat(0.0);
    let one = V::splat(1.0);
    let mut l = [[zero; N]; N];
    // 0 while every lane's factorisation succeeds; NaN (or a NaN lane) once one fails.
    let mut bad = zero;
    for j in 0..N {
        for i in j..N {
            let mut acc = m[i][j];
            for k in 0..j {
                acc = l[j][k].neg().mul_add(l[i][k], acc);
            }
            l[i][j] = acc;
        }
        let d = l[j][j].sqrt();
        // faer: fails unless a_jj > 0 (then d > 0) and d is finite. d·0 is NaN for an
        // infinite or NaN d (a_jj < 0 or NaN gives a NaN d); d = ±0 is caught by the select.
        bad = bad.add(d.mul(zero));
        bad = V::select(d.eq(zero), V::splat(f64::NAN), bad);
        let inv = one.div(d);
        for i in j..N {
            l[i][j] = l[i][j].mul(inv);
        }
    }
    // Forward solve L y = b.
    let mut top = [b[0], b[1], b[2], b[3]];
    base_case(&block(&l, [0, 1, 2, 3], [0, 1, 2, 3]), &mut top);
    let mut bot = [b[4], b[5], b[6]];
    for (k, y) in top.iter().enumerate() {
        let ny = y.neg();
        for (a, v) in bot.iter_mut().enumerate() {
            *v = l[4 + a][k].mul_add(ny, *v);
        }
    }
    base_case(&block(&l, [4, 5, 6], [4, 5, 6]), &mut bot);
    // Back solve Lᵀ x = y, as faer's lower solve of the reversed transpose: T_ik = l[6−k][6−i]
    // on r_i = y_{6−i}.
    let mut r_top = [bot[2], bot[1], bot[0], top[3]];
    base_case(
        &transposed(&block(&l, [6, 5, 4, 3], [6, 5, 4, 3])),
        &mut r_top,
    );
    // x_3..x_6 are known (r_top = x_6, x_5, x_4, x_3); rows 0..2 get the dot products.
    let x_hi = [r_top[3], r_top[2], r_top[1], r_top[0]]; // x_3, x_4, x_5, x_6
    let mut y_lo = [top[0], top[1], top[2]];
    for (a, y) in y_lo.iter_mut().enumerate() {
        let mut p = [zero; 4];
        for b in 0..4 {
            p[b] = l[3 + b][a].mul_add(x_hi[b], zero);
        }
        let dot = p[0].add(p[2]).add(p[1].add(p[3]));
        *y = y.add(dot.neg());
    }
    let mut r_bot = [y_lo[2], y_lo[1], y_lo[0]];
    base_case(&transposed(&block(&l, [2, 1, 0], [2, 1, 0])), &mut r_bot);
    let x = [
        r_bot[2], r_bot[1], r_bot[0], x_hi[0], x_hi[1], x_hi[2], x_hi[3],
    ];
    // The reference returns None (NaN here) when any entry is not finite.
    let mut poison = bad;
    for v in &x {
        poison = poison.add(v.mul(zero));
    }
    let ok = poison.eq(zero);
    let mut out = x;
    for v in out.iter_mut() {
        *v = V::select(ok, *v, V::splat(f64::NAN));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::prelude::Solve;
    use faer::{Mat, Side};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// faer's solve, None where `llt` fails or the solution is not finite (the reference).
    fn faer_solve(m: &[[f64; N]; N], b: &[f64; N]) -> Option<[f64; N]> {
        let a = Mat::from_fn(N, N, |i, j| m[i][j]);
        let llt = a.llt(Side::Lower).ok()?;
        let x = llt.solve(Mat::from_fn(N, 1, |i, _| b[i]));
        let out: [f64; N] = std::array::from_fn(|i| x[(i, 0)]);
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    /// Random SPD matrices B Bᵀ + δ I of varied conditioning and right-hand sides.
    fn cases(n: usize) -> Vec<([[f64; N]; N], [f64; N])> {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        (0..n)
            .map(|c| {
                let scale = 10f64.powi((c % 7) as i32 - 3);
                let g: [[f64; N]; N] =
                    std::array::from_fn(|_| std::array::from_fn(|_| rng.random::<f64>() - 0.5));
                let delta = 10f64.powi(-((c % 5) as i32) * 2);
                let m = std::array::from_fn(|i| {
                    std::array::from_fn(|j| {
                        let s: f64 = (0..N).map(|k| g[i][k] * g[j][k]).sum();
                        scale * (s + if i == j { delta } else { 0.0 })
                    })
                });
                let b = std::array::from_fn(|_| 20.0 * rng.random::<f64>() - 10.0);
                (m, b)
            })
            .collect()
    }

    #[test]
    fn f64_solve_has_the_bits_of_faer_llt_solve() {
        for (m, b) in cases(2000) {
            let want = faer_solve(&m, &b).expect("SPD");
            let got = solve::<f64>(&m, b);
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "{m:?} {b:?}");
        }
    }

    #[test]
    fn failures_give_nan_as_faer_fails() {
        let (mut m, b) = cases(1).remove(0);
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            m[3][3] = bad;
            assert!(faer_solve(&m, &b).is_none());
            assert!(solve::<f64>(&m, b).iter().all(|v| v.is_nan()), "{bad}");
        }
    }
}

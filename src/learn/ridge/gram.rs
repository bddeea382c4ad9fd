//! The ridge fit's sufficient statistics, G += ΦᵀΦ and C += ΦᵀΔ (Φ = [z, 1], z the
//! standardised inputs), block by block of [`super::BLOCK_ROWS`] rows, summed in the order
//! faer's `matmul` sums each block, so the bits are faer's, without its set-up per block
//! (faer's two products of a 128-row block with p = 6, n = 4 take ≈ 1.25 µs, most of a DaD
//! refit's time before this kernel).
//!
//! faer 0.24 (`linalg::matmul::matmul_imp`) sends a product of m·n·k ≤ 4096 to nano-gemm,
//! which sums k in runs of 64, a fused multiply-add chain per run added to the destination;
//! a larger one goes to private-gemm, whose chain covers the whole block (k ≤ 128 here). A
//! product with one output column (n = 1, a matrix-vector product) or one row takes other
//! paths, so sets with one state entry, or with a [Φ | Δ] row wider than [`WIDTH`], keep
//! faer ([`supports`]). `gram::tests` compares the bits with faer's, as dispatched on the
//! machine running it, for every supported shape (on this project's AVX-512 machine).

use faer::Mat;

use crate::simd::Isa;

/// The widest [Φ | Δ] row (p + n entries) the kernel takes.
pub(super) const WIDTH: usize = 16;

/// faer's bound on m·n·k for nano-gemm.
const NANO_GEMM_MAX: usize = 4096;

/// nano-gemm's run of k.
const NANO_RUN: usize = 64;

/// Whether [`add_block`] reproduces faer for Φ of p columns and n targets.
pub(super) fn supports(p: usize, n: usize) -> bool {
    p >= 2 && n >= 2 && p + n <= WIDTH
}

/// Pairs for [`add_pairs`]: row-major inputs (d = p − 1 each) and targets (n each),
/// standardised as z = (v − μ) / σ.
pub(super) struct Pairs<'a> {
    pub inputs: &'a [f64],
    pub targets: &'a [f64],
    pub mean: &'a [f64],
    pub std: &'a [f64],
}

/// Adds ΦᵀΦ to `gram` (p × p) and ΦᵀΔ to `cross` (p × n), block by block of
/// [`super::BLOCK_ROWS`] rows, bit for bit as `matmul(gram, Accum::Add, Φᵀ, Φ, 1.0,
/// Par::Seq)` and the same for `cross` would per block, when [`supports`]`(p, n)`.
pub(super) fn add_pairs(isa: Isa, gram: &mut Mat<f64>, cross: &mut Mat<f64>, pairs: &Pairs<'_>) {
    let (p, n) = (gram.nrows(), cross.ncols());
    debug_assert!(supports(p, n) && pairs.mean.len() + 1 == p);
    const B: usize = super::BLOCK_ROWS;
    // ψ rows, zero past p + n: each block overwrites entries 0..p + n of its rows.
    let mut psi = vec![[0.0; WIDTH]; B];
    let (d, blocks) = (p - 1, pairs.targets.chunks(B * n));
    for (inputs, targets) in pairs.inputs.chunks(B * d).zip(blocks) {
        let block = Pairs {
            inputs,
            targets,
            ..*pairs
        };
        add_block(isa, gram, cross, &block, &mut psi[..targets.len() / n]);
    }
}

/// [`add_pairs`] of one block (its rows' ψ built in `psi`).
fn add_block(
    isa: Isa,
    g: &mut Mat<f64>,
    c: &mut Mat<f64>,
    b: &Pairs<'_>,
    psi: &mut [[f64; WIDTH]],
) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2,fma,avx512f")]
        unsafe fn wide(
            g: &mut Mat<f64>,
            c: &mut Mat<f64>,
            b: &Pairs<'_>,
            psi: &mut [[f64; WIDTH]],
        ) {
            dispatch(g, c, b, psi);
        }
        #[target_feature(enable = "avx2,fma")]
        unsafe fn narrow(
            g: &mut Mat<f64>,
            c: &mut Mat<f64>,
            b: &Pairs<'_>,
            psi: &mut [[f64; WIDTH]],
        ) {
            dispatch(g, c, b, psi);
        }
        if isa == Isa::Avx512 && isa.is_supported() {
            // SAFETY: the processor supports AVX-512 F, AVX2 and FMA (checked).
            return unsafe { wide(g, c, b, psi) };
        }
        if isa >= Isa::Avx2 && Isa::Avx2.is_supported() {
            // SAFETY: the processor supports AVX2 and FMA (checked).
            return unsafe { narrow(g, c, b, psi) };
        }
    }
    let _ = isa;
    dispatch(g, c, b, psi);
}

/// [`kernel`] with p fixed for the common sizes (its sums then stay in registers).
#[inline(always)]
fn dispatch(g: &mut Mat<f64>, c: &mut Mat<f64>, b: &Pairs<'_>, psi: &mut [[f64; WIDTH]]) {
    match g.nrows() {
        3 => kernel::<3>(g, c, b, psi),
        4 => kernel::<4>(g, c, b, psi),
        5 => kernel::<5>(g, c, b, psi),
        6 => kernel::<6>(g, c, b, psi),
        7 => kernel::<7>(g, c, b, psi),
        8 => kernel::<8>(g, c, b, psi),
        _ => kernel::<0>(g, c, b, psi),
    }
}

/// The sums of one block for p = P (any p for P = 0). Row k is ψ = [z, 1, Δ] (zeros up to
/// [`WIDTH`]), and row i of the sums takes ψ_i ψ: one fused multiply-add per entry, in row
/// order. At row 64 the products nano-gemm would do move their sums to the destination and
/// start again; at the block's end all do.
#[inline(always)]
fn kernel<const P: usize>(
    gram: &mut Mat<f64>,
    cross: &mut Mat<f64>,
    block: &Pairs<'_>,
    psi: &mut [[f64; WIDTH]],
) {
    let p = if P == 0 { gram.nrows() } else { P };
    let (d, n) = (p - 1, cross.ncols());
    let rows = psi.len();
    // Every ψ first, row by row (d contiguous entries in, d out), each written long before
    // the sums read it whole.
    let (mean, std) = (&block.mean[..d], &block.std[..d]);
    for (row, v) in psi.iter_mut().zip(block.inputs.chunks_exact(d)) {
        for c in 0..d {
            row[c] = (v[c] - mean[c]) / std[c];
        }
    }
    for row in psi.iter_mut() {
        row[d] = 1.0;
    }
    match n {
        2 => copy_targets::<2>(psi, block.targets, p),
        3 => copy_targets::<3>(psi, block.targets, p),
        4 => copy_targets::<4>(psi, block.targets, p),
        5 => copy_targets::<5>(psi, block.targets, p),
        6 => copy_targets::<6>(psi, block.targets, p),
        7 => copy_targets::<7>(psi, block.targets, p),
        8 => copy_targets::<8>(psi, block.targets, p),
        _ => {
            for (row, y) in psi.iter_mut().zip(block.targets.chunks_exact(n)) {
                row[p..p + n].copy_from_slice(y);
            }
        }
    }
    let runs = (p * p * rows <= NANO_GEMM_MAX, p * n * rows <= NANO_GEMM_MAX);
    if P == 0 {
        sum_block(gram, cross, psi, runs, &mut vec![[0.0; WIDTH]; p]);
    } else {
        sum_block(gram, cross, psi, runs, &mut [[0.0; WIDTH]; P]);
    }
}

/// Each target row Δ (N entries) into its ψ row after the p entries of [z, 1], row by row
/// (one move of N entries each).
#[inline(always)]
fn copy_targets<const N: usize>(psi: &mut [[f64; WIDTH]], targets: &[f64], p: usize) {
    let (rows, _) = targets.as_chunks::<N>();
    for (row, y) in psi.iter_mut().zip(rows) {
        row[p..p + N].copy_from_slice(y);
    }
}

/// The block's sums in `acc` (p rows, zero), moved to the destinations at row 64 for the
/// products `runs` marks as nano-gemm's, and at the end for all.
#[inline(always)]
fn sum_block(
    gram: &mut Mat<f64>,
    cross: &mut Mat<f64>,
    psi: &[[f64; WIDTH]],
    runs: (bool, bool),
    acc: &mut [[f64; WIDTH]],
) {
    let (first, rest) = psi.split_at(psi.len().min(NANO_RUN));
    sum_rows(acc, first);
    if !rest.is_empty() && (runs.0 || runs.1) {
        flush(gram, cross, acc, runs);
    }
    sum_rows(acc, rest);
    flush(gram, cross, acc, (true, true));
}

/// acc_i += ψ_i ψ for every row ψ, in row order (see [`kernel`]).
#[inline(always)]
fn sum_rows(acc: &mut [[f64; WIDTH]], psi: &[[f64; WIDTH]]) {
    for psi in psi {
        for (sums, a) in acc.iter_mut().zip(psi) {
            for (s, b) in sums.iter_mut().zip(psi) {
                *s = a.mul_add(*b, *s);
            }
        }
    }
}

/// Adds the sums of G (when `which.0`) and of C (when `which.1`) to their destinations and
/// clears them.
#[inline(always)]
fn flush(gram: &mut Mat<f64>, cross: &mut Mat<f64>, acc: &mut [[f64; WIDTH]], which: (bool, bool)) {
    let (p, n) = (gram.nrows(), cross.ncols());
    for (i, row) in acc.iter_mut().enumerate() {
        if which.0 {
            for (j, s) in row[..p].iter_mut().enumerate() {
                gram[(i, j)] += *s;
                *s = 0.0;
            }
        }
        if which.1 {
            for (j, s) in row[p..p + n].iter_mut().enumerate() {
                cross[(i, j)] += *s;
                *s = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Par};
    use rand::{Rng, SeedableRng};

    use super::super::BLOCK_ROWS;
    use super::*;

    /// faer's two products onto `g` and `c`, block by block as the ridge fit did them.
    fn faer_sums(g: &mut Mat<f64>, c: &mut Mat<f64>, set: &Pairs<'_>) {
        let (p, n) = (g.nrows(), c.ncols());
        let (d, rows) = (p - 1, set.targets.len() / n);
        let phi = Mat::from_fn(rows, p, |k, j| match j < d {
            true => (set.inputs[k * d + j] - set.mean[j]) / set.std[j],
            false => 1.0,
        });
        let y = Mat::from_fn(rows, n, |k, j| set.targets[k * n + j]);
        for start in (0..rows).step_by(BLOCK_ROWS) {
            let b = (rows - start).min(BLOCK_ROWS);
            let pb = phi.as_ref().subrows(start, b);
            matmul(g.as_mut(), Accum::Add, pb.transpose(), pb, 1.0, Par::Seq);
            let yb = y.as_ref().subrows(start, b);
            matmul(c.as_mut(), Accum::Add, pb.transpose(), yb, 1.0, Par::Seq);
        }
    }

    /// Every supported (p, n), blocks of 1…128 rows and sets of several blocks, on each
    /// instruction set the processor has: faer's bits, onto non-zero destinations.
    #[test]
    fn the_sums_are_faers_bit_for_bit() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        let sizes: Vec<usize> = (1..=BLOCK_ROWS)
            .filter(|r| r % 7 == 1 || r % 32 <= 1 || *r > 120)
            .chain([129, 192, 200, 256, 300, 1078])
            .collect();
        let mut checked = 0;
        for p in 2..WIDTH {
            for n in 2..=WIDTH - p {
                for &rows in &sizes {
                    let d = p - 1;
                    let mut u = |s: f64| (rng.random::<f64>() - 0.5) * s;
                    let inputs: Vec<f64> = (0..rows * d).map(|_| u(10.0)).collect();
                    let targets: Vec<f64> = (0..rows * n).map(|_| u(1.0)).collect();
                    let mean: Vec<f64> = (0..d).map(|_| u(2.0)).collect();
                    let std: Vec<f64> = (0..d).map(|_| 0.5 + u(0.5).abs()).collect();
                    let g0 = Mat::from_fn(p, p, |_, _| u(100.0));
                    let c0 = Mat::from_fn(p, n, |_, _| u(100.0));
                    let set = Pairs {
                        inputs: &inputs,
                        targets: &targets,
                        mean: &mean,
                        std: &std,
                    };
                    let (mut g, mut c) = (g0.clone(), c0.clone());
                    faer_sums(&mut g, &mut c, &set);
                    for isa in Isa::supported() {
                        let (mut g1, mut c1) = (g0.clone(), c0.clone());
                        add_pairs(isa, &mut g1, &mut c1, &set);
                        let bits = |m: &Mat<f64>| -> Vec<u64> {
                            (0..m.ncols())
                                .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)].to_bits()))
                                .collect()
                        };
                        let at = format!("p {p}, n {n}, {rows} rows, {isa:?}");
                        assert_eq!(bits(&g), bits(&g1), "G differs: {at}");
                        assert_eq!(bits(&c), bits(&c1), "C differs: {at}");
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 2000, "{checked} shapes checked");
    }
}

//! Batched RFF evaluation on lanes (one state per lane, [`crate::simd`]): the random
//! features of W states at once — Ωz + b by fused multiply-adds, cos vectorised — and the
//! prediction x̂' = x + Wᵀψ of W states with the weights streamed once per W states instead
//! of once per state.
//!
//! The layouts are padded so every loop runs on full chunks: the features to a multiple of
//! [`FEATURE_CHUNK`] (zero frequencies, zero phases and zero weights, which add +0 to a
//! sum), the outputs to a multiple of [`OUTPUT_CHUNK`], and a batch to a multiple of the
//! lane count (the last state repeated, its results dropped). Each lane does the same
//! operations in the same order whatever the lane count, so a state's prediction has the
//! same bits alone, in any batch and on any instruction set.

use crate::simd::lanes::Lanes;
use crate::simd::trig::cos;

/// Features computed together (independent dependency chains per lane).
pub const FEATURE_CHUNK: usize = 4;
/// Outputs accumulated together in registers.
pub const OUTPUT_CHUNK: usize = 8;

/// Ω and b padded and interleaved for the lane kernels.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureRows {
    /// Input dimension d.
    pub dim: usize,
    /// Features D.
    pub count: usize,
    /// D rounded up to a multiple of [`FEATURE_CHUNK`].
    pub padded: usize,
    /// Per chunk c of features and input j: the chunk's frequencies ω_{c·4+i, j}, i < 4,
    /// at `((c · d) + j) · 4 + i`.
    omega: Vec<f64>,
    /// Phases, padded with zeros.
    phase: Vec<f64>,
}

impl FeatureRows {
    /// From Ω (D × d, entry (k, j) by `omega(k, j)`) and b (D).
    pub fn new(dim: usize, phase: &[f64], omega: impl Fn(usize, usize) -> f64) -> Self {
        let count = phase.len();
        let padded = count.div_ceil(FEATURE_CHUNK) * FEATURE_CHUNK;
        let mut om = vec![0.0; padded * dim];
        for k in 0..count {
            let (c, i) = (k / FEATURE_CHUNK, k % FEATURE_CHUNK);
            for j in 0..dim {
                om[(c * dim + j) * FEATURE_CHUNK + i] = omega(k, j);
            }
        }
        let mut ph = phase.to_vec();
        ph.resize(padded, 0.0);
        Self {
            dim,
            count,
            padded,
            omega: om,
            phase: ph,
        }
    }

    /// cos(ω_k·z + b_k) for every padded feature k and lane: `z` holds the d inputs of the
    /// lanes (input j's lanes at `j · LANES`), `out` the `padded` results (feature k's lanes
    /// at `k · LANES`). Two chunks at a time: eight independent multiply-add chains per lane
    /// keep both FMA units busy (four cannot hide their latency). Each feature's sum runs
    /// over j = 0..d in the same order either way. Lane kernel (inline).
    #[inline(always)]
    fn cos_lanes<V: Lanes>(&self, z: &[f64], out: &mut [f64]) {
        const PAIR: usize = 2 * FEATURE_CHUNK;
        let (d, l) = (self.dim, V::LANES);
        let chunks = self.omega.chunks_exact(d * PAIR);
        let tail_omega = chunks.remainder();
        let phases = self.phase.as_chunks::<PAIR>();
        let mut outs = out.chunks_exact_mut(PAIR * l);
        for ((w, ph), o) in chunks.zip(phases.0).zip(&mut outs) {
            let (w0, w1) = w.split_at(d * FEATURE_CHUNK);
            let mut pre = ph.map(V::splat);
            for ((zj, a), b) in z
                .chunks_exact(l)
                .zip(w0.as_chunks::<FEATURE_CHUNK>().0)
                .zip(w1.as_chunks::<FEATURE_CHUNK>().0)
            {
                let zj = V::load(zj);
                for i in 0..FEATURE_CHUNK {
                    pre[i] = V::splat(a[i]).mul_add(zj, pre[i]);
                    pre[FEATURE_CHUNK + i] = V::splat(b[i]).mul_add(zj, pre[FEATURE_CHUNK + i]);
                }
            }
            for (i, p) in pre.into_iter().enumerate() {
                cos(p).store(&mut o[i * l..]);
            }
        }
        // An odd last chunk of four features.
        if !tail_omega.is_empty() {
            let mut pre: [V; FEATURE_CHUNK] = std::array::from_fn(|i| V::splat(phases.1[i]));
            for (zj, a) in z
                .chunks_exact(l)
                .zip(tail_omega.as_chunks::<FEATURE_CHUNK>().0)
            {
                let zj = V::load(zj);
                for i in 0..FEATURE_CHUNK {
                    pre[i] = V::splat(a[i]).mul_add(zj, pre[i]);
                }
            }
            let o = outs.into_remainder();
            for (i, p) in pre.into_iter().enumerate() {
                cos(p).store(&mut o[i * l..]);
            }
        }
    }
}

thread_local! {
    /// Each thread's scratch for the lane kernels (inputs and features of a group of
    /// states), grown as needed and reused, so a batch allocates and clears nothing.
    static SCRATCH: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// This thread's scratch with at least `len` values (taken out of the thread-local; give it
/// back with [`give_back`]). The hot loops stay in the calling kernel: a closure passed
/// into the thread-local would be compiled without the kernel's vector instructions.
fn take_scratch(len: usize) -> Vec<f64> {
    let mut buf = SCRATCH.with_borrow_mut(std::mem::take);
    if buf.len() < len {
        buf.resize(len, 0.0);
    }
    buf
}

/// Returns the scratch taken by [`take_scratch`] for the next kernel call on this thread.
fn give_back(buf: Vec<f64>) {
    SCRATCH.with_borrow_mut(|b| *b = buf);
}

/// Writes s·cos(Ωz_r + b) of rows r = 0..rows of `z` (row-major, d per row) into column k
/// of `psi` (column-major, column k at `k · ld`, rows 0..rows), k < D.
#[inline(always)]
fn features_kernel<V: Lanes>(
    f: &FeatureRows,
    scale: f64,
    z: &[f64],
    rows: usize,
    psi: &mut [f64],
    ld: usize,
) {
    let (d, w) = (f.dim, V::LANES);
    let mut scratch = take_scratch((d + f.padded) * w);
    {
        let (zl, rest) = scratch.split_at_mut(d * w);
        let cs = &mut rest[..f.padded * w];
        let mut lane = [0.0; 8];
        let mut r0 = 0;
        while r0 < rows {
            let k = (rows - r0).min(w);
            for (j, zj) in zl.chunks_exact_mut(w).enumerate() {
                for (l, v) in zj.iter_mut().enumerate() {
                    *v = z[(r0 + l.min(k - 1)) * d + j];
                }
            }
            f.cos_lanes::<V>(zl, cs);
            let s = V::splat(scale);
            for (c, v) in cs.chunks_exact(w).take(f.count).enumerate() {
                V::load(v).mul(s).store(&mut lane);
                psi[c * ld + r0..c * ld + r0 + k].copy_from_slice(&lane[..k]);
            }
            r0 += k;
        }
    }
    give_back(scratch);
}

crate::simd::lane_dispatch! {
    /// The scaled random features s·cos(Ωz + b) of `rows` standardised inputs `z`
    /// (row-major, d each) into the first D columns of `psi` (column-major with column
    /// stride `ld` ≥ rows), the same bits on every `isa`.
    pub fn features(f: &FeatureRows, scale: f64, z: &[f64], rows: usize, psi: &mut [f64], ld: usize) => features_kernel
}

/// A fitted RFF model laid out for batched prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictLayout {
    /// State dimension n.
    n: usize,
    /// n rounded up to a multiple of [`OUTPUT_CHUNK`].
    n_pad: usize,
    /// Input means and deviations (d).
    mean: Vec<f64>,
    std: Vec<f64>,
    /// The feature map.
    rows: FeatureRows,
    /// Per output chunk o: the intercepts (8).
    intercept: Vec<f64>,
    /// Per output chunk o and input j: the linear weights of the chunk's outputs, at
    /// `((o · d) + j) · 8` (zeros without linear columns).
    linear: Vec<f64>,
    /// Per output chunk o and padded feature k: s·W_{k, o·8+i}, at `((o · D') + k) · 8 + i`.
    weights: Vec<f64>,
}

impl PredictLayout {
    /// From the model's parts: `w(k, i)` is the weight of feature k for output i, `lin(j, i)`
    /// of input j (0 without linear columns), `b(i)` the intercept; `scale` = √(2/D).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        rows: FeatureRows,
        mean: &[f64],
        std: &[f64],
        n: usize,
        scale: f64,
        w: impl Fn(usize, usize) -> f64,
        lin: impl Fn(usize, usize) -> f64,
        b: impl Fn(usize) -> f64,
    ) -> Self {
        let d = rows.dim;
        let n_pad = n.div_ceil(OUTPUT_CHUNK) * OUTPUT_CHUNK;
        let chunks = n_pad / OUTPUT_CHUNK;
        let mut intercept = vec![0.0; n_pad];
        let mut linear = vec![0.0; chunks * d * OUTPUT_CHUNK];
        let mut weights = vec![0.0; chunks * rows.padded * OUTPUT_CHUNK];
        for (i, bi) in intercept.iter_mut().enumerate().take(n) {
            let (o, c) = (i / OUTPUT_CHUNK, i % OUTPUT_CHUNK);
            *bi = b(i);
            for j in 0..d {
                linear[(o * d + j) * OUTPUT_CHUNK + c] = lin(j, i);
            }
            for k in 0..rows.count {
                weights[(o * rows.padded + k) * OUTPUT_CHUNK + c] = scale * w(k, i);
            }
        }
        Self {
            n,
            n_pad,
            mean: mean.to_vec(),
            std: std.to_vec(),
            rows,
            intercept,
            linear,
            weights,
        }
    }
}

/// x̂' of every state: `x` holds B states of n, `u` B controls of m, `out` B predictions.
#[inline(always)]
fn predict_kernel<V: Lanes>(p: &PredictLayout, x: &[f64], u: &[f64], out: &mut [f64]) {
    let (n, d, w) = (p.n, p.rows.dim, V::LANES);
    let m = d - n;
    let states = x.len().checked_div(n).unwrap_or(0);
    let feature_w = p.rows.padded * OUTPUT_CHUNK;
    let mut scratch = take_scratch((d + p.rows.padded) * w);
    {
        let (zl, rest) = scratch.split_at_mut(d * w);
        let cs = &mut rest[..p.rows.padded * w];
        let mut lane = [0.0; 8];
        let mut s0 = 0;
        while s0 < states {
            let k = (states - s0).min(w);
            for (j, zj) in zl.chunks_exact_mut(w).enumerate() {
                for (l, v) in lane.iter_mut().enumerate().take(w) {
                    let s = s0 + l.min(k - 1);
                    *v = if j < n {
                        x[s * n + j]
                    } else {
                        u[s * m + j - n]
                    };
                }
                V::load(&lane)
                    .sub(V::splat(p.mean[j]))
                    .div(V::splat(p.std[j]))
                    .store(zj);
            }
            p.rows.cos_lanes::<V>(zl, cs);
            let blocks = p.linear.chunks_exact(d * OUTPUT_CHUNK);
            let feats = p.weights.chunks_exact(feature_w);
            let intercepts = p.intercept.as_chunks::<OUTPUT_CHUNK>().0;
            for (o, ((lin, wf), b)) in blocks.zip(feats).zip(intercepts).enumerate() {
                let mut acc = b.map(V::splat);
                for (zj, wj) in zl.chunks_exact(w).zip(lin.as_chunks::<OUTPUT_CHUNK>().0) {
                    let zj = V::load(zj);
                    for i in 0..OUTPUT_CHUNK {
                        acc[i] = V::splat(wj[i]).mul_add(zj, acc[i]);
                    }
                }
                for (c, wk) in cs.chunks_exact(w).zip(wf.as_chunks::<OUTPUT_CHUNK>().0) {
                    let c = V::load(c);
                    for i in 0..OUTPUT_CHUNK {
                        acc[i] = V::splat(wk[i]).mul_add(c, acc[i]);
                    }
                }
                let first = o * OUTPUT_CHUNK;
                for (i, a) in acc.iter().enumerate().take(n.saturating_sub(first)) {
                    a.store(&mut lane);
                    for (l, v) in lane.iter().enumerate().take(k) {
                        let at = (s0 + l) * n + first + i;
                        out[at] = x[at] + v;
                    }
                }
            }
            s0 += k;
        }
    }
    give_back(scratch);
}

crate::simd::lane_dispatch! {
    /// x̂' = x + Wᵀψ([x, u]) for B states stored back to back (`x`, `out`: B·n; `u`: B·m),
    /// with the same bits for a state whatever the batch and `isa`.
    pub fn predict(p: &PredictLayout, x: &[f64], u: &[f64], out: &mut [f64]) => predict_kernel
}

#[cfg(test)]
mod tests {
    use super::super::RandomFeatures;
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn block_features_match_the_plain_feature_map_on_every_isa() {
        // D = 41: padded to 11 chunks of four, so the last one runs alone in the kernel.
        let map = RandomFeatures::draw(3, 41, 0.8, 4);
        let rows = map.lane_rows();
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let n = 11; // not a multiple of any lane count
        let z: Vec<f64> = (0..3 * n).map(|_| rng.random_range(-2.0..2.0)).collect();
        for isa in crate::simd::Isa::supported() {
            let mut psi = vec![f64::NAN; n * 41];
            features(isa, &rows, map.scale(), &z, n, &mut psi, n);
            for r in 0..n {
                let mut want = vec![0.0; 41];
                map.map(&z[3 * r..3 * r + 3], &mut want);
                for (k, w) in want.iter().enumerate() {
                    let got = psi[k * n + r];
                    assert!(
                        (got - w).abs() <= 1e-14,
                        "{isa:?} row {r} feature {k}: {got} vs {w}"
                    );
                }
            }
        }
    }
}

//! Random Fourier feature (RFF) regression of the delta model (Eq. 5), the nonlinear learner
//! of the helicopter experiment (§3.1, Fig. 3; Rahimi & Recht 2007, the paper's ref. \[23\]).
//!
//! The inputs z = [x, u] are standardised with statistics fixed from the first batch, then
//! mapped by φ(z) = √(2/D)·cos(Ωz + b) with Ω (D × d) of i.i.d. N(0, σ⁻²) entries and b of
//! i.i.d. U[0, 2π), so that φ(a)·φ(b) ≈ exp(−‖a − b‖² / 2σ²), the RBF kernel. Ridge regression
//! on ψ(z) = [φ(z); z; 1] (or [φ(z); 1]) then approximates kernel ridge regression with a
//! linear part: Δ = x_{t+1} − x_t ≈ Wᵀψ(z). As for [`super::ridge`], the sufficient statistics
//! G = ΨᵀΨ (lower triangle only) and C = ΨᵀΔ are accumulated in row blocks, so adding rows
//! is cheap and a refit is one Cholesky solve of (G + λ·diag(1, …, 1, 0)) W = C.

mod block;

use std::f64::consts::TAU;

use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::prelude::*;
use faer::{Accum, Mat, MatRef};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::features::clear_avx_upper;
use super::normal::NormalEquations;
use super::{check_pairs, Fit, FitError, Learned, Learner, Standardizer};
use crate::check::{self, Invalid};
use crate::data::PairSet;
use crate::simd::lanes::Lanes;

/// Rows per block when accumulating G and C (docs/method.md, "Numerics: incremental normal equations": ≥ 64 rows keeps the products
/// near peak; 256 rows of D = 1000 features is a 2 MB buffer, about the L2 size).
/// Rows are accumulated in full blocks only, whatever the sizes of the `add` calls: the rows
/// of a partial last block wait in the fit and enter a copy of the statistics at `solve`.
pub const BLOCK_ROWS: usize = 256;

/// At most this many rows of the first batch enter the median-distance bandwidth heuristic,
/// so its O(k²·d) cost does not grow with the data.
pub const BANDWIDTH_SAMPLE: usize = 1000;

/// Largest accepted `features`: G alone takes 8·D² bytes (3.2 GB at this bound).
pub const MAX_FEATURES: usize = 20_000;

/// Random-Fourier-feature learner parameters.
///
#[doc = include_str!("../../keys/learner.rff.md")]
///
/// Why these defaults:
/// - `features = 1000`: the helicopter has d = 21 + 4 = 25 inputs; D = 1000 keeps the
///   kernel approximation error near 1/√D ≈ 0.03, a fit of 5000 rows well under a second and
///   a prediction in microseconds. Accuracy improves slowly (∝ 1/√D) beyond it.
/// - `bandwidth = 1.0`: the median heuristic itself, a standard choice that makes typical
///   kernel values neither ≈ 0 nor ≈ 1 whatever the input dimension.
/// - `alpha` per row: the RFF columns are bounded (|φ_k| ≤ √(2/D)) and ‖W‖² approximates the
///   RKHS norm independently of D, so λ = α·N gives the same trade-off for any D and N (DaD
///   multiplies N) and keeps κ(G + λI) ≲ 1/α whatever N. 1e-6 was the most robust value on
///   synthetic checks (held-out MSE at σ = 1× median, D = 1000; 3-d sine map with N = 300 or
///   2000 and a 25-d smooth map with N = 500 or 3000): 1e-4 over-smoothed the sine map 4×,
///   and 1e-8 or 0 lost up to 2× on the noisier sets. Unlike [`super::ridge::Ridge`]'s α,
///   this one is per row, not absolute.
/// - `include_linear = true`: near a trim point (hover) the dynamics are mostly affine, which
///   an RBF expansion represents only with many features, and RBF features decay to zero away
///   from the data, so a purely kernel model reverts to Δ = const (∂x̂'/∂x = I) there. The
///   linear columns make it extrapolate like the ridge model instead and cost only d columns;
///   with them the RFF model contains the ridge model.
///
/// Randomness: Ω and b come from `ChaCha8Rng::seed_from_u64(seed)` (the `seed` of
/// [`Learner::start`]); the bandwidth subsample from the same seed on stream 1.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Rff {
    /// Number of random features D.
    pub features: usize,
    /// Multiplier of the median pairwise distance giving σ.
    pub bandwidth: f64,
    /// Ridge penalty per row α (λ = α·N).
    pub alpha: f64,
    /// Also regress on the standardised inputs z.
    pub include_linear: bool,
}

crate::kind::keys!(Rff, "../../keys/learner.rff.md");

impl Default for Rff {
    fn default() -> Self {
        Self {
            features: 1000,
            bandwidth: 1.0,
            alpha: 1e-6,
            include_linear: true,
        }
    }
}

impl Rff {
    /// Checks ranges.
    ///
    /// # Errors
    /// `(key, reason)` for the first invalid parameter.
    pub fn validate(&self) -> Result<(), Invalid> {
        check::in_range("features", self.features as f64, 1.0, MAX_FEATURES as f64)?;
        check::positive("bandwidth", self.bandwidth)?;
        check::non_negative("alpha", self.alpha)
    }

    /// The fit of `first`, concretely typed (see [`Learner::start`]).
    fn start_fit(&self, first: &PairSet, seed: u64) -> Result<RffFit, FitError> {
        crate::profile::STARTS.add(first.len().min(BANDWIDTH_SAMPLE));
        check_pairs(first)?;
        let scaler = Standardizer::from_pairs(first).finite()?;
        let sigma = self.bandwidth * median_distance(first, &scaler, seed);
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(FitError::NonFinite("rff bandwidth"));
        }
        let d = first.input_dim();
        let features = RandomFeatures::draw(d, self.features, sigma, seed);
        let features_lanes = features.lane_rows();
        let p = self.features + if self.include_linear { d } else { 0 } + 1;
        let mut fit = RffFit {
            alpha: self.alpha,
            include_linear: self.include_linear,
            scaler,
            features,
            n_x: first.n_x,
            n_u: first.n_u,
            stats: NormalEquations::zeros(p, first.n_x),
            lanes: features_lanes,
            pending_z: Vec::new(),
            pending_y: Vec::new(),
        };
        fit.add(first);
        Ok(fit)
    }
}

impl Learner for Rff {
    fn name(&self) -> &'static str {
        "rff"
    }
    fn start(&self, first: &PairSet, seed: u64) -> Result<Box<dyn Fit>, FitError> {
        Ok(Box::new(self.start_fit(first, seed)?))
    }
}

/// The median Euclidean distance between distinct rows of the standardised inputs, over a
/// subsample of at most [`BANDWIDTH_SAMPLE`] rows drawn with `seed` (stream 1, so the
/// features, drawn from stream 0, do not depend on the data size). Falls back to √(2d), the
/// expected distance of two independent standardised points, when fewer than two rows or
/// only identical rows are given.
fn median_distance(pairs: &PairSet, scaler: &Standardizer, seed: u64) -> f64 {
    let d = pairs.input_dim();
    let n = pairs.len();
    let rows: Vec<usize> = if n <= BANDWIDTH_SAMPLE {
        (0..n).collect()
    } else {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(1);
        rand::seq::index::sample(&mut rng, n, BANDWIDTH_SAMPLE).into_vec()
    };
    let k = rows.len();
    let mut z = vec![0.0; k * d];
    for (r, &i) in rows.iter().enumerate() {
        scaler.apply(pairs.input(i), &mut z[r * d..(r + 1) * d]);
    }
    // Column-major (input j of row r at j · k + r), so rows b, b + 1, … fill lanes.
    let mut zt = vec![0.0; k * d];
    for r in 0..k {
        for j in 0..d {
            zt[j * k + r] = z[r * d + j];
        }
    }
    let mut sq = Vec::with_capacity(k * k.saturating_sub(1) / 2);
    squared_distances(crate::simd::isa(), &zt, k, d, &mut sq);
    let fallback = (2.0 * d as f64).sqrt();
    if sq.is_empty() {
        return fallback;
    }
    let mid = sq.len() / 2;
    let (_, med, _) = sq.select_nth_unstable_by(mid, f64::total_cmp);
    let med = med.sqrt();
    if med > 1e-12 {
        med
    } else {
        fallback
    }
}

/// ‖z_a − z_b‖² of every pair a < b of the k rows of `zt` (column-major, d columns), in
/// the order (0, 1), (0, 2), …, (1, 2), …, appended to `out`: rows b, b + 1, … on lanes (four
/// vectors of them at a time while they last), each lane summing its d squared differences
/// in column order, as the scalar loop does.
#[inline(always)]
fn squared_distances_kernel<V: Lanes>(zt: &[f64], k: usize, d: usize, out: &mut Vec<f64>) {
    /// Lane groups summed together: independent add chains hide the adds' latency.
    const GROUPS: usize = 4;
    let w = V::LANES;
    let mut lane = [0.0; 8];
    for a in 0..k {
        let mut b = a + 1;
        while k - b >= GROUPS * w {
            let mut acc = [V::splat(0.0); GROUPS];
            for col in zt.chunks_exact(k).take(d) {
                let za = V::splat(col[a]);
                for (g, x) in acc.iter_mut().enumerate() {
                    let diff = za.sub(V::load(&col[b + g * w..]));
                    *x = x.add(diff.mul(diff));
                }
            }
            for x in acc {
                x.store(&mut lane);
                out.extend_from_slice(&lane[..w]);
            }
            b += GROUPS * w;
        }
        while b < k {
            let count = (k - b).min(w);
            let mut acc = V::splat(0.0);
            for j in 0..d {
                let col = &zt[j * k..(j + 1) * k];
                let zb = if count == w {
                    V::load(&col[b..b + w])
                } else {
                    lane[..count].copy_from_slice(&col[b..b + count]);
                    V::load(&lane)
                };
                let diff = V::splat(col[a]).sub(zb);
                acc = acc.add(diff.mul(diff));
            }
            acc.store(&mut lane);
            out.extend_from_slice(&lane[..count]);
            b += count;
        }
    }
}

crate::simd::lane_dispatch! {
    /// [`squared_distances_kernel`] on `isa`'s lanes (the same bits on every `isa`).
    fn squared_distances(zt: &[f64], k: usize, d: usize, out: &mut Vec<f64>) => squared_distances_kernel
}

/// The random feature map φ(z) = √(2/D)·cos(Ωz + b) on standardised inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomFeatures {
    /// Frequencies Ω, D × d (row k is ω_k), entries N(0, σ⁻²). Column j is contiguous, which
    /// the single-state evaluation streams through.
    omega: Mat<f64>,
    /// Phases b (D), U[0, 2π).
    phase: Vec<f64>,
    /// RBF length scale σ, in standardised units.
    sigma: f64,
}

impl RandomFeatures {
    /// Draws D = `count` features for d = `dim` inputs from `ChaCha8Rng::seed_from_u64(seed)`:
    /// standard normals row by row of Ω (then divided by σ), then the D phases. The same seed
    /// gives the same directions for any σ.
    pub fn draw(dim: usize, count: usize, sigma: f64, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut omega = Mat::<f64>::zeros(count, dim);
        for k in 0..count {
            for j in 0..dim {
                let g: f64 = rng.sample(StandardNormal);
                omega[(k, j)] = g / sigma;
            }
        }
        let phase = (0..count).map(|_| rng.random_range(0.0..TAU)).collect();
        Self {
            omega,
            phase,
            sigma,
        }
    }
    /// Number of features D.
    pub fn count(&self) -> usize {
        self.omega.nrows()
    }
    /// Input dimension d.
    pub fn dim(&self) -> usize {
        self.omega.ncols()
    }
    /// The RBF length scale σ (standardised units).
    pub fn sigma(&self) -> f64 {
        self.sigma
    }
    /// The frequencies Ω (D × d), in standardised units (already divided by σ).
    pub fn omega(&self) -> MatRef<'_, f64> {
        self.omega.as_ref()
    }
    /// The phases b (D).
    pub fn phase(&self) -> &[f64] {
        &self.phase
    }
    /// Rebuilds a feature map from saved parts; `None` when the shapes disagree
    /// (`phase.len() != omega.nrows()`).
    pub fn from_parts(omega: Mat<f64>, phase: Vec<f64>, sigma: f64) -> Option<Self> {
        (phase.len() == omega.nrows()).then_some(Self {
            omega,
            phase,
            sigma,
        })
    }
    /// √(2/D), the scale of every feature.
    fn scale(&self) -> f64 {
        (2.0 / self.count().max(1) as f64).sqrt()
    }
    /// Writes φ(z) (D) into `out` for one standardised input `z` (d), without allocating.
    ///
    /// # Panics
    /// When `z.len() != d` or `out.len() != D`.
    pub fn map(&self, z: &[f64], out: &mut [f64]) {
        self.pre_activation(z, out);
        let s = self.scale();
        out.iter_mut().for_each(|v| *v = s * v.cos());
    }
    /// Ωz + b into `out`, column by column of Ω (contiguous axpys that vectorise).
    fn pre_activation(&self, z: &[f64], out: &mut [f64]) {
        assert_eq!(z.len(), self.dim(), "rff input has the wrong length");
        assert_eq!(out.len(), self.count(), "rff output has the wrong length");
        out.copy_from_slice(&self.phase);
        for (j, zj) in z.iter().enumerate() {
            for (o, w) in out.iter_mut().zip(self.omega.col_as_slice(j)) {
                *o += zj * w;
            }
        }
    }
    /// Ω and b laid out for the lane kernels.
    fn lane_rows(&self) -> block::FeatureRows {
        block::FeatureRows::new(self.dim(), &self.phase, |k, j| self.omega[(k, j)])
    }
}

thread_local! {
    /// This thread's Ψ buffer of [`RffFit::accumulate`] (rows × p, reused from call to call).
    static PSI: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Accumulated G = ΨᵀΨ (p × p, lower triangle only) and C = ΨᵀΔ (p × n) with
/// ψ = [φ(z); z; 1] or [φ(z); 1], p = D (+ d) + 1. `add` panics on pairs of other
/// dimensions than the first batch (a programming error, not a data error).
#[derive(Debug, Clone)]
pub struct RffFit {
    alpha: f64,
    include_linear: bool,
    scaler: Standardizer,
    features: RandomFeatures,
    n_x: usize,
    n_u: usize,
    /// G (its lower triangle) and C of the rows in full blocks; every row added is counted.
    stats: NormalEquations,
    /// The feature map laid out for the lane kernels.
    lanes: block::FeatureRows,
    /// Standardised inputs (row-major, d each) and targets (n each) of the rows not yet in
    /// `stats`: fewer than [`BLOCK_ROWS`].
    pending_z: Vec<f64>,
    pending_y: Vec<f64>,
}

impl RffFit {
    /// Feature width p.
    fn width(&self) -> usize {
        let linear = if self.include_linear {
            self.n_x + self.n_u
        } else {
            0
        };
        self.features.count() + linear + 1
    }
    /// The RBF length scale σ fixed at the start (standardised units).
    pub fn sigma(&self) -> f64 {
        self.features.sigma
    }
}

impl RffFit {
    /// Adds the rows of `z` (row-major, d each; at most [`BLOCK_ROWS`]) and `y` (n each) to
    /// G and C of `stats` (not to its row count): Ψ by the lane kernels, then the lower
    /// triangle of ΨᵀΨ and ΨᵀY by faer products.
    fn accumulate(
        &self,
        z: &[f64],
        y: &[f64],
        stats: &mut NormalEquations,
        counter: &crate::profile::Counter,
    ) {
        let (d, n) = (self.n_x + self.n_u, self.n_x);
        let rows = z.len() / d.max(1);
        if rows == 0 {
            return;
        }
        let nf = self.features.count();
        let p = self.width();
        // Ψ column-major (column k at k · rows): features, linear columns, the constant.
        // Every entry is written below, so this thread's buffer from the last call serves
        // without being cleared (a fresh 1 MB zeroed buffer per block cost memset and page
        // faults).
        let mut buf = PSI.with_borrow_mut(std::mem::take);
        buf.resize(rows * p, 0.0);
        let scale = self.features.scale();
        block::features(
            crate::simd::isa(),
            &self.lanes,
            scale,
            z,
            rows,
            &mut buf,
            rows,
        );
        if self.include_linear {
            for c in 0..d {
                for r in 0..rows {
                    buf[(nf + c) * rows + r] = z[r * d + c];
                }
            }
        }
        buf[(p - 1) * rows..].fill(1.0);
        let psi = MatRef::from_column_major_slice(&buf, rows, p);
        let ym = MatRef::from_row_major_slice(y, rows, n);
        // Flops done: the lower triangle (diagonal included), then the cross product.
        let (gram_flops, cross_flops) = ((rows * p * (p + 1)) as u64, (2 * rows * p * n) as u64);
        counter.time(gram_flops, || {
            triangular::matmul(
                &mut stats.gram,
                BlockStructure::TriangularLower,
                Accum::Add,
                psi.transpose(),
                BlockStructure::Rectangular,
                psi,
                BlockStructure::Rectangular,
                1.0,
                Par::Seq,
            );
        });
        crate::profile::CROSS.time(cross_flops, || {
            matmul(
                &mut stats.cross,
                Accum::Add,
                psi.transpose(),
                ym,
                1.0,
                Par::Seq,
            );
        });
        // The products leave the AVX state dirty; libm calls would crawl (NUMERICS §4.1).
        clear_avx_upper();
        PSI.with_borrow_mut(|b| *b = buf);
    }

    /// G (its lower triangle; the strict upper one zero) and C of every row added so far,
    /// the pending ones included. Copies only the triangle the solve reads (faer's `clone`
    /// goes entry by entry).
    fn statistics(&self) -> NormalEquations {
        let p = self.stats.gram.nrows();
        let mut gram = Mat::zeros(p, p);
        gram.copy_from_triangular_lower(&self.stats.gram);
        let mut stats = NormalEquations {
            gram,
            cross: self.stats.cross.clone(),
            rows: self.stats.rows,
        };
        self.accumulate(
            &self.pending_z,
            &self.pending_y,
            &mut stats,
            &crate::profile::GRAM_TAIL,
        );
        stats
    }
}

impl Fit for RffFit {
    fn add(&mut self, pairs: &PairSet) {
        crate::profile::FIT_ROWS.add(pairs.len());
        assert!(
            pairs.n_x == self.n_x && pairs.n_u == self.n_u,
            "rff fit started with (n, m) = ({}, {}) got pairs of ({}, {})",
            self.n_x,
            self.n_u,
            pairs.n_x,
            pairs.n_u
        );
        let d = pairs.input_dim();
        let mut zr = vec![0.0; d];
        for r in 0..pairs.len() {
            self.scaler.apply(pairs.input(r), &mut zr);
            self.pending_z.extend_from_slice(&zr);
            self.pending_y.extend_from_slice(pairs.target(r));
            if self.pending_z.len() == BLOCK_ROWS * d {
                let (z, y) = (
                    std::mem::take(&mut self.pending_z),
                    std::mem::take(&mut self.pending_y),
                );
                let mut stats = std::mem::replace(&mut self.stats, NormalEquations::zeros(0, 0));
                self.accumulate(&z, &y, &mut stats, &crate::profile::GRAM);
                self.stats = stats;
                (self.pending_z, self.pending_y) = (z, y);
                self.pending_z.clear();
                self.pending_y.clear();
            }
        }
        self.stats.rows += pairs.len();
    }

    fn solve(&self) -> Result<Learned, FitError> {
        if self.stats.rows == 0 {
            return Err(FitError::Empty);
        }
        let lambda = self.alpha * self.stats.rows as f64;
        let penalty = vec![lambda; self.width()];
        let weights = self
            .statistics()
            .solve(&penalty, &|| self.statistics().gram);
        // The factorisation's products may leave the AVX state dirty for the caller.
        clear_avx_upper();
        Ok(Learned::Rff(RffModel::new(
            self.features.clone(),
            self.scaler.clone(),
            weights?,
            self.include_linear,
            self.n_x,
            self.n_u,
        )))
    }

    fn rows(&self) -> usize {
        self.stats.rows
    }
}

mod model;
pub use model::RffModel;

#[cfg(test)]
mod tests;

#[cfg(test)]
mod distance_tests {
    use super::*;

    #[test]
    fn pair_distances_on_lanes_have_the_bits_of_the_scalar_loop_on_every_isa() {
        // 37 rows: full lane groups and partial ones on 4 and 8 lanes.
        let (k, d) = (37, 5);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let z: Vec<f64> = (0..k * d).map(|_| rng.random_range(-3.0..3.0)).collect();
        let mut want = Vec::new();
        for a in 0..k {
            for b in a + 1..k {
                let (za, zb) = (&z[a * d..(a + 1) * d], &z[b * d..(b + 1) * d]);
                want.push(
                    za.iter()
                        .zip(zb)
                        .map(|(p, q)| (p - q) * (p - q))
                        .sum::<f64>(),
                );
            }
        }
        let mut zt = vec![0.0; k * d];
        for r in 0..k {
            for j in 0..d {
                zt[j * k + r] = z[r * d + j];
            }
        }
        for isa in crate::simd::Isa::supported() {
            let mut got = Vec::new();
            squared_distances(isa, &zt, k, d, &mut got);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want), "{isa:?}");
        }
    }
}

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

use std::cell::RefCell;
use std::f64::consts::TAU;

use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::prelude::*;
use faer::{Accum, Col, ColRef, Mat, MatMut, MatRef};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::features::clear_avx_upper;
use super::ridge::solve_ridge;
use super::{check_pairs, Fit, FitError, Learner, Model, Standardizer};
use crate::config::check::{self, Invalid};
use crate::data::PairSet;

/// Rows per block when accumulating G and C (NUMERICS.md §6: ≥ 64 rows keeps the products
/// near peak; 256 rows of D = 1000 features is a 2 MB buffer, about the L2 size).
pub const BLOCK_ROWS: usize = 256;

/// At most this many rows of the first batch enter the median-distance bandwidth heuristic,
/// so its O(k²·d) cost does not grow with the data.
pub const BANDWIDTH_SAMPLE: usize = 1000;

/// Largest accepted `features`: G alone takes 8·D² bytes (3.2 GB at this bound).
pub const MAX_FEATURES: usize = 20_000;

/// Random-Fourier-feature learner parameters.
///
/// | name | default (the paper gives none) | meaning | valid range |
/// |---|---|---|---|
/// | `features` | 1000 | number D of random features | 1 ..= 20000 |
/// | `bandwidth` | 1.0 | RBF length scale σ as a multiple of the median pairwise distance of the standardised first-batch inputs | > 0 |
/// | `alpha` | 1e-6 | ridge penalty per training row: λ = α·N, i.e. minimises (1/N)Σ‖Δ − Wᵀψ‖² + α‖W‖² (intercept unpenalised) | ≥ 0 |
/// | `include_linear` | true | regress on [φ(z); z; 1] rather than [φ(z); 1] | bool |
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
        check_pairs(first)?;
        let scaler = Standardizer::from_pairs(first);
        let sigma = self.bandwidth * median_distance(first, &scaler, seed);
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(FitError::NonFinite("rff bandwidth"));
        }
        let d = first.input_dim();
        let features = RandomFeatures::draw(d, self.features, sigma, seed);
        let p = self.features + if self.include_linear { d } else { 0 } + 1;
        let mut fit = RffFit {
            alpha: self.alpha,
            include_linear: self.include_linear,
            scaler,
            features,
            n_x: first.n_x,
            n_u: first.n_u,
            gram: Mat::zeros(p, p),
            cross: Mat::zeros(p, first.n_x),
            rows: 0,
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
    let mut sq = Vec::with_capacity(k * k.saturating_sub(1) / 2);
    for a in 0..k {
        let za = &z[a * d..(a + 1) * d];
        for b in a + 1..k {
            let zb = &z[b * d..(b + 1) * d];
            sq.push(
                za.iter()
                    .zip(zb)
                    .map(|(p, q)| (p - q) * (p - q))
                    .sum::<f64>(),
            );
        }
    }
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
    /// φ of every row of `z` (r × d) into `dst` (r × D) by one faer product, then `cos`.
    fn map_block(&self, z: MatRef<'_, f64>, mut dst: MatMut<'_, f64>) {
        matmul(
            dst.rb_mut(),
            Accum::Replace,
            z,
            self.omega.transpose(),
            1.0,
            Par::Seq,
        );
        // The product leaves the AVX state dirty; cos would run ~28× slower (NUMERICS §4.1).
        clear_avx_upper();
        let s = self.scale();
        for (k, bk) in self.phase.iter().enumerate() {
            dst.rb_mut()
                .col_mut(k)
                .iter_mut()
                .for_each(|v| *v = s * (*v + bk).cos());
        }
    }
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
    gram: Mat<f64>,
    cross: Mat<f64>,
    rows: usize,
}

impl RffFit {
    /// Feature width p.
    fn width(&self) -> usize {
        self.gram.nrows()
    }
    /// The RBF length scale σ fixed at the start (standardised units).
    pub fn sigma(&self) -> f64 {
        self.features.sigma
    }
}

impl Fit for RffFit {
    fn add(&mut self, pairs: &PairSet) {
        assert!(
            pairs.n_x == self.n_x && pairs.n_u == self.n_u,
            "rff fit started with (n, m) = ({}, {}) got pairs of ({}, {})",
            self.n_x,
            self.n_u,
            pairs.n_x,
            pairs.n_u
        );
        let d = pairs.input_dim();
        let nf = self.features.count();
        let p = self.width();
        let block = BLOCK_ROWS.min(pairs.len().max(1));
        let mut z = Mat::<f64>::zeros(block, d);
        let mut psi = Mat::<f64>::zeros(block, p);
        psi.col_mut(p - 1).fill(1.0);
        let mut y = Mat::<f64>::zeros(block, self.n_x);
        let mut zr = vec![0.0; d];
        let mut start = 0;
        while start < pairs.len() {
            let rows = (pairs.len() - start).min(block);
            for r in 0..rows {
                self.scaler.apply(pairs.input(start + r), &mut zr);
                for (c, v) in zr.iter().enumerate() {
                    z[(r, c)] = *v;
                }
                for (c, v) in pairs.target(start + r).iter().enumerate() {
                    y[(r, c)] = *v;
                }
            }
            let zb = z.as_ref().subrows(0, rows);
            self.features
                .map_block(zb, psi.as_mut().submatrix_mut(0, 0, rows, nf));
            if self.include_linear {
                psi.as_mut().submatrix_mut(0, nf, rows, d).copy_from(zb);
            }
            let pb = psi.as_ref().subrows(0, rows);
            triangular::matmul(
                &mut self.gram,
                BlockStructure::TriangularLower,
                Accum::Add,
                pb.transpose(),
                BlockStructure::Rectangular,
                pb,
                BlockStructure::Rectangular,
                1.0,
                Par::Seq,
            );
            matmul(
                &mut self.cross,
                Accum::Add,
                pb.transpose(),
                y.as_ref().subrows(0, rows),
                1.0,
                Par::Seq,
            );
            clear_avx_upper();
            start += rows;
        }
        self.rows += pairs.len();
    }

    fn solve(&self) -> Result<Box<dyn Model>, FitError> {
        if self.rows == 0 {
            return Err(FitError::Empty);
        }
        let lambda = self.alpha * self.rows as f64;
        let weights = solve_ridge(&self.gram, &self.cross, lambda, true);
        // The factorisation's products may leave the AVX state dirty for the caller.
        clear_avx_upper();
        Ok(Box::new(RffModel {
            features: self.features.clone(),
            scaler: self.scaler.clone(),
            weights: weights?,
            include_linear: self.include_linear,
            n_x: self.n_x,
            n_u: self.n_u,
        }))
    }

    fn rows(&self) -> usize {
        self.rows
    }

    fn boxed_clone(&self) -> Box<dyn Fit> {
        Box::new(self.clone())
    }
}

thread_local! {
    /// Per-thread work space of [`RffModel::predict`] (D + d numbers), so roll-outs allocate
    /// only their outputs.
    static SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// A fitted RFF delta model: x̂' = x + Wᵀ[φ(z̃); z̃; 1] with z̃ = (z − μ)/s standardised.
#[derive(Debug, Clone)]
pub struct RffModel {
    features: RandomFeatures,
    scaler: Standardizer,
    /// p × n, column i contiguous: D feature weights, then d linear weights (if any), then
    /// the intercept.
    weights: Mat<f64>,
    include_linear: bool,
    n_x: usize,
    n_u: usize,
}

impl RffModel {
    /// Weights W (p × n): rows 0..D for φ, then d rows for z̃ when linear terms are on, and
    /// the intercept last.
    pub fn weights(&self) -> MatRef<'_, f64> {
        self.weights.as_ref()
    }
    /// The feature map.
    pub fn features(&self) -> &RandomFeatures {
        &self.features
    }
    /// The input standardisation.
    pub fn scaler(&self) -> &Standardizer {
        &self.scaler
    }
    /// True when the model has the linear columns z̃.
    pub fn include_linear(&self) -> bool {
        self.include_linear
    }
    /// Rebuilds a model from saved parts; `None` when the shapes disagree (scaler of
    /// length n + m, features of input dimension n + m, weights of D (+ n + m) + 1 rows and
    /// n columns).
    pub fn from_parts(
        features: RandomFeatures,
        scaler: Standardizer,
        weights: Mat<f64>,
        include_linear: bool,
        n_x: usize,
        n_u: usize,
    ) -> Option<Self> {
        let d = n_x + n_u;
        let p = features.count() + if include_linear { d } else { 0 } + 1;
        let ok = scaler.mean.len() == d
            && scaler.std.len() == d
            && features.dim() == d
            && weights.nrows() == p
            && weights.ncols() == n_x;
        ok.then_some(Self {
            features,
            scaler,
            weights,
            include_linear,
            n_x,
            n_u,
        })
    }
    /// z̃ = ([x, u] − μ)/s into `out` (d).
    fn standardize(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, out: &mut [f64]) {
        assert!(
            x.nrows() == self.n_x && u.nrows() == self.n_u,
            "rff model of (n, m) = ({}, {}) called with ({}, {})",
            self.n_x,
            self.n_u,
            x.nrows(),
            u.nrows()
        );
        let raw = x.iter().chain(u.iter());
        for (((o, v), m), s) in out
            .iter_mut()
            .zip(raw)
            .zip(&self.scaler.mean)
            .zip(&self.scaler.std)
        {
            *o = (v - m) / s;
        }
    }
}

/// Σ aᵢbᵢ with eight independent partial sums (so the loop vectorises without reordering
/// a single sum).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    acc.iter().sum::<f64>() + tail
}

impl Model for RffModel {
    fn state_dim(&self) -> usize {
        self.n_x
    }
    fn control_dim(&self) -> usize {
        self.n_u
    }
    fn predict(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64> {
        // A faer product run by the caller may have left the AVX state dirty (NUMERICS §4.1).
        clear_avx_upper();
        let nf = self.features.count();
        let d = self.n_x + self.n_u;
        let p = self.weights.nrows();
        SCRATCH.with(|cell| {
            let mut buf = cell.borrow_mut();
            if buf.len() < nf + d {
                buf.resize(nf + d, 0.0);
            }
            let (phi, rest) = buf.split_at_mut(nf);
            let z = &mut rest[..d];
            self.standardize(x, u, z);
            self.features.map(z, phi);
            Col::from_fn(self.n_x, |i| {
                let w = self.weights.col_as_slice(i);
                let mut acc = x[i] + w[p - 1] + dot(&w[..nf], phi);
                if self.include_linear {
                    acc += dot(&w[nf..nf + d], z);
                }
                acc
            })
        })
    }

    /// ∂Δ/∂z̃ = Wφᵀ·diag(−√(2/D)·sin(Ωz̃ + b))·Ω (+ W_zᵀ), then ÷ s_j for raw units, + I on x.
    fn jacobians(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
        clear_avx_upper();
        let (n, m) = (self.n_x, self.n_u);
        let d = n + m;
        let nf = self.features.count();
        let mut z = vec![0.0; d];
        self.standardize(x, u, &mut z);
        let mut g = vec![0.0; nf];
        self.features.pre_activation(&z, &mut g);
        let s = self.features.scale();
        g.iter_mut().for_each(|v| *v = -s * v.sin());
        // Wφ scaled row k by g_k (D × n), then (D × n)ᵀ · Ω (D × d) = n × d.
        let mut gw = Mat::<f64>::zeros(nf, n);
        for i in 0..n {
            let w = &self.weights.col_as_slice(i)[..nf];
            for ((o, wk), gk) in gw.col_as_slice_mut(i).iter_mut().zip(w).zip(&g) {
                *o = wk * gk;
            }
        }
        let mut jz = Mat::<f64>::zeros(n, d);
        matmul(
            &mut jz,
            Accum::Replace,
            gw.transpose(),
            &self.features.omega,
            1.0,
            Par::Seq,
        );
        clear_avx_upper();
        let lin = |i: usize, j: usize| {
            if self.include_linear {
                self.weights[(nf + j, i)]
            } else {
                0.0
            }
        };
        let raw = |i: usize, j: usize| (jz[(i, j)] + lin(i, j)) / self.scaler.std[j];
        let a = Mat::from_fn(n, n, |i, j| raw(i, j) + if i == j { 1.0 } else { 0.0 });
        let b = Mat::from_fn(n, m, |i, j| raw(i, n + j));
        (a, b)
    }
    fn as_any(&self) -> Option<&dyn std::any::Any> {
        Some(self)
    }
    /// Every parameter: features (Ω, b, σ), standardisation, weights, layout.
    fn bit_identical(&self, other: &dyn Model) -> bool {
        let Some(o) = other.as_any().and_then(|a| a.downcast_ref::<RffModel>()) else {
            return false;
        };
        let (f, g) = (&self.features, &o.features);
        (self.n_x, self.n_u, self.include_linear) == (o.n_x, o.n_u, o.include_linear)
            && f.sigma.to_bits() == g.sigma.to_bits()
            && super::same_bits(&f.phase, &g.phase)
            && super::same_mat_bits(f.omega.as_ref(), g.omega.as_ref())
            && self.scaler.bit_identical(&o.scaler)
            && super::same_mat_bits(self.weights.as_ref(), o.weights.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::ridge::Ridge;

    const _: () = {
        const fn send_sync<T: Send + Sync>() {}
        send_sync::<Rff>();
        send_sync::<RffFit>();
        send_sync::<RffModel>();
    };

    /// x ∈ U[−3, 3]², u ∈ U[−1, 1], Δ = [sin(x₀ + u), cos(x₀)·sin(x₁)] + noise.
    fn sine_pairs(n: usize, noise: f64, seed: u64) -> PairSet {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut p = PairSet::new(2, 1);
        for _ in 0..n {
            let x = Col::from_fn(2, |_| rng.random_range(-3.0..3.0f64));
            let u = Col::from_fn(1, |_| rng.random_range(-1.0..1.0f64));
            let delta = [(x[0] + u[0]).sin(), x[0].cos() * x[1].sin()];
            let next = Col::from_fn(2, |i| x[i] + delta[i] + noise * rng.random_range(-1.0..1.0));
            p.push(&x, &u, &next);
        }
        p
    }

    fn held_out_mse(model: &dyn Model, test: &PairSet) -> f64 {
        let mut se = 0.0;
        for r in 0..test.len() {
            let z = test.input(r);
            let x = Col::from_fn(2, |i| z[i]);
            let u = Col::from_fn(1, |_| z[2]);
            let y = model.predict(x.as_ref(), u.as_ref());
            for i in 0..2 {
                se += (y[i] - x[i] - test.target(r)[i]).powi(2);
            }
        }
        se / (2 * test.len()) as f64
    }

    fn kernel_mae(count: usize) -> f64 {
        let (d, sigma) = (5, 1.5);
        let f = RandomFeatures::draw(d, count, sigma, 11);
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let (mut pa, mut pb) = (vec![0.0; count], vec![0.0; count]);
        let mut err = 0.0;
        let pairs = 400;
        for _ in 0..pairs {
            let a: Vec<f64> = (0..d).map(|_| rng.sample(StandardNormal)).collect();
            let spread = rng.random_range(0.0..1.5);
            let b: Vec<f64> = a
                .iter()
                .map(|v| v + spread * rng.sample::<f64, _>(StandardNormal))
                .collect();
            f.map(&a, &mut pa);
            f.map(&b, &mut pb);
            let r2: f64 = a.iter().zip(&b).map(|(p, q)| (p - q) * (p - q)).sum();
            let k = (-r2 / (2.0 * sigma * sigma)).exp();
            err += (dot(&pa, &pb) - k).abs();
        }
        err / pairs as f64
    }

    #[test]
    fn kernel_approximation_error_shrinks_with_feature_count() {
        let e: Vec<f64> = [100, 1000, 10000].iter().map(|&c| kernel_mae(c)).collect();
        eprintln!("rff kernel MAE at D = 100, 1000, 10000: {e:?}");
        // Monte-Carlo error ∝ 1/√D: each tenfold D should cut it by about √10 ≈ 3.2.
        assert!(e[0] > 2.0 * e[1], "{e:?}");
        assert!(e[1] > 2.0 * e[2], "{e:?}");
        assert!(e[2] < 0.02, "{e:?}");
    }

    #[test]
    fn analytic_jacobians_match_central_differences() {
        let data = sine_pairs(800, 0.01, 3);
        for include_linear in [true, false] {
            let learner = Rff {
                features: 300,
                include_linear,
                ..Rff::default()
            };
            let model = learner.fit(&data, 5).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(4);
            for _ in 0..5 {
                let x = Col::from_fn(2, |_| rng.random_range(-2.5..2.5));
                let u = Col::from_fn(1, |_| rng.random_range(-1.0..1.0f64));
                let (a, b) = model.jacobians(x.as_ref(), u.as_ref());
                let h = 1e-5;
                let mut worst = 0.0f64;
                for j in 0..3 {
                    let (mut xp, mut xm, mut up, mut um) =
                        (x.clone(), x.clone(), u.clone(), u.clone());
                    if j < 2 {
                        xp[j] += h;
                        xm[j] -= h;
                    } else {
                        up[0] += h;
                        um[0] -= h;
                    }
                    let fd = (model.predict(xp.as_ref(), up.as_ref())
                        - model.predict(xm.as_ref(), um.as_ref()))
                        / (2.0 * h);
                    for i in 0..2 {
                        let an = if j < 2 { a[(i, j)] } else { b[(i, 0)] };
                        worst = worst.max((an - fd[i]).abs() / (1.0 + an.abs()));
                    }
                }
                eprintln!("jacobian vs central difference, linear = {include_linear}: {worst:e}");
                assert!(worst < 1e-7, "linear = {include_linear}: {worst:e}");
            }
        }
    }

    #[test]
    fn rff_fits_a_sine_map_ridge_cannot() {
        let train = sine_pairs(2000, 0.01, 6);
        let test = sine_pairs(500, 0.0, 7);
        let rff = Rff {
            features: 500,
            ..Rff::default()
        }
        .fit(&train, 8)
        .unwrap();
        let ridge = Ridge::default().fit(&train, 8).unwrap();
        let (e_rff, e_ridge) = (held_out_mse(&*rff, &test), held_out_mse(&*ridge, &test));
        eprintln!(
            "held-out MSE: rff {e_rff:e}, ridge {e_ridge:e}, ratio {:.0}",
            e_ridge / e_rff
        );
        assert!(e_ridge > 5.0 * e_rff, "rff {e_rff:e} vs ridge {e_ridge:e}");
    }

    fn probe(model: &dyn Model) -> Vec<f64> {
        let mut out = Vec::new();
        for t in 0..4 {
            let x = Col::from_fn(2, |i| 0.7 * t as f64 - 1.0 + 0.3 * i as f64);
            let u = Col::from_fn(1, |_| 0.2 * t as f64 - 0.3);
            out.extend(model.predict(x.as_ref(), u.as_ref()).iter());
            let (a, b) = model.jacobians(x.as_ref(), u.as_ref());
            out.extend(
                a.col_iter()
                    .flat_map(|c| c.iter().copied().collect::<Vec<_>>()),
            );
            out.extend(b.col(0).iter());
        }
        out
    }

    #[test]
    fn incremental_rows_match_one_batch_fit() {
        let p = sine_pairs(1300, 0.05, 9);
        let first = p.select(&(0..300).collect::<Vec<_>>());
        let learner = Rff {
            features: 200,
            ..Rff::default()
        };
        let mut batch = learner.start(&first, 1).unwrap();
        batch.add(&p.select(&(300..1300).collect::<Vec<_>>()));
        let mut pieces = learner.start(&first, 1).unwrap();
        let mut at = 300;
        for len in [1, 63, 256, 257, 300, 123] {
            pieces.add(&p.select(&(at..at + len).collect::<Vec<_>>()));
            at += len;
        }
        assert_eq!(at, 1300);
        assert_eq!((batch.rows(), pieces.rows()), (1300, 1300));
        let (a, b) = (
            probe(&*batch.solve().unwrap()),
            probe(&*pieces.solve().unwrap()),
        );
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs() / (1.0 + x.abs()))
            .fold(0.0, f64::max);
        eprintln!("incremental vs batch: {worst:e}");
        assert!(worst < 1e-9, "{worst:e}");
        // A clone keeps the rows so far and grows independently.
        let mut copy = batch.boxed_clone();
        copy.add(&first);
        assert_eq!((batch.rows(), copy.rows()), (1300, 1600));
    }

    #[test]
    fn blocked_lower_gram_and_normal_equations_hold() {
        let p = sine_pairs(600, 0.05, 10);
        let learner = Rff {
            features: 150,
            alpha: 1e-3,
            ..Rff::default()
        };
        let fit = learner.start_fit(&p, 2).unwrap();
        let (d, nf) = (3, 150);
        let pw = nf + d + 1;
        // Ψ built row by row through the single-state map.
        let mut psi = Mat::<f64>::zeros(p.len(), pw);
        let mut y = Mat::<f64>::zeros(p.len(), 2);
        let (mut z, mut phi) = (vec![0.0; d], vec![0.0; nf]);
        for r in 0..p.len() {
            fit.scaler.apply(p.input(r), &mut z);
            fit.features.map(&z, &mut phi);
            for c in 0..nf {
                psi[(r, c)] = phi[c];
            }
            for c in 0..d {
                psi[(r, nf + c)] = z[c];
            }
            psi[(r, pw - 1)] = 1.0;
            y[(r, 0)] = p.target(r)[0];
            y[(r, 1)] = p.target(r)[1];
        }
        let g = psi.transpose() * &psi;
        let c = psi.transpose() * &y;
        let scale = g.norm_max();
        for j in 0..pw {
            for i in j..pw {
                assert!((fit.gram[(i, j)] - g[(i, j)]).abs() < 1e-12 * scale);
            }
        }
        assert!((&fit.cross - &c).norm_max() < 1e-12 * c.norm_max());
        let model = fit.solve().unwrap();
        let _ = model;
        let w = solve_ridge(&fit.gram, &fit.cross, 1e-3 * p.len() as f64, true).unwrap();
        let mut a = g.clone();
        for i in 0..pw - 1 {
            a[(i, i)] += 1e-3 * p.len() as f64;
        }
        let res = &a * &w - &c;
        assert!(res.norm_l2() < 1e-9 * c.norm_l2(), "{:e}", res.norm_l2());
    }

    #[test]
    fn bandwidth_is_the_multiplier_times_the_median_distance() {
        let p = sine_pairs(300, 0.0, 13);
        let s = Standardizer::from_pairs(&p);
        let mut sq = Vec::new();
        let (mut a, mut b) = (vec![0.0; 3], vec![0.0; 3]);
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                s.apply(p.input(i), &mut a);
                s.apply(p.input(j), &mut b);
                sq.push(
                    a.iter()
                        .zip(&b)
                        .map(|(x, y)| (x - y) * (x - y))
                        .sum::<f64>(),
                );
            }
        }
        sq.sort_by(f64::total_cmp);
        let med = sq[sq.len() / 2].sqrt();
        let fit = Rff {
            features: 10,
            bandwidth: 2.5,
            ..Rff::default()
        }
        .start_fit(&p, 0)
        .unwrap();
        assert!((fit.sigma() - 2.5 * med).abs() < 1e-12 * med);
        // Beyond BANDWIDTH_SAMPLE rows a subsample is used: close to the full median.
        let big = sine_pairs(3000, 0.0, 14);
        let sub = median_distance(&big, &Standardizer::from_pairs(&big), 0);
        assert!((sub - med).abs() < 0.05 * med, "{sub} vs {med}");
        // One row: the √(2d) fallback.
        let one = p.select(&[0]);
        assert_eq!(
            median_distance(&one, &Standardizer::from_pairs(&one), 0),
            6f64.sqrt()
        );
    }

    #[test]
    fn same_seed_same_model_other_seed_other_features() {
        let p = sine_pairs(200, 0.05, 15);
        let l = Rff {
            features: 50,
            ..Rff::default()
        };
        let (a, b, c) = (
            probe(&*l.fit(&p, 3).unwrap()),
            probe(&*l.fit(&p, 3).unwrap()),
            probe(&*l.fit(&p, 4).unwrap()),
        );
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn bad_data_is_an_error_not_a_panic() {
        let mut p = sine_pairs(10, 0.0, 16);
        assert_eq!(
            Rff::default().start(&PairSet::new(2, 1), 0).err(),
            Some(FitError::Empty)
        );
        p.inputs[4] = f64::INFINITY;
        assert_eq!(
            Rff::default().start(&p, 0).err(),
            Some(FitError::NonFinite("training pairs"))
        );
    }

    #[test]
    fn validate_rejects_features_out_of_range() {
        for (f, ok) in [
            (0, false),
            (1, true),
            (1000, true),
            (20_000, true),
            (20_001, false),
        ] {
            let r = Rff {
                features: f,
                ..Rff::default()
            }
            .validate();
            assert_eq!(r.is_ok(), ok, "features = {f}");
            if let Err((key, _)) = r {
                assert_eq!(key, "features");
            }
        }
    }

    #[test]
    fn validate_rejects_non_positive_bandwidth() {
        for (v, ok) in [(0.0, false), (-1.0, false), (f64::NAN, false), (0.3, true)] {
            let r = Rff {
                bandwidth: v,
                ..Rff::default()
            }
            .validate();
            assert_eq!(r.is_ok(), ok, "bandwidth = {v}");
            if let Err((key, _)) = r {
                assert_eq!(key, "bandwidth");
            }
        }
    }

    #[test]
    fn validate_rejects_negative_alpha() {
        for (v, ok) in [
            (-1e-9, false),
            (f64::INFINITY, false),
            (0.0, true),
            (1.0, true),
        ] {
            let r = Rff {
                alpha: v,
                ..Rff::default()
            }
            .validate();
            assert_eq!(r.is_ok(), ok, "alpha = {v}");
            if let Err((key, _)) = r {
                assert_eq!(key, "alpha");
            }
        }
    }

    #[test]
    fn include_linear_parses_defaults_fill_in_and_unknown_keys_fail() {
        let r: Rff = toml::from_str("include_linear = false\nfeatures = 64").unwrap();
        assert_eq!(
            r,
            Rff {
                include_linear: false,
                features: 64,
                ..Rff::default()
            }
        );
        assert!(r.validate().is_ok());
        assert!(toml::from_str::<Rff>("include_linear = 1").is_err());
        assert!(toml::from_str::<Rff>("feature = 64").is_err());
        let p = sine_pairs(50, 0.0, 17);
        let m = r.fit(&p, 0).unwrap();
        assert_eq!((m.state_dim(), m.control_dim()), (2, 1));
    }

    /// Timings for the report: `cargo test --release --lib rff::tests::timing -- --ignored
    /// --nocapture`. Prints only; no wall-clock assertion.
    #[test]
    #[ignore]
    fn timing_fit_5000x25_d1000_and_predict() {
        use std::time::Instant;
        let (nx, nu, rows) = (21, 4, 5000);
        let mut rng = ChaCha8Rng::seed_from_u64(20);
        let mut p = PairSet::new(nx, nu);
        for _ in 0..rows {
            let x = Col::from_fn(nx, |_| rng.random_range(-1.0..1.0f64));
            let u = Col::from_fn(nu, |_| rng.random_range(-1.0..1.0f64));
            let next = Col::from_fn(nx, |i| x[i] + (x[(i + 1) % nx] + u[i % nu]).sin());
            p.push(&x, &u, &next);
        }
        let l = Rff::default();
        let t = Instant::now();
        let fit = l.start(&p, 1).unwrap();
        let t_start = t.elapsed();
        let t = Instant::now();
        let model = fit.solve().unwrap();
        let t_solve = t.elapsed();
        let x = Col::from_fn(nx, |i| 0.1 * i as f64 - 1.0);
        let u = Col::from_fn(nu, |i| 0.2 * i as f64);
        let calls = 20_000;
        let t = Instant::now();
        let mut acc = 0.0;
        for _ in 0..calls {
            acc += std::hint::black_box(model.predict(x.as_ref(), u.as_ref()))[0];
        }
        let t_pred = t.elapsed() / calls;
        let t = Instant::now();
        for _ in 0..2000 {
            acc += std::hint::black_box(model.jacobians(x.as_ref(), u.as_ref())).0[(0, 0)];
        }
        let t_jac = t.elapsed() / 2000;
        let t = Instant::now();
        let mut more = fit.boxed_clone();
        more.add(&p.select(&(0..1000).collect::<Vec<_>>()));
        let t_add = t.elapsed();
        // cos right after a faer product, with and without vzeroupper.
        let a = Mat::<f64>::from_fn(256, 25, |i, j| (i * 25 + j) as f64 * 1e-3);
        let b = Mat::<f64>::from_fn(25, 1000, |i, j| (i + j) as f64 * 1e-3);
        let mut c = Mat::<f64>::zeros(256, 1000);
        let mut time_cos = |clear: bool| {
            matmul(&mut c, Accum::Replace, &a, &b, 1.0, Par::Seq);
            if clear {
                clear_avx_upper();
            }
            let t = Instant::now();
            let mut s = 0.0;
            for j in 0..1000 {
                for v in c.col_as_slice(j) {
                    s += v.cos();
                }
            }
            std::hint::black_box(s);
            t.elapsed().as_nanos() as f64 / 256_000.0
        };
        let dirty = time_cos(false);
        let clean = time_cos(true);
        eprintln!(
            "rff D=1000, 5000x25: start+add {t_start:?}, solve {t_solve:?}, add 1000 rows \
             {t_add:?}, predict {t_pred:?}/call, jacobians {t_jac:?}/call; cos after matmul: \
             {dirty:.1} ns/elem dirty, {clean:.1} ns/elem cleared ({acc:.1})"
        );
    }
}

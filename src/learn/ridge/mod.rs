//! Ridge regression of the delta model (Eq. 5): Δ = x_{t+1} − x_t ≈ Wᵀ [z; 1] with
//! z = standardised [x, u] and an unpenalised intercept.
//!
//! The penalty is α‖β‖² on the weights β of either the raw inputs (`penalty = "raw"`,
//! scikit-learn's `Ridge(alpha, fit_intercept=True)`, the authors' learner) or the
//! standardised ones (`"standardized"`). Either way the solve runs on the centred,
//! standardised inputs, where the normal equations are well conditioned: with z_j =
//! (v_j − μ_j)/σ_j the raw weight is β_j = W_j/σ_j, so α‖β‖² = Σ_j (α/σ_j²) W_j², a
//! diagonal penalty α/σ_j² on W. The intercept column of Φ = [z, 1] absorbs any centring
//! point, so fixing μ from the first batch changes no solution, only round-off.
//!
//! Sufficient statistics G = ΦᵀΦ and C = ΦᵀΔ are accumulated in row blocks; solving is one
//! Cholesky factorisation of G + diag(penalty, 0).

use faer::linalg::matmul::matmul;
use faer::prelude::*;
use faer::{Accum, ColMut, ColRef, Mat};
use serde::{Deserialize, Serialize};

use super::normal::NormalEquations;
#[cfg(doc)]
use super::Model;
use super::{check_pairs, Fit, FitError, Learned, Learner, Standardizer};
use crate::check::Invalid;
use crate::data::PairSet;

mod gram;
mod lanes;

/// Rows per block when accumulating G and C (docs/method.md, "Numerics: incremental normal equations": ≥ 64 rows keeps the product fast).
pub const BLOCK_ROWS: usize = 128;

/// Ridge learner parameters.
///
#[doc = include_str!("../../keys/learner.ridge.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Ridge {
    /// Penalty α.
    pub alpha: f64,
    /// Standardise the inputs.
    pub standardize: bool,
    /// What α penalises; `None` = the DaD preset's choice in a config, and
    /// [`Penalty::Raw`] (the default preset's, scikit-learn's) when built in code.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub penalty: Option<Penalty>,
}

crate::kind::keys!(Ridge, "../../keys/learner.ridge.md");

/// What the ridge penalty α‖·‖² applies to (`learner.ridge.penalty`).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Penalty {
    /// The weights of the raw inputs: scikit-learn's `Ridge`, the authors' learner.
    Raw,
    /// The weights of the standardised inputs (scale-free: every input costs the same).
    Standardized,
}

impl Default for Ridge {
    fn default() -> Self {
        Self {
            alpha: 1e-4,
            standardize: true,
            penalty: None,
        }
    }
}

impl Ridge {
    /// Checks ranges.
    ///
    /// # Errors
    /// `(key, reason)` for the first invalid parameter.
    pub fn validate(&self) -> Result<(), Invalid> {
        crate::check::non_negative("alpha", self.alpha)
    }
}

impl Learner for Ridge {
    fn name(&self) -> &'static str {
        "ridge"
    }
    fn start(&self, first: &PairSet, _seed: u64) -> Result<Box<dyn Fit>, FitError> {
        check_pairs(first)?;
        let scaler = if self.standardize {
            Standardizer::from_pairs(first).finite()?
        } else {
            let d = first.input_dim();
            Standardizer {
                mean: vec![0.0; d],
                std: vec![1.0; d],
            }
        };
        let p = first.input_dim() + 1;
        // The diagonal penalty on W (see the module docs); the intercept is free.
        let mut penalty: Vec<f64> = match self.penalty.unwrap_or(Penalty::Raw) {
            Penalty::Standardized => vec![self.alpha; p - 1],
            Penalty::Raw => scaler.std.iter().map(|s| self.alpha / (s * s)).collect(),
        };
        penalty.push(0.0);
        debug_assert_eq!(penalty.len(), p);
        let mut fit = RidgeFit {
            penalty,
            scaler,
            n_x: first.n_x,
            n_u: first.n_u,
            stats: NormalEquations::zeros(p, first.n_x),
        };
        fit.add(first);
        Ok(Box::new(fit))
    }
}

/// Accumulated G = ΦᵀΦ ((d+1)²) and C = ΦᵀΔ ((d+1) × n) with Φ = [z, 1], in blocks of
/// [`BLOCK_ROWS`] rows.
#[derive(Debug, Clone)]
pub struct RidgeFit {
    /// Diagonal penalty on W ((d + 1); the intercept's entry 0).
    penalty: Vec<f64>,
    scaler: Standardizer,
    n_x: usize,
    n_u: usize,
    stats: NormalEquations,
}

impl Fit for RidgeFit {
    fn add(&mut self, pairs: &PairSet) {
        crate::profile::FIT_ROWS.add(pairs.len());
        let d = pairs.input_dim();
        let p = d + 1;
        let n = self.n_x;
        if gram::supports(p, n) {
            let set = gram::Pairs {
                inputs: &pairs.inputs,
                targets: &pairs.targets,
                mean: &self.scaler.mean,
                std: &self.scaler.std,
            };
            let isa = crate::simd::isa();
            gram::add_pairs(isa, &mut self.stats.gram, &mut self.stats.cross, &set);
            self.stats.rows += pairs.len();
            return;
        }
        let mut phi = Mat::<f64>::zeros(BLOCK_ROWS, p);
        phi.col_as_slice_mut(d).fill(1.0);
        let mut y = Mat::<f64>::zeros(BLOCK_ROWS, self.n_x);
        let (mean, std) = (&self.scaler.mean, &self.scaler.std);
        let mut start = 0;
        while start < pairs.len() {
            let rows = (pairs.len() - start).min(BLOCK_ROWS);
            // Column by column (faer stores columns contiguously): z = (v − μ) / σ as in
            // `Standardizer::apply`, then the targets.
            let inputs = &pairs.inputs[start * d..(start + rows) * d];
            for c in 0..d {
                let (m, sd) = (mean[c], std[c]);
                let col = &mut phi.col_as_slice_mut(c)[..rows];
                for (z, row) in col.iter_mut().zip(inputs.chunks_exact(d)) {
                    *z = (row[c] - m) / sd;
                }
            }
            let n = self.n_x;
            let targets = &pairs.targets[start * n..(start + rows) * n];
            for c in 0..n {
                let col = &mut y.col_as_slice_mut(c)[..rows];
                for (v, row) in col.iter_mut().zip(targets.chunks_exact(n)) {
                    *v = row[c];
                }
            }
            let pb = phi.as_ref().subrows(0, rows);
            matmul(
                &mut self.stats.gram,
                Accum::Add,
                pb.transpose(),
                pb,
                1.0,
                Par::Seq,
            );
            matmul(
                &mut self.stats.cross,
                Accum::Add,
                pb.transpose(),
                y.as_ref().subrows(0, rows),
                1.0,
                Par::Seq,
            );
            start += rows;
        }
        self.stats.rows += pairs.len();
    }

    fn solve(&self) -> Result<Learned, FitError> {
        let w = self
            .stats
            .clone()
            .solve(&self.penalty, &|| self.stats.gram.clone())?;
        Ok(Learned::Ridge(RidgeModel::new(
            w,
            self.scaler.clone(),
            self.n_x,
            self.n_u,
        )))
    }

    fn rows(&self) -> usize {
        self.stats.rows
    }
}

/// A fitted ridge delta model: x̂' = x + Wᵀ [(z − μ)/σ; 1].
#[derive(Debug, Clone)]
pub struct RidgeModel {
    /// Weights, (d + 1) × n, last row the intercept.
    pub weights: Mat<f64>,
    /// Input standardisation.
    pub scaler: Standardizer,
    pub(crate) n_x: usize,
    pub(crate) n_u: usize,
    /// ∂Δ/∂z in raw input units, n × d (W[..d]ᵀ scaled by 1/σ).
    raw_jacobian: Mat<f64>,
    /// The weights in raw input units, row-major ((d + 1) × n): row j < d is W_j / σ_j, the
    /// weights of centred input j for every output, contiguous so `predict` updates the n
    /// sums together; row d is the intercept.
    rows: Vec<f64>,
}

impl RidgeModel {
    /// Builds the model from weights and standardisation.
    pub fn new(weights: Mat<f64>, scaler: Standardizer, n_x: usize, n_u: usize) -> Self {
        let d = n_x + n_u;
        let raw_jacobian = Mat::from_fn(n_x, d, |i, j| weights[(j, i)] / scaler.std[j]);
        let rows = (0..weights.nrows())
            .flat_map(|j| (0..n_x).map(move |i| (j, i)))
            .map(|(j, i)| {
                if j < d {
                    raw_jacobian[(i, j)]
                } else {
                    weights[(j, i)]
                }
            })
            .collect();
        Self {
            weights,
            scaler,
            n_x,
            n_u,
            raw_jacobian,
            rows,
        }
    }
}

impl RidgeModel {
    /// [`RidgeModel::accumulate`] for n = N on contiguous slices: the sums, the state and
    /// every weight row of fixed size, so they live in registers without bounds checks.
    #[inline(always)]
    fn predict_n<const N: usize>(&self, x: &[f64; N], u: &[f64], out: &mut [f64; N]) {
        let d = N + self.n_u;
        let mean = &self.scaler.mean[..d];
        let (body, intercept) = self.rows[..(d + 1) * N].split_at(d * N);
        let mut acc = [0.0; N];
        acc.copy_from_slice(intercept);
        let (wx, wu) = body.split_at(N * N);
        for ((w, xj), mj) in wx.chunks_exact(N).zip(x).zip(mean) {
            let c = xj - mj;
            for i in 0..N {
                acc[i] += w[i] * c;
            }
        }
        for ((w, uj), mj) in wu.chunks_exact(N).zip(u).zip(&mean[N..]) {
            let c = uj - mj;
            for i in 0..N {
                acc[i] += w[i] * c;
            }
        }
        for i in 0..N {
            out[i] = x[i] + acc[i];
        }
    }

    /// [`Model::predict_batch`] for n = N: [`RidgeModel::predict_n`] pair by pair, compiled
    /// for AVX when the processor has it (4-wide instead of 2-wide multiplies and adds).
    /// The same operations in the same order either way, so the same bits: Rust never fuses
    /// a multiply and an add, and FMA is not enabled.
    fn predict_batch_n<const N: usize>(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the processor supports AVX (checked on the line above).
            unsafe { self.predict_batch_n_avx::<N>(x, u, out) };
            return;
        }
        self.predict_batch_n_plain::<N>(x, u, out);
    }

    /// [`RidgeModel::predict_batch_n`] with AVX enabled for the inlined loop.
    ///
    /// # Safety
    /// The processor must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn predict_batch_n_avx<const N: usize>(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        self.predict_batch_n_plain::<N>(x, u, out);
    }

    /// [`RidgeModel::predict_batch_n`] for any instruction set.
    #[inline(always)]
    fn predict_batch_n_plain<const N: usize>(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        let m = self.n_u;
        let (xs, _) = x.as_chunks::<N>();
        let (outs, _) = out.as_chunks_mut::<N>();
        for (k, (xk, ok)) in xs.iter().zip(outs).enumerate() {
            self.predict_n(xk, &u[k * m..(k + 1) * m], ok);
        }
    }

    /// [`RidgeModel::predict_n`] when `x`, `u` and `out` are contiguous with the model's
    /// sizes; false (nothing written) otherwise.
    fn predict_fixed<const N: usize>(
        &self,
        x: ColRef<'_, f64>,
        u: ColRef<'_, f64>,
        out: &mut ColMut<'_, f64>,
    ) -> bool {
        let (Some(x), Some(u), Some(o)) = (
            x.try_as_col_major(),
            u.try_as_col_major(),
            out.rb_mut().try_as_col_major_mut(),
        ) else {
            return false;
        };
        let (Ok(x), Ok(o)) = (
            <&[f64; N]>::try_from(x.as_slice()),
            <&mut [f64; N]>::try_from(o.as_slice_mut()),
        ) else {
            return false;
        };
        let u = u.as_slice();
        if u.len() != self.n_u {
            return false;
        }
        self.predict_n(x, u, o);
        true
    }

    /// out_i = x_i + (W_di + Σ_j (W_ji / σ_j)(z_j − μ_j)), the sum over j = 0..d in order
    /// after the intercept: centred inputs times the weights in raw units, no division per
    /// prediction (division bounded DaD's roll-outs), and as free of cancellation as the
    /// standardised form when the inputs sit far from zero. The n sums advance together, one
    /// weight row at a time: elementwise, so the compiler vectorises it without reordering
    /// any sum.
    fn accumulate(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, mut out: ColMut<'_, f64>) {
        let n = self.n_x;
        let d = n + self.n_u;
        let mut acc = vec![0.0; n];
        let mean = &self.scaler.mean[..d];
        let rows = &self.rows[..(d + 1) * n];
        acc.copy_from_slice(&rows[d * n..]);
        for j in 0..d {
            let c = if j < n {
                x[j] - mean[j]
            } else {
                u[j - n] - mean[j]
            };
            for (a, w) in acc.iter_mut().zip(&rows[j * n..(j + 1) * n]) {
                *a += w * c;
            }
        }
        for (i, a) in acc.iter().enumerate() {
            out[i] = x[i] + a;
        }
    }
}

/// The prediction and the Jacobians, which [`Learned`]'s [`Model`] calls (the one
/// `Model` of the learners' models).
impl RidgeModel {
    /// [`Model::predict_to`].
    pub fn predict_to(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, mut out: ColMut<'_, f64>) {
        // The common state sizes get sums held in registers; the rest, and strided views, a
        // heap buffer. Both do the same arithmetic in the same order (the same bits).
        let done = match self.n_x {
            1 => self.predict_fixed::<1>(x, u, &mut out),
            2 => self.predict_fixed::<2>(x, u, &mut out),
            3 => self.predict_fixed::<3>(x, u, &mut out),
            4 => self.predict_fixed::<4>(x, u, &mut out),
            5 => self.predict_fixed::<5>(x, u, &mut out),
            6 => self.predict_fixed::<6>(x, u, &mut out),
            7 => self.predict_fixed::<7>(x, u, &mut out),
            8 => self.predict_fixed::<8>(x, u, &mut out),
            _ => false,
        };
        if !done {
            self.accumulate(x, u, out);
        }
    }
    /// [`Model::predict_batch`].
    pub fn predict_batch(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        match self.n_x {
            1 => self.predict_batch_n::<1>(x, u, out),
            2 => self.predict_batch_n::<2>(x, u, out),
            3 => self.predict_batch_n::<3>(x, u, out),
            4 => self.predict_batch_n::<4>(x, u, out),
            5 => self.predict_batch_n::<5>(x, u, out),
            6 => self.predict_batch_n::<6>(x, u, out),
            7 => self.predict_batch_n::<7>(x, u, out),
            8 => self.predict_batch_n::<8>(x, u, out),
            n => {
                let m = self.n_u;
                let us = (0..).map(|k: usize| &u[k * m..(k + 1) * m]);
                for ((xk, uk), ok) in x.chunks_exact(n).zip(us).zip(out.chunks_exact_mut(n)) {
                    self.accumulate(
                        ColRef::from_slice(xk),
                        ColRef::from_slice(uk),
                        ColMut::from_slice_mut(ok),
                    );
                }
            }
        }
    }
    /// [`Model::jacobians`] (constant: the model is linear).
    pub fn jacobians(&self, _x: ColRef<'_, f64>, _u: ColRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
        let n = self.n_x;
        let a = Mat::from_fn(n, n, |i, j| {
            self.raw_jacobian[(i, j)] + if i == j { 1.0 } else { 0.0 }
        });
        let b = Mat::from_fn(n, self.n_u, |i, j| self.raw_jacobian[(i, n + j)]);
        (a, b)
    }
}

impl RidgeModel {
    /// True when `o` has bit-identical weights, standardisation and dimensions (the rest is
    /// derived from them), so every prediction and Jacobian agree bit for bit
    /// ([`Model::bit_identical`] of [`crate::learn::Learned`]).
    pub fn same_parameters(&self, o: &RidgeModel) -> bool {
        (self.n_x, self.n_u) == (o.n_x, o.n_u)
            && super::same_mat_bits(self.weights.as_ref(), o.weights.as_ref())
            && self.scaler.bit_identical(&o.scaler)
    }
}

#[cfg(test)]
mod tests;

//! The fitted RFF model: predictions through the lane kernels of [`super::block`] (one
//! state or a batch, the same bits), exact Jacobians of the learned map.

use faer::linalg::matmul::matmul;
use faer::prelude::*;
use faer::{Accum, ColMut, ColRef, Mat, MatRef};

use super::block::{self, PredictLayout};
use super::RandomFeatures;
use crate::learn::features::clear_avx_upper;
use crate::learn::Standardizer;
#[cfg(doc)]
use crate::learn::{Learned, Model};

/// A fitted RFF delta model: x̂' = x + Wᵀ[φ(z̃); z̃; 1] with z̃ = (z − μ)/s standardised.
#[derive(Debug, Clone)]
pub struct RffModel {
    features: RandomFeatures,
    scaler: Standardizer,
    /// p × n, column i contiguous: D feature weights, then d linear weights (if any), then
    /// the intercept.
    weights: Mat<f64>,
    include_linear: bool,
    pub(crate) n_x: usize,
    pub(crate) n_u: usize,
    /// The same model laid out for the lane kernels (derived from the fields above).
    pub(super) layout: PredictLayout,
}

impl RffModel {
    /// The model of these parts, shapes already checked.
    pub(super) fn new(
        features: RandomFeatures,
        scaler: Standardizer,
        weights: Mat<f64>,
        include_linear: bool,
        n_x: usize,
        n_u: usize,
    ) -> Self {
        let nf = features.count();
        let layout = PredictLayout::new(
            features.lane_rows(),
            &scaler.mean,
            &scaler.std,
            n_x,
            features.scale(),
            |k, i| weights[(k, i)],
            |j, i| {
                if include_linear {
                    weights[(nf + j, i)]
                } else {
                    0.0
                }
            },
            |i| weights[(weights.nrows() - 1, i)],
        );
        Self {
            features,
            scaler,
            weights,
            include_linear,
            n_x,
            n_u,
            layout,
        }
    }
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
        ok.then(|| Self::new(features, scaler, weights, include_linear, n_x, n_u))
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

/// The prediction and the Jacobians, which [`Learned`]'s [`Model`] calls (the one
/// `Model` of the learners' models).
impl RffModel {
    /// [`Model::predict_to`]: one state through the batch kernel, so it has the bits of
    /// any batch holding it.
    pub fn predict_to(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, mut out: ColMut<'_, f64>) {
        assert!(
            x.nrows() == self.n_x && u.nrows() == self.n_u && out.nrows() == self.n_x,
            "rff model of (n, m) = ({}, {}) called with ({}, {})",
            self.n_x,
            self.n_u,
            x.nrows(),
            u.nrows()
        );
        let xs: Vec<f64> = x.iter().copied().collect();
        let us: Vec<f64> = u.iter().copied().collect();
        let mut o = vec![0.0; self.n_x];
        self.predict_batch(&xs, &us, &mut o);
        for (i, v) in o.into_iter().enumerate() {
            out[i] = v;
        }
    }

    /// [`Model::predict_batch`]: every state of the batch at once on lanes
    /// (`block::predict`); with AVX-512 a remainder of at most 4 states after the full
    /// 8-lane groups goes to AVX2's 4 lanes ([`crate::simd::split_lanes`]: fewer idle lanes
    /// for batches of 2, 4, 10, …; the same bits).
    pub fn predict_batch(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        let b = x.len().checked_div(self.n_x).unwrap_or(0);
        assert!(
            x.len() == b * self.n_x && u.len() == b * self.n_u && out.len() == x.len(),
            "rff batch of {} states: {} controls and {} outputs",
            b,
            u.len(),
            out.len()
        );
        let (n, m) = (self.n_x, self.n_u);
        let (wide, rest) = crate::simd::split_lanes(crate::simd::isa(), b);
        let (x0, x1) = x.split_at(wide * n);
        let (u0, u1) = u.split_at(wide * m);
        let (o0, o1) = out.split_at_mut(wide * n);
        block::predict(crate::simd::isa(), &self.layout, x0, u0, o0);
        if wide < b {
            block::predict(rest, &self.layout, x1, u1, o1);
        }
    }

    /// [`Model::jacobians`]: ∂Δ/∂z̃ = Wφᵀ·diag(−√(2/D)·sin(Ωz̃ + b))·Ω (+ W_zᵀ), then ÷ s_j
    /// for raw units, + I on x.
    pub fn jacobians(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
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
}

impl RffModel {
    /// True when `o` has bit-identical parameters: features (Ω, b, σ), standardisation,
    /// weights, layout ([`Model::bit_identical`] of [`crate::learn::Learned`]).
    pub fn same_parameters(&self, o: &RffModel) -> bool {
        let (f, g) = (&self.features, &o.features);
        (self.n_x, self.n_u, self.include_linear) == (o.n_x, o.n_u, o.include_linear)
            && f.sigma.to_bits() == g.sigma.to_bits()
            && crate::learn::same_bits(&f.phase, &g.phase)
            && crate::learn::same_mat_bits(f.omega.as_ref(), g.omega.as_ref())
            && self.scaler.bit_identical(&o.scaler)
            && crate::learn::same_mat_bits(self.weights.as_ref(), o.weights.as_ref())
    }
}

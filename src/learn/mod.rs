//! Learned dynamics models of the form of Eq. 5: x̂_{t+1} = x_t + f̂(x_t, u_t).
//!
//! A [`Learner`] holds hyper-parameters. [`Learner::start`] fixes what depends on the data
//! (input standardisation, random features) from a first batch and returns a [`Fit`]: the
//! sufficient statistics (ΦᵀΦ, ΦᵀΔ) of a learner linear in its parameters, so adding rows is
//! cheap and refitting is one solve. Trait objects (not an associated model type) keep the
//! registry a plain `match` and let DaD wrap any learner.

pub mod features;
mod learned;
pub mod normal;
pub mod rff;
pub mod ridge;

use faer::{Col, ColMut, ColRef, Mat};

use crate::data::PairSet;
pub use learned::Learned;

/// A borrowed view of a [`Learned`] model, one variant per registered learner: saving
/// (`model_file`) and comparing match on it exhaustively, so a new learner's model is a
/// compile error there until it is handled.
#[derive(Debug, Clone, Copy)]
pub enum Fitted<'a> {
    /// [`ridge::Ridge`]'s model.
    Ridge(&'a ridge::RidgeModel),
    /// [`rff::Rff`]'s model.
    Rff(&'a rff::RffModel),
}

/// Why a fit failed.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum FitError {
    /// No training pairs.
    #[error("no training pairs")]
    Empty,
    /// The regularised Gram matrix could not be factored, even after raising λ.
    #[error("singular gram matrix (d = {dim})")]
    Singular {
        /// Feature dimension.
        dim: usize,
    },
    /// The data or the solution holds NaN or infinity.
    #[error("non-finite values in {0}")]
    NonFinite(&'static str),
}

/// Rejects an empty or non-finite first batch (what every learner's `start` checks).
///
/// # Errors
/// [`FitError::Empty`] or [`FitError::NonFinite`].
pub fn check_pairs(pairs: &PairSet) -> Result<(), FitError> {
    if pairs.is_empty() {
        return Err(FitError::Empty);
    }
    if !pairs
        .inputs
        .iter()
        .chain(&pairs.targets)
        .all(|v| v.is_finite())
    {
        return Err(FitError::NonFinite("training pairs"));
    }
    Ok(())
}

/// A fitted transition model.
pub trait Model: Send + Sync {
    /// State dimension n.
    fn state_dim(&self) -> usize;
    /// Control dimension m.
    fn control_dim(&self) -> usize;
    /// x̂_{t+1} = x_t + f̂(x_t, u_t) (Eq. 5), of length n.
    fn predict(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64>;
    /// The exact derivatives (∂x̂_{t+1}/∂x (n × n), ∂x̂_{t+1}/∂u (n × m)) of the learned map.
    fn jacobians(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> (Mat<f64>, Mat<f64>);
    /// [`Model::predict`] written into `out` (n), so roll-outs can reuse their buffers. The
    /// default calls `predict`; models override it to skip the allocation, with the same
    /// arithmetic (the same bits).
    fn predict_to(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, mut out: ColMut<'_, f64>) {
        out.copy_from(self.predict(x, u));
    }
    /// [`Model::jacobians`] at every (x_t, u_t) of `xs` and `us` (the same length), in
    /// order. Sequential by default; a model whose Jacobians are expensive (the true
    /// dynamics) computes them in parallel, each with the bits of a single call.
    fn jacobians_along(&self, xs: &[Col<f64>], us: &[Col<f64>]) -> Vec<(Mat<f64>, Mat<f64>)> {
        xs.iter()
            .zip(us)
            .map(|(x, u)| self.jacobians(x.as_ref(), u.as_ref()))
            .collect()
    }
    /// [`Model::predict_to`] for a batch of B pairs stored back to back: `x` and `out` hold
    /// B states of n, `u` B controls of m. The same bits as B calls of `predict_to`; models
    /// override it to avoid a call and its checks per pair (DaD's roll-outs advance every
    /// trajectory by one step as one batch).
    fn predict_batch(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        let (n, m) = (self.state_dim(), self.control_dim());
        if n == 0 {
            return;
        }
        let us = (0..).map(|k: usize| &u[k * m..(k + 1) * m]);
        for ((xk, uk), ok) in x.chunks_exact(n).zip(us).zip(out.chunks_exact_mut(n)) {
            self.predict_to(
                ColRef::from_slice(xk),
                ColRef::from_slice(uk),
                ColMut::from_slice_mut(ok),
            );
        }
    }
    /// [`Model::predict_batch`] on B pairs stored component-major ("in lanes"): entry i of
    /// pair k at `i · B + k` in `x` and `out` (n · B each), control entry j at `j · B + k`
    /// in `u` (m · B). The same bits as `predict_batch`. The default transposes the pairs
    /// through `scratch` and calls `predict_batch`; models override it to predict B pairs
    /// at once across vector lanes (DaD's roll-outs keep their states this way).
    fn predict_lanes(
        &self,
        b: usize,
        x: &[f64],
        u: &[f64],
        out: &mut [f64],
        scratch: &mut Vec<f64>,
    ) {
        predict_lanes_by_batch(self, b, x, u, out, scratch);
    }
    /// Rolls B trajectories out over `steps` steps in lanes ([`Model::predict_lanes`]'s
    /// layout): `states` holds steps + 1 steps of n rows of B (step 0 given), `controls`
    /// `steps` steps of m rows; step t + 1 becomes the prediction from step t and control t.
    /// The same bits as `steps` calls of `predict_lanes`, also past a non-finite prediction
    /// (which the caller finds). False, nothing written, when the model has no such kernel
    /// (the default): the caller then steps with `predict_lanes`.
    fn rollout_lanes(
        &self,
        _b: usize,
        _steps: usize,
        _states: &mut [f64],
        _controls: &[f64],
        _scratch: &mut Vec<f64>,
    ) -> bool {
        false
    }
    /// How many pairs [`Model::predict_batch`] predicts for about the cost of one (1, the
    /// default: a batch costs its size). Planners may roll that many candidates out
    /// together; results never depend on it.
    fn batch_width(&self) -> usize {
        1
    }
    /// The model as one of the registered learners' models (what `model_file` saves and
    /// [`Model::bit_identical`] compares); `None` for models that are not a learner's (the
    /// true dynamics, test doubles).
    fn fitted(&self) -> Option<Fitted<'_>> {
        None
    }
    /// True when `other` is the same kind of model with bit-identical parameters, so every
    /// prediction and Jacobian of the two agree bit for bit (a DAgger iteration of one
    /// method can then reuse another's plan and evaluations). False by default: a model
    /// that cannot tell is never taken for another.
    fn bit_identical(&self, _other: &dyn Model) -> bool {
        false
    }

    /// Eq. 3 along `us`: x̂_0 = x0, x̂_{t+1} = predict(x̂_t, u_t). Returns `us.len() + 1`
    /// states; stops early (shorter output) once a prediction is not finite.
    fn rollout(&self, x0: ColRef<'_, f64>, us: &[Col<f64>]) -> Vec<Col<f64>> {
        let mut out = Vec::with_capacity(us.len() + 1);
        out.push(x0.to_owned());
        for u in us {
            let next = self.predict(out[out.len() - 1].as_ref(), u.as_ref());
            let finite = next.iter().all(|v| v.is_finite());
            out.push(next);
            if !finite {
                break;
            }
        }
        out
    }
}

/// [`Model::predict_lanes`] through [`Model::predict_batch`]: the B pairs transposed into
/// `scratch` (B · (2n + m) entries), predicted back to back, and the predictions transposed
/// into `out`.
pub fn predict_lanes_by_batch<M: Model + ?Sized>(
    model: &M,
    b: usize,
    x: &[f64],
    u: &[f64],
    out: &mut [f64],
    scratch: &mut Vec<f64>,
) {
    let (n, m) = (model.state_dim(), model.control_dim());
    scratch.clear();
    scratch.resize(b * (2 * n + m), 0.0);
    let (xs, rest) = scratch.split_at_mut(b * n);
    let (us, os) = rest.split_at_mut(b * m);
    for k in 0..b {
        for i in 0..n {
            xs[k * n + i] = x[i * b + k];
        }
        for j in 0..m {
            us[k * m + j] = u[j * b + k];
        }
    }
    model.predict_batch(xs, us, os);
    for k in 0..b {
        for i in 0..n {
            out[i * b + k] = os[k * n + i];
        }
    }
}

/// Sufficient statistics of a fit in progress (cloned as a box by [`FitClone`]).
pub trait Fit: FitClone + Send + Sync {
    /// Adds rows (in blocks; the order does not change the result beyond round-off).
    fn add(&mut self, pairs: &PairSet);
    /// Solves for the model of the rows added so far.
    ///
    /// # Errors
    /// [`FitError`] when no rows were added or the system is singular.
    fn solve(&self) -> Result<Learned, FitError>;
    /// Number of rows added so far.
    fn rows(&self) -> usize;
}

/// A boxed copy of a fit, so DaD can add synthetic rows without touching the base fit;
/// every `Fit` that is `Clone` has it.
pub trait FitClone {
    /// A copy of this fit.
    fn boxed_clone(&self) -> Box<dyn Fit>;
}

impl<T: Fit + Clone + 'static> FitClone for T {
    fn boxed_clone(&self) -> Box<dyn Fit> {
        Box::new(self.clone())
    }
}

/// A learner's hyper-parameters.
pub trait Learner: Send + Sync {
    /// Registry name, e.g. `ridge`.
    fn name(&self) -> &'static str;
    /// Starts a fit whose data-dependent parts are fixed from `first` (standardisation,
    /// random features drawn with `seed`), with the rows of `first` added.
    ///
    /// # Errors
    /// [`FitError::Empty`] or [`FitError::NonFinite`] on unusable data.
    fn start(&self, first: &PairSet, seed: u64) -> Result<Box<dyn Fit>, FitError>;

    /// Start + solve in one call.
    ///
    /// # Errors
    /// As [`Learner::start`] and [`Fit::solve`].
    fn fit(&self, pairs: &PairSet, seed: u64) -> Result<Box<dyn Model>, FitError> {
        Ok(Box::new(self.start(pairs, seed)?.solve()?))
    }
}

/// Per-column mean and standard deviation of the inputs, fixed from the first batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Standardizer {
    /// Column means (n + m).
    pub mean: Vec<f64>,
    /// Column standard deviations (n + m); constant columns get 1.
    pub std: Vec<f64>,
}

impl Standardizer {
    /// Column statistics of `pairs.inputs`.
    pub fn from_pairs(pairs: &PairSet) -> Self {
        let d = pairs.input_dim();
        let n = pairs.len().max(1) as f64;
        let mut mean = vec![0.0; d];
        for i in 0..pairs.len() {
            for (m, v) in mean.iter_mut().zip(pairs.input(i)) {
                *m += v;
            }
        }
        mean.iter_mut().for_each(|m| *m /= n);
        let mut var = vec![0.0; d];
        for i in 0..pairs.len() {
            for ((s, v), m) in var.iter_mut().zip(pairs.input(i)).zip(&mean) {
                *s += (v - m) * (v - m);
            }
        }
        let std = var
            .iter()
            .zip(&mean)
            .map(|(s, m)| {
                let sd = (s / n).sqrt();
                // A (near-)constant column carries no information; scaling it by 1 keeps it
                // from blowing up round-off.
                if sd > 1e-12 * (1.0 + m.abs()) {
                    sd
                } else {
                    1.0
                }
            })
            .collect();
        Self { mean, std }
    }
    /// `self`, or [`FitError::NonFinite`] when a statistic overflowed (inputs near the
    /// largest floats): a model standardised by it would not be finite.
    ///
    /// # Errors
    /// [`FitError::NonFinite`].
    pub fn finite(self) -> Result<Self, FitError> {
        if self.mean.iter().chain(&self.std).all(|v| v.is_finite()) {
            Ok(self)
        } else {
            Err(FitError::NonFinite("input standardisation"))
        }
    }
    /// True when both hold the same bits (NaN payloads included).
    pub fn bit_identical(&self, other: &Standardizer) -> bool {
        same_bits(&self.mean, &other.mean) && same_bits(&self.std, &other.std)
    }
    /// Writes (z − μ) / σ into `out`.
    pub fn apply(&self, z: &[f64], out: &mut [f64]) {
        for (((o, v), m), s) in out.iter_mut().zip(z).zip(&self.mean).zip(&self.std) {
            *o = (v - m) / s;
        }
    }
}

/// True when `a` and `b` have the same length and the same bits entry by entry.
pub fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// True when `a` and `b` have the same shape and the same bits entry by entry.
pub fn same_mat_bits(a: faer::MatRef<'_, f64>, b: faer::MatRef<'_, f64>) -> bool {
    a.nrows() == b.nrows()
        && a.ncols() == b.ncols()
        && (0..a.ncols())
            .all(|j| (0..a.nrows()).all(|i| a[(i, j)].to_bits() == b[(i, j)].to_bits()))
}

//! [`Learned`]: the closed set of models a learner can return. [`crate::learn::Fit::solve`]
//! returns one, so a new learner's model must be a variant here; then the exhaustive
//! matches on it (its [`Fitted`] view, which `model_file` saves and loads, and
//! [`Model::bit_identical`]) fail to compile until the model is handled. A learner whose
//! model cannot be saved is a compile error, not a run-time one.

use faer::{Col, ColMut, ColRef, Mat};

use super::rff::RffModel;
use super::ridge::RidgeModel;
use super::{Fitted, Model};

/// A learner's fitted model, one variant per registered learner. It is a [`Model`] (every
/// call goes to the variant's model, with its bits) whose [`Model::fitted`] is never `None`.
// Always held behind a `Box` or an `Arc` (as a `dyn Model`), so the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Learned {
    /// [`super::ridge::Ridge`]'s model.
    Ridge(RidgeModel),
    /// [`super::rff::Rff`]'s model.
    Rff(RffModel),
}

/// `$body` with `$m` bound to the variant's model, for every variant.
macro_rules! each {
    ($self:ident, $m:ident => $body:expr) => {
        match $self {
            Learned::Ridge($m) => $body,
            Learned::Rff($m) => $body,
        }
    };
}

impl Learned {
    /// The model as the borrowed view `model_file` saves.
    pub fn view(&self) -> Fitted<'_> {
        match self {
            Learned::Ridge(m) => Fitted::Ridge(m),
            Learned::Rff(m) => Fitted::Rff(m),
        }
    }
}

/// The one [`Model`] of the learners' models: each call goes to the variant's own method.
impl Model for Learned {
    fn state_dim(&self) -> usize {
        each!(self, m => m.n_x)
    }
    fn control_dim(&self) -> usize {
        each!(self, m => m.n_u)
    }
    fn predict(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64> {
        let mut out = Col::zeros(self.state_dim());
        self.predict_to(x, u, out.as_mut());
        out
    }
    fn jacobians(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
        each!(self, m => m.jacobians(x, u))
    }
    fn predict_to(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, out: ColMut<'_, f64>) {
        each!(self, m => m.predict_to(x, u, out))
    }
    fn predict_batch(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        each!(self, m => m.predict_batch(x, u, out))
    }
    fn predict_lanes(
        &self,
        b: usize,
        x: &[f64],
        u: &[f64],
        out: &mut [f64],
        scratch: &mut Vec<f64>,
    ) {
        let done = match self {
            Learned::Ridge(m) => m.predict_lanes(b, x, u, out),
            Learned::Rff(_) => false,
        };
        if !done {
            super::predict_lanes_by_batch(self, b, x, u, out, scratch);
        }
    }
    fn rollout_lanes(
        &self,
        b: usize,
        steps: usize,
        states: &mut [f64],
        controls: &[f64],
        scratch: &mut Vec<f64>,
    ) -> bool {
        match self {
            Learned::Ridge(m) => m.rollout_lanes(b, steps, states, controls, scratch),
            Learned::Rff(_) => false,
        }
    }
    fn fitted(&self) -> Option<Fitted<'_>> {
        Some(self.view())
    }
    fn bit_identical(&self, other: &dyn Model) -> bool {
        match (self, other.fitted()) {
            (Learned::Ridge(a), Some(Fitted::Ridge(b))) => a.same_parameters(b),
            (Learned::Rff(a), Some(Fitted::Rff(b))) => a.same_parameters(b),
            (Learned::Ridge(_) | Learned::Rff(_), _) => false,
        }
    }
}

//! One iteration of Alg. 1 (lines 4–9): roll the current model out along every training
//! segment, add the synthetic pairs that pass the two filters to D, refit. [`Dad::run_from`]
//! runs it beside the validation roll-out of the same model, which it does not need.

use std::sync::Arc;

use super::aggregate::Aggregate;
use super::rollouts::{Projection, Rollouts};
use super::{Dad, DadIteration, ErrorMetric};
use crate::data::PairSet;
use crate::learn::{Fit, Learner, Model};
use crate::rng::TrialRng;

/// What an iteration carries to the next: D, the fit and the buffers, and the settings the
/// filters and refits read.
pub(super) struct Iterate<'a> {
    pub dad: &'a Dad,
    pub learner: &'a dyn Learner,
    pub project: Projection<'a>,
    /// The learner's seed; `rng` draws the sub-samples.
    pub seed: u64,
    pub rng: &'a mut TrialRng,
    /// The sources' mean RMS power (the first filter's scale).
    pub power: f64,
    /// The training segments, prepared.
    pub rollouts: Rollouts,
    pub data: Aggregate,
    pub fit: Box<dyn Fit>,
    /// Whether the fit holds every pair of D (no sub-sample drawn), so far.
    pub fit_is_full: bool,
    /// The iteration's synthetic pairs (one buffer for all).
    pub new: PairSet,
}

/// How iteration n ended.
pub(super) enum Step {
    /// Refit n, to be evaluated (its record's errors still NaN).
    Refit(Arc<dyn Model>, DadIteration),
    /// The authors' last iteration: its pairs were added, its refit neither made nor
    /// evaluated.
    Unevaluated(DadIteration),
    /// The loop ends: the refit failed (or, in [`Dad::run_from`], no iteration is left).
    End,
}

impl Iterate<'_> {
    /// Iteration n (1…N) on `model`, refit n − 1. `taken`: that model's roll-out along the
    /// training segments when the validation already made it (validation on the training
    /// trajectories), taken over instead of recomputed.
    pub fn step(&mut self, n: usize, model: &dyn Model, taken: Option<&mut Rollouts>) -> Step {
        let dad = self.dad;
        let filter = dad.filter_error();
        // Alg. 1 lines 4–8: roll f̂ out along every training segment.
        match taken {
            Some(done) => std::mem::swap(&mut self.rollouts, done),
            None if filter == ErrorMetric::Offset => self.rollouts.run_offsets(model, self.project),
            None => self.rollouts.run_prepared(model, self.project),
        }
        let errors: Vec<f64> = (0..self.rollouts.count())
            .map(|k| match filter {
                ErrorMetric::Aligned => self.rollouts.aligned_error(k),
                ErrorMetric::Offset => self.rollouts.offset_error(k),
            })
            .collect();
        let finite: Vec<f64> = errors.iter().copied().filter(|e| e.is_finite()).collect();
        if finite.len() < errors.len() {
            crate::profile::DIVERGED.add(errors.len() - finite.len());
        }
        let rollout_err = if finite.is_empty() {
            0.0
        } else {
            finite.iter().sum::<f64>() / finite.len() as f64
        };
        // Alg. 1 lines 5–7: the synthetic pairs whose deviation passes both filters.
        let bounds = (
            dad.power_filter * self.power,
            dad.error_filter * rollout_err,
        );
        let generated = self
            .rollouts
            .set_pairs(dad.synthetic_from(), bounds, &mut self.new);
        let kept = self.new.len();
        self.data.add(&self.new);
        if let Some(sub) = self.data.subsampled(dad.max_pairs, self.rng) {
            self.data.replace(sub);
            self.fit_is_full = false;
        }
        let record = DadIteration {
            iteration: n,
            generated,
            kept,
            dataset_size: self.data.len(),
            validation_error: f64::NAN,
            validation_aligned_error: f64::NAN,
        };
        if n == dad.iterations && !dad.evaluate_last() {
            // The authors' last refit is never evaluated, so it is not made.
            return Step::Unevaluated(record);
        }
        // Line 9, refit: incremental while everything fits under the cap, else from a
        // sub-sample.
        if self.fit_is_full && self.data.len() <= dad.max_train_pairs {
            self.fit.add(&self.new);
        } else {
            self.fit_is_full = false;
            let sub = self
                .data
                .subsampled(dad.max_train_pairs, self.rng)
                .unwrap_or_else(|| self.data.whole());
            self.fit = match self.learner.start(&sub, self.seed) {
                Ok(f) => f,
                Err(_) => return Step::End,
            };
        }
        match self.fit.solve() {
            Ok(m) => Step::Refit(Arc::new(m), record),
            Err(_) => Step::End,
        }
    }
}

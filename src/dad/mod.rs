//! Data as Demonstrator for control (Alg. 1 of the paper), wrapping any [`Learner`].
//!
//! Line 1: D ← the one-step pairs ([x_t, u_t], x_{t+1}) of every training trajectory.
//! Lines 2–10: learn f̂_n from D; roll f̂_n out along each training trajectory (or each
//! segment of it, footnote 1) from its true x_0 with its recorded controls (Eq. 3); add the
//! synthetic pairs ([x̂_t, u_t], x_{t+1}) — with the delta parameterisation the target is
//! x_{t+1} − x̂_t — that pass the two error filters of the authors' code. Line 11: return
//! the model (the initial one included) with the lowest multi-step error on the validation
//! trajectories.
//!
//! Where the authors' code and the paper's text leave room, every choice is a key, and two
//! presets name the two algorithms this project runs ([`Preset`]): `authors`, the authors'
//! public implementation step by step (docs/method.md, "DaD, the authors' algorithm"), and `aligned`, this project's
//! variant (honest aligned errors, no duplicated t = 0 pairs, every refit a candidate).
//! [`Fitter`] is the one place that turns a data set into a plain or a DaD model, with the
//! one train/validation split rule; `dad run`, `dad fit` and the diagnosis all call it.

mod aggregate;
mod fitter;
mod rollouts;
mod step;

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::check::Invalid;
use crate::data::{PairSet, Trajectory};
use crate::learn::{FitError, Learner, Model};
use crate::rng::TrialRng;
use aggregate::Aggregate;
pub use fitter::{holdout_split, learner_seed, FitKind, Fitted, Fitter};
use rollouts::Rollouts;
pub use rollouts::{
    multistep_error, multistep_offset_error, rollout, trajectory_error, trajectory_offset_error,
    Projection,
};

/// Which trajectories pick the returned model (Alg. 1, line 11).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Validation {
    /// The training trajectories themselves (all collected data is used to fit).
    Train,
    /// A seeded share `validation_fraction` of the trajectories is held out of DaD's fit
    /// and used to select (the authors: half, scikit-learn's `ShuffleSplit`); the returned
    /// model is not refitted on all.
    Holdout,
}

/// Which training trajectories DaD rolls its model out along (`dad.sources`); the real
/// pairs of every training trajectory are fitted either way.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Sources {
    /// Every training trajectory (Alg. 1).
    #[default]
    All,
    /// Only those not driven by a learned policy (the initial data and the exploration
    /// roll-outs): closed-loop roll-outs of the DAgger policies give no synthetic pairs.
    Exploration,
}

/// How a model's multi-step error along a trajectory is measured (docs/method.md, "Multi-step errors").
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ErrorMetric {
    /// The authors': sqrt(mean over k = 0…T−1 of ‖x̂_k − x_{k+1}‖²), prediction and truth
    /// one step apart (x̂_0 = x_0).
    Offset,
    /// sqrt(mean over t = 1…T of ‖x_t − x̂_t‖²): the error of the predicted state itself.
    Aligned,
}

/// A named set of DaD's choices (`dad.preset`); explicit keys change single choices.
///
/// | key | `authors` | `aligned` |
/// |---|---|---|
/// | `filter_error` | `offset` | `aligned` |
/// | `selection_error` | `offset` | `aligned` |
/// | `synthetic_from` | 0 (the t = 0 pair duplicates the real one) | 1 |
/// | `evaluate_last` | false (the N-th refit is never a candidate) | true |
/// | `validation` | `holdout` (half) | `train` |
/// | `learner.ridge.penalty` | `raw` (scikit-learn) | `standardized` |
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// The authors' public implementation, exactly.
    #[default]
    Authors,
    /// This project's variant (the algorithm of `dad` before the presets).
    Aligned,
}

impl Preset {
    /// The metric of the second filter's threshold.
    pub fn filter_error(self) -> ErrorMetric {
        match self {
            Preset::Authors => ErrorMetric::Offset,
            Preset::Aligned => ErrorMetric::Aligned,
        }
    }
    /// The metric of model selection.
    pub fn selection_error(self) -> ErrorMetric {
        self.filter_error()
    }
    /// The first time step t of the synthetic pairs.
    pub fn synthetic_from(self) -> usize {
        match self {
            Preset::Authors => 0,
            Preset::Aligned => 1,
        }
    }
    /// Whether the N-th refit is evaluated (and so a candidate).
    pub fn evaluate_last(self) -> bool {
        self == Preset::Aligned
    }
    /// The selection set.
    pub fn validation(self) -> Validation {
        match self {
            Preset::Authors => Validation::Holdout,
            Preset::Aligned => Validation::Train,
        }
    }
    /// What the ridge learner's α penalises.
    pub fn ridge_penalty(self) -> crate::learn::ridge::Penalty {
        match self {
            Preset::Authors => crate::learn::ridge::Penalty::Raw,
            Preset::Aligned => crate::learn::ridge::Penalty::Standardized,
        }
    }
}

/// DaD parameters. Keys left out take the preset's value; [`Dad::resolve`] writes them in
/// (the resolved config printed by `dad validate` and saved with every result).
///
#[doc = include_str!("../keys/dad.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Dad {
    /// The named choices.
    pub preset: Preset,
    /// N.
    pub iterations: usize,
    /// First filter multiplier.
    pub power_filter: f64,
    /// Second filter multiplier.
    pub error_filter: f64,
    /// Metric of the second filter's roll-out error; `None` = the preset's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub filter_error: Option<ErrorMetric>,
    /// Metric of model selection; `None` = the preset's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub selection_error: Option<ErrorMetric>,
    /// First step of the synthetic pairs (0 or 1); `None` = the preset's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub synthetic_from: Option<usize>,
    /// Evaluate the N-th refit; `None` = the preset's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub evaluate_last: Option<bool>,
    /// Which trajectories give synthetic pairs.
    pub sources: Sources,
    /// Segment length for the roll-outs; 0 = whole trajectories.
    pub segment_length: usize,
    /// Model selection set; `None` = the preset's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub validation: Option<Validation>,
    /// Held-out share with `holdout`.
    pub validation_fraction: f64,
    /// Training-set cap.
    pub max_train_pairs: usize,
    /// Aggregated-set cap.
    pub max_pairs: usize,
}

crate::kind::keys!(Dad, "../keys/dad.md");

impl Default for Dad {
    fn default() -> Self {
        Self {
            preset: Preset::Authors,
            iterations: 25,
            power_filter: 1.0,
            error_filter: 1.5,
            filter_error: None,
            selection_error: None,
            synthetic_from: None,
            evaluate_last: None,
            sources: Sources::All,
            segment_length: 0,
            validation: None,
            validation_fraction: 0.5,
            max_train_pairs: 200_000,
            max_pairs: 900_000,
        }
    }
}

impl Dad {
    /// The metric of the second filter's threshold.
    pub fn filter_error(&self) -> ErrorMetric {
        self.filter_error.unwrap_or(self.preset.filter_error())
    }
    /// The metric of model selection.
    pub fn selection_error(&self) -> ErrorMetric {
        self.selection_error
            .unwrap_or(self.preset.selection_error())
    }
    /// The first step t of the synthetic pairs.
    pub fn synthetic_from(&self) -> usize {
        self.synthetic_from.unwrap_or(self.preset.synthetic_from())
    }
    /// Whether the N-th refit is a candidate.
    pub fn evaluate_last(&self) -> bool {
        self.evaluate_last.unwrap_or(self.preset.evaluate_last())
    }
    /// The selection set.
    pub fn validation(&self) -> Validation {
        self.validation.unwrap_or(self.preset.validation())
    }
    /// Writes the preset's value into every key left out, so the resolved config names each
    /// choice.
    pub fn resolve(&mut self) {
        self.filter_error = Some(self.filter_error());
        self.selection_error = Some(self.selection_error());
        self.synthetic_from = Some(self.synthetic_from());
        self.evaluate_last = Some(self.evaluate_last());
        self.validation = Some(self.validation());
    }

    /// Checks ranges.
    ///
    /// # Errors
    /// `(key, reason)` for the first invalid parameter.
    pub fn validate(&self) -> Result<(), Invalid> {
        use crate::check::*;
        positive("power_filter", self.power_filter)?;
        positive("error_filter", self.error_filter)?;
        if self.synthetic_from() > 1 {
            return Err(Invalid::new(
                "synthetic_from".into(),
                format!("must be 0 or 1 (got {})", self.synthetic_from()),
            ));
        }
        if !(self.validation_fraction > 0.0 && self.validation_fraction < 1.0) {
            return Err(Invalid::new(
                "validation_fraction".into(),
                format!("must be in (0, 1) (got {})", self.validation_fraction),
            ));
        }
        if self.max_train_pairs == 0 {
            return Err(Invalid::new(
                "max_train_pairs".into(),
                "must be >= 1".into(),
            ));
        }
        if self.max_pairs < self.max_train_pairs {
            return Err(Invalid::new(
                "max_pairs".into(),
                format!("must be >= max_train_pairs ({})", self.max_train_pairs),
            ));
        }
        Ok(())
    }
}

/// One DaD iteration's bookkeeping.
#[derive(Debug, Clone, PartialEq)]
pub struct DadIteration {
    /// Iteration n (0 = the initial model, no pairs added).
    pub iteration: usize,
    /// Synthetic pairs generated this iteration.
    pub generated: usize,
    /// Of those, pairs that passed both filters.
    pub kept: usize,
    /// Pairs in the aggregated set after this iteration.
    pub dataset_size: usize,
    /// This iteration's model's multi-step error on the validation trajectories, in the
    /// selection metric (`dad.selection_error`); NaN when the model is not a candidate
    /// (the N-th refit with `evaluate_last = false`).
    pub validation_error: f64,
    /// The same in the aligned metric (NaN when not evaluated).
    pub validation_aligned_error: f64,
}

/// The selected model and the per-iteration record.
pub struct DadResult {
    /// The model with the lowest validation error (Alg. 1, line 11).
    pub model: Arc<dyn Model>,
    /// Which iteration it came from (0 = the initial model).
    pub best_iteration: usize,
    /// Its validation error.
    pub validation_error: f64,
    /// One entry per iteration, the initial model first.
    pub iterations: Vec<DadIteration>,
    /// The initial model (iteration 0) when it was fitted on every training pair, i.e. is
    /// the learner's plain fit on the training trajectories bit for bit; `None` when DaD
    /// fitted it on a sub-sample (`max_train_pairs`).
    pub plain_initial: Option<Arc<dyn Model>>,
}

impl Dad {
    /// Runs Alg. 1 with `learner` on `train`, selecting on `validation` (which may be the
    /// same trajectories). `rng` drives the seeded sub-sampling; `seed` goes to the learner.
    ///
    /// In the authors' order: iteration n (1…N) rolls out the model of refit n − 1, adds
    /// its filtered synthetic pairs and refits; refit n is evaluated on `validation` when
    /// n < N or `evaluate_last`. The returned model is the first strict minimum of the
    /// selection error over the evaluated refits (0 = the initial model).
    ///
    /// # Errors
    /// [`FitError`] when the initial fit fails. A later iteration whose fit fails ends the
    /// loop; the best model so far is returned.
    pub fn run(
        &self,
        learner: &dyn Learner,
        train: &[Trajectory],
        validation: &[Trajectory],
        project: Projection<'_>,
        seed: u64,
        rng: &mut TrialRng,
    ) -> Result<DadResult, FitError> {
        self.run_from(learner, train, None, validation, project, seed, rng)
    }

    /// [`Dad::run`] where only the training trajectories with `synthetic[i]` true (all of
    /// them for `None`) are rolled out for synthetic pairs, their RMS power and roll-out
    /// error set the filters; every training trajectory's real pairs are fitted.
    ///
    /// # Errors
    /// As [`Dad::run`].
    #[allow(clippy::too_many_arguments)]
    pub fn run_from(
        &self,
        learner: &dyn Learner,
        train: &[Trajectory],
        synthetic: Option<&[bool]>,
        validation: &[Trajectory],
        project: Projection<'_>,
        seed: u64,
        rng: &mut TrialRng,
    ) -> Result<DadResult, FitError> {
        let first = train.first().ok_or(FitError::Empty)?;
        let (n_x, n_u) = (
            first.states.first().map_or(0, <[f64]>::len),
            first.controls.first().map_or(0, <[f64]>::len),
        );
        let selection_metric = self.selection_error();
        let chosen_sources: Vec<Trajectory>;
        let sources: &[Trajectory] = match synthetic {
            None => train,
            Some(mask) => {
                chosen_sources = train
                    .iter()
                    .zip(mask)
                    .filter(|(_, keep)| **keep)
                    .map(|(t, _)| t.clone())
                    .collect();
                &chosen_sources
            }
        };
        let split: Vec<Trajectory>;
        let segments: &[Trajectory] = if self.segment_length == 0 {
            sources
        } else {
            split = sources
                .iter()
                .flat_map(|t| t.segments(self.segment_length))
                .collect();
            &split
        };
        // At most one synthetic pair per training step and iteration.
        let per_iteration: usize = segments.iter().map(Trajectory::len).sum();
        let data = Aggregate::new(
            PairSet::from_trajectories(n_x, n_u, train),
            per_iteration.saturating_mul(self.iterations),
            self.max_pairs.min(self.max_train_pairs),
        );
        let fit = match data.subsampled(self.max_train_pairs, rng) {
            Some(sub) => learner.start(&sub, seed)?,
            None => learner.start(data.first(), seed)?,
        };
        let model: Arc<dyn Model> = Arc::new(fit.solve()?);
        let fit_is_full = data.len() <= self.max_train_pairs;
        let plain_initial = fit_is_full.then(|| model.clone());
        let mut val_buf = Rollouts::default();
        val_buf.prepare(n_x, n_u, validation);
        let chosen = |(offset, aligned): (f64, f64)| match selection_metric {
            ErrorMetric::Aligned => aligned,
            ErrorMetric::Offset => offset,
        };
        let mut rollouts = Rollouts::default();
        rollouts.prepare(n_x, n_u, segments);
        let mut current = (
            model,
            DadIteration {
                iteration: 0,
                generated: 0,
                kept: 0,
                dataset_size: data.len(),
                validation_error: f64::NAN,
                validation_aligned_error: f64::NAN,
            },
        );
        let mut it = step::Iterate {
            dad: self,
            learner,
            project,
            seed,
            rng,
            power: sources.iter().map(Trajectory::rms_power).sum::<f64>()
                / sources.len().max(1) as f64,
            rollouts,
            data,
            fit,
            fit_is_full,
            new: PairSet::new(n_x, n_u),
        };
        // With validation on the training trajectories themselves (whole ones, every one a
        // source) the validation roll-out of a model is the next iteration's training
        // roll-out of it: the same model, trajectories and projection. It is taken over
        // rather than recomputed.
        let same_set = std::ptr::eq(validation, segments) && !validation.is_empty();
        let mut iterations = Vec::new();
        let mut best: Option<(Arc<dyn Model>, usize, f64)> = None;
        for n in 1.. {
            // Refit n − 1's validation errors, then iteration n (which takes the validation
            // roll-out over when it runs on the training trajectories).
            let m = current.0.as_ref();
            let errors = val_buf.mean_errors(m, project);
            let step = if n > self.iterations {
                step::Step::End
            } else {
                it.step(n, m, same_set.then_some(&mut val_buf))
            };
            // Line 11: the first strict minimum of the selection error.
            let (record, err) = (&mut current.1, chosen(errors));
            (record.validation_error, record.validation_aligned_error) = (err, errors.1);
            iterations.push(record.clone());
            if best.as_ref().is_none_or(|b| err < b.2) {
                best = Some((current.0.clone(), record.iteration, err));
            }
            match step {
                step::Step::Refit(model, record) => current = (model, record),
                step::Step::Unevaluated(record) => {
                    iterations.push(record);
                    break;
                }
                step::Step::End => break,
            }
        }
        let best = best.unwrap_or((current.0, 0, f64::NAN));
        Ok(DadResult {
            model: best.0,
            best_iteration: best.1,
            validation_error: best.2,
            iterations,
            plain_initial,
        })
    }
}

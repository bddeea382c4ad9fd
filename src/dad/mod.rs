//! Data as Demonstrator for control (Alg. 1 of the paper), wrapping any [`Learner`].
//!
//! Line 1: D ← the one-step pairs ([x_t, u_t], x_{t+1}) of every training trajectory.
//! Lines 2–10: learn f̂_n from D; roll f̂_n out along each training trajectory (or each
//! segment of it, footnote 1) from its true x_0 with its recorded controls (Eq. 3); add the
//! synthetic pairs ([x̂_t, u_t], x_{t+1}) — with the delta parameterisation the target is
//! x_{t+1} − x̂_t — that pass the two error filters of the authors' code. Line 11: return
//! the model (the initial one included) with the lowest multi-step error on the validation
//! trajectories.

mod rollouts;

use std::sync::Arc;

use rand::seq::index::sample;
use serde::{Deserialize, Serialize};

use crate::data::{values, PairSet, Trajectory};
use crate::learn::{FitError, Learner, Model};
use crate::rng::TrialRng;
use rollouts::Rollouts;
pub use rollouts::{multistep_error, no_projection, rollout, trajectory_error, Projection};

/// Which trajectories pick the returned model (Alg. 1, line 11).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Validation {
    /// The training trajectories themselves (all collected data is used to fit).
    Train,
    /// A seeded fraction of the trajectories is held out of DaD's fit and used to select.
    Holdout,
}

/// DaD parameters.
///
/// | name | default (the authors') | meaning | valid range |
/// |---|---|---|---|
/// | `iterations` | 25 | N, DaD iterations | ≥ 0 |
/// | `power_filter` | 1.0 | keep a pair only if ‖x_{t+1} − x̂_t‖ < this × mean RMS power of the training trajectories | > 0 |
/// | `error_filter` | 1.5 | … and < this × mean RMS roll-out error of the current model on them | > 0 |
/// | `segment_length` | 0 | roll out along segments of this many steps (footnote 1); 0 = whole trajectories | ≥ 0 |
/// | `validation` | "train" | `train` or `holdout` (see [`Validation`]) | |
/// | `validation_fraction` | 0.5 | share of trajectories held out with `holdout` | (0, 1) |
/// | `max_train_pairs` | 200000 | fit on a seeded uniform subsample of at most this many pairs | ≥ 1 |
/// | `max_pairs` | 900000 | cap on the aggregated set (seeded uniform subsample) | ≥ max_train_pairs |
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Dad {
    /// N.
    pub iterations: usize,
    /// First filter multiplier.
    pub power_filter: f64,
    /// Second filter multiplier.
    pub error_filter: f64,
    /// Segment length for the roll-outs; 0 = whole trajectories.
    pub segment_length: usize,
    /// Model selection set.
    pub validation: Validation,
    /// Held-out share with `holdout`.
    pub validation_fraction: f64,
    /// Training-set cap.
    pub max_train_pairs: usize,
    /// Aggregated-set cap.
    pub max_pairs: usize,
}

impl Default for Dad {
    fn default() -> Self {
        Self {
            iterations: 25,
            power_filter: 1.0,
            error_filter: 1.5,
            segment_length: 0,
            validation: Validation::Train,
            validation_fraction: 0.5,
            max_train_pairs: 200_000,
            max_pairs: 900_000,
        }
    }
}

impl Dad {
    /// Checks ranges.
    ///
    /// # Errors
    /// `(key, reason)` for the first invalid parameter.
    pub fn validate(&self) -> Result<(), (String, String)> {
        use crate::config::check::*;
        positive("power_filter", self.power_filter)?;
        positive("error_filter", self.error_filter)?;
        if !(self.validation_fraction > 0.0 && self.validation_fraction < 1.0) {
            return Err((
                "validation_fraction".into(),
                format!("must be in (0, 1) (got {})", self.validation_fraction),
            ));
        }
        if self.max_train_pairs == 0 {
            return Err(("max_train_pairs".into(), "must be >= 1".into()));
        }
        if self.max_pairs < self.max_train_pairs {
            return Err((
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
    /// Multi-step error of this iteration's model on the validation trajectories.
    pub validation_error: f64,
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
}

impl Dad {
    /// Runs Alg. 1 with `learner` on `train`, selecting on `validation` (which may be the
    /// same trajectories). `rng` drives the seeded sub-sampling; `seed` goes to the learner.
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
        let first = train.first().ok_or(FitError::Empty)?;
        let (n_x, n_u) = (
            first.states[0].nrows(),
            first.controls.first().map_or(0, |u| u.nrows()),
        );
        let mut data = PairSet::from_trajectories(n_x, n_u, train);
        let subsampled = |d: &PairSet, cap: usize, rng: &mut TrialRng| -> Option<PairSet> {
            (d.len() > cap).then(|| {
                let mut rows = sample(rng, d.len(), cap).into_vec();
                rows.sort_unstable();
                d.select(&rows)
            })
        };
        let mut fit = match subsampled(&data, self.max_train_pairs, rng) {
            Some(sub) => learner.start(&sub, seed)?,
            None => learner.start(&data, seed)?,
        };
        let mut model: Arc<dyn Model> = fit.solve()?.into();
        let mut val_buf = Rollouts::default();
        let err0 = val_buf.multistep_error(model.as_ref(), validation, project);
        let mut iterations = vec![DadIteration {
            iteration: 0,
            generated: 0,
            kept: 0,
            dataset_size: data.len(),
            validation_error: err0,
        }];
        let split: Vec<Trajectory>;
        let segments: &[Trajectory] = if self.segment_length == 0 {
            train
        } else {
            split = train
                .iter()
                .flat_map(|t| t.segments(self.segment_length))
                .collect();
            &split
        };
        let power = train.iter().map(Trajectory::rms_power).sum::<f64>() / train.len() as f64;
        let mut best: (Arc<dyn Model>, usize, f64) = (model.clone(), 0, err0);
        let mut fit_is_full = data.len() <= self.max_train_pairs;
        let mut rollouts = Rollouts::default();
        // At most one synthetic pair per training step and iteration: reserve it once rather
        // than growing (and copying) the aggregated set every iteration.
        let per_iteration: usize = segments.iter().map(Trajectory::len).sum();
        data.reserve(
            (per_iteration * self.iterations).min(self.max_pairs.saturating_sub(data.len())),
        );
        for n in 1..=self.iterations {
            // Alg. 1 lines 4–8: roll f̂ out along every training segment.
            rollouts.run(model.as_ref(), segments, project);
            let errors: Vec<f64> = segments
                .iter()
                .enumerate()
                .map(|(k, s)| rollouts.aligned_error(k, s))
                .collect();
            let finite: Vec<f64> = errors.iter().copied().filter(|e| e.is_finite()).collect();
            let rollout_err = if finite.is_empty() {
                0.0
            } else {
                finite.iter().sum::<f64>() / finite.len() as f64
            };
            let mut new = PairSet::new(n_x, n_u);
            new.reserve(per_iteration);
            let mut generated = 0;
            for (k, s) in segments.iter().enumerate() {
                for t in 1..rollouts.len(k).min(s.len()) {
                    generated += 1;
                    let (xh, next) = (rollouts.state(k, t), values(&s.states[t + 1]));
                    let dev = rollouts::squared_distance(next, xh).sqrt();
                    if dev.is_finite()
                        && dev < self.power_filter * power
                        && dev < self.error_filter * rollout_err
                    {
                        new.push_values(xh, values(&s.controls[t]), next);
                    }
                }
            }
            let kept = new.len();
            data.extend(&new);
            if let Some(sub) = subsampled(&data, self.max_pairs, rng) {
                data = sub;
                fit_is_full = false;
            }
            // Refit: incremental while everything fits under the cap, else from a subsample.
            if fit_is_full && data.len() <= self.max_train_pairs {
                fit.add(&new);
            } else {
                fit_is_full = false;
                let sub =
                    subsampled(&data, self.max_train_pairs, rng).unwrap_or_else(|| data.clone());
                fit = match learner.start(&sub, seed) {
                    Ok(f) => f,
                    Err(_) => break,
                };
            }
            model = match fit.solve() {
                Ok(m) => m.into(),
                Err(_) => break,
            };
            let err = val_buf.multistep_error(model.as_ref(), validation, project);
            iterations.push(DadIteration {
                iteration: n,
                generated,
                kept,
                dataset_size: data.len(),
                validation_error: err,
            });
            if err < best.2 {
                best = (model.clone(), n, err);
            }
        }
        Ok(DadResult {
            model: best.0,
            best_iteration: best.1,
            validation_error: best.2,
            iterations,
        })
    }
}

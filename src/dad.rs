//! Data as Demonstrator for control (Alg. 1 of the paper), wrapping any [`Learner`].
//!
//! Line 1: D ← the one-step pairs ([x_t, u_t], x_{t+1}) of every training trajectory.
//! Lines 2–10: learn f̂_n from D; roll f̂_n out along each training trajectory (or each
//! segment of it, footnote 1) from its true x_0 with its recorded controls (Eq. 3); add the
//! synthetic pairs ([x̂_t, u_t], x_{t+1}) — with the delta parameterisation the target is
//! x_{t+1} − x̂_t — that pass the two error filters of the authors' code. Line 11: return
//! the model (the initial one included) with the lowest multi-step error on the validation
//! trajectories.

use std::sync::Arc;

use faer::Col;
use rand::seq::index::sample;
use serde::{Deserialize, Serialize};

use crate::data::{PairSet, Trajectory};
use crate::learn::{FitError, Learner, Model};
use crate::rng::TrialRng;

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

/// Maps a predicted state back onto the state manifold (e.g. quaternion renormalisation).
pub type Projection<'a> = &'a (dyn Fn(&mut Col<f64>) + Sync);

/// Eq. 3 with projection: x̂_0 = x_0, x̂_{t+1} = project(f̂(x̂_t, u_t)). Stops after the
/// first non-finite prediction.
pub fn rollout(
    model: &dyn Model,
    x0: &Col<f64>,
    us: &[Col<f64>],
    project: Projection<'_>,
) -> Vec<Col<f64>> {
    let mut buf = RolloutBuffer::default();
    buf.run(model, x0, us, project);
    buf.states.truncate(buf.len);
    buf.states
}

/// Roll-out states reused from one roll-out to the next, so DaD's repeated roll-outs and
/// error evaluations allocate nothing once warm (allocation dominated its run time).
#[derive(Default)]
struct RolloutBuffer {
    /// x̂_0, x̂_1, …; the first `len` belong to the last roll-out.
    states: Vec<Col<f64>>,
    /// Length of the last roll-out.
    len: usize,
}

impl RolloutBuffer {
    /// [`rollout`] into the buffer: afterwards `states[..len]` is the roll-out.
    fn run(&mut self, model: &dyn Model, x0: &Col<f64>, us: &[Col<f64>], project: Projection<'_>) {
        let n = x0.nrows();
        if self.states.first().is_some_and(|x| x.nrows() != n) {
            self.states.clear();
        }
        if self.states.len() < us.len() + 1 {
            self.states.resize(us.len() + 1, Col::zeros(n));
        }
        self.states[0].copy_from(x0);
        self.len = 1;
        for (t, u) in us.iter().enumerate() {
            let (done, rest) = self.states.split_at_mut(t + 1);
            let next = &mut rest[0];
            model.predict_to(done[t].as_ref(), u.as_ref(), next.as_mut());
            project(next);
            self.len += 1;
            if !next.iter().all(|v| v.is_finite()) {
                break;
            }
        }
    }

    /// ‖a − b‖², summed in coordinate order (a plain loop: for the few coordinates of a
    /// state, faer's SIMD reductions cost more in dispatch than in arithmetic).
    fn squared_distance(a: &Col<f64>, b: &Col<f64>) -> f64 {
        a.iter().zip(b.iter()).map(|(p, q)| (p - q) * (p - q)).sum()
    }

    /// The aligned error of the last roll-out against `tr` (see [`trajectory_error`]).
    fn aligned_error(&mut self, tr: &Trajectory) -> f64 {
        if self.len < tr.states.len() {
            return f64::INFINITY;
        }
        let states = &self.states;
        let s: f64 = (1..tr.states.len())
            .map(|t| Self::squared_distance(&tr.states[t], &states[t]))
            .sum();
        let e = (s / tr.len().max(1) as f64).sqrt();
        if e.is_finite() {
            e
        } else {
            f64::INFINITY
        }
    }

    /// [`trajectory_error`] with this buffer.
    fn trajectory_error(
        &mut self,
        model: &dyn Model,
        tr: &Trajectory,
        project: Projection<'_>,
    ) -> f64 {
        if tr.is_empty() {
            return 0.0;
        }
        self.run(model, &tr.states[0], &tr.controls, project);
        self.aligned_error(tr)
    }

    /// [`multistep_error`] with this buffer.
    fn multistep_error(
        &mut self,
        model: &dyn Model,
        trajectories: &[Trajectory],
        project: Projection<'_>,
    ) -> f64 {
        if trajectories.is_empty() {
            return f64::NAN;
        }
        trajectories
            .iter()
            .map(|t| self.trajectory_error(model, t, project))
            .sum::<f64>()
            / trajectories.len() as f64
    }
}

/// Multi-step error of one trajectory: sqrt(mean over t = 1..T of ‖x_t − x̂_t‖²), x̂ rolled
/// out from the true x_0 with the recorded controls (the aligned form of REFERENCES.md).
/// Infinite when the roll-out diverges.
pub fn trajectory_error(model: &dyn Model, tr: &Trajectory, project: Projection<'_>) -> f64 {
    RolloutBuffer::default().trajectory_error(model, tr, project)
}

/// Mean of [`trajectory_error`] over `trajectories`.
pub fn multistep_error(
    model: &dyn Model,
    trajectories: &[Trajectory],
    project: Projection<'_>,
) -> f64 {
    RolloutBuffer::default().multistep_error(model, trajectories, project)
}

/// The identity projection.
pub fn no_projection(_x: &mut Col<f64>) {}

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
        let mut val_buf = RolloutBuffer::default();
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
        let mut rollouts: Vec<RolloutBuffer> =
            segments.iter().map(|_| RolloutBuffer::default()).collect();
        // At most one synthetic pair per training step and iteration: reserve it once rather
        // than growing (and copying) the aggregated set every iteration.
        let per_iteration: usize = segments.iter().map(Trajectory::len).sum();
        data.reserve(
            (per_iteration * self.iterations).min(self.max_pairs.saturating_sub(data.len())),
        );
        for n in 1..=self.iterations {
            // Alg. 1 lines 4–8: roll f̂ out along every training segment.
            let errors: Vec<f64> = segments
                .iter()
                .zip(rollouts.iter_mut())
                .map(|(s, buf)| {
                    buf.run(model.as_ref(), &s.states[0], &s.controls, project);
                    buf.aligned_error(s)
                })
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
            for (s, buf) in segments.iter().zip(rollouts.iter_mut()) {
                let pred = &buf.states[..buf.len];
                for (t, xh) in pred.iter().enumerate().take(s.len()).skip(1) {
                    generated += 1;
                    let dev = RolloutBuffer::squared_distance(&s.states[t + 1], xh).sqrt();
                    if dev.is_finite()
                        && dev < self.power_filter * power
                        && dev < self.error_filter * rollout_err
                    {
                        new.push(xh, &s.controls[t], &s.states[t + 1]);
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

//! The one fitting path: a data set of trajectories in, a model out — plain (the learner on
//! the one-step pairs), plain on DaD's training half (the null control of the split), or
//! DaD (Alg. 1) — with the one rule that splits trajectories into DaD's training and
//! validation sets. `dad run` (each DAgger iteration), `dad fit` and the diagnosis call it.

use std::sync::Arc;

use super::{Dad, DadResult, Projection, Sources, Validation};
use crate::data::{PairSet, Trajectory};
use crate::learn::{FitError, Learner, Model};
use crate::rng::TrialRng;

/// What to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FitKind {
    /// The learner on every trajectory's one-step pairs (`dagger`).
    Plain,
    /// The learner on DaD's training share only, split as [`FitKind::Dad`] splits
    /// (`dagger_half`): DaD with zero iterations, so a gain of the split alone shows.
    PlainSplit,
    /// Alg. 1 on the training share, selecting on the validation share (`dagger+dad`).
    Dad,
}

/// A fitted model and where it came from.
pub struct Fitted {
    /// The model to use.
    pub model: Arc<dyn Model>,
    /// Indices of the trajectories the learner saw (all of them for [`FitKind::Plain`]).
    pub train: Vec<usize>,
    /// Indices of the trajectories held out of the learner's fit, on which DaD selects
    /// (empty for [`FitKind::Plain`]).
    pub validation: Vec<usize>,
    /// Alg. 1's record, for [`FitKind::Dad`].
    pub dad: Option<DadResult>,
}

/// The learner's seed (RFF features) at DAgger iteration `k` of `trial`: the same for every
/// method, so they draw the same features from the same data.
pub fn learner_seed(seed: u64, trial: u32, k: usize) -> u64 {
    seed ^ ((trial as u64) << 32) ^ (k as u64).wrapping_mul(0x9e37_79b9)
}

/// `validation = "holdout"`: of `n` trajectories, round(n · `fraction`) drawn from `rng`
/// (at least one, and at least one left to train on) validate; the rest train. With
/// `fraction` = 0.5 that is scikit-learn's `ShuffleSplit(train_size=0.5)`: ⌊n/2⌋ train.
/// Fewer than two trajectories: all of them do both. Returns (train, validation) indices,
/// each ascending.
pub fn holdout_split(n: usize, fraction: f64, rng: &mut TrialRng) -> (Vec<usize>, Vec<usize>) {
    if n < 2 {
        return ((0..n).collect(), (0..n).collect());
    }
    let k = ((n as f64 * fraction).round() as usize).clamp(1, n - 1);
    let mut held = rand::seq::index::sample(rng, n, k).into_vec();
    held.sort_unstable();
    let train = (0..n).filter(|i| held.binary_search(i).is_err()).collect();
    (train, held)
}

/// A learner, DaD's settings and the state projection: everything a fit needs but data.
pub struct Fitter<'a> {
    /// The learner.
    pub learner: &'a dyn Learner,
    /// Alg. 1's settings (and the split rule: `validation`, `validation_fraction`).
    pub dad: &'a Dad,
    /// Applied to every predicted state of DaD's roll-outs.
    pub project: Projection<'a>,
}

impl Dad {
    /// DaD's (train, validation) split of `n` trajectories, the one split rule: all of them
    /// twice with `validation = "train"`, else [`holdout_split`] drawn from `rng`.
    pub fn split(&self, n: usize, rng: &mut TrialRng) -> (Vec<usize>, Vec<usize>) {
        match self.validation() {
            Validation::Train => ((0..n).collect(), (0..n).collect()),
            Validation::Holdout => holdout_split(n, self.validation_fraction, rng),
        }
    }
}

impl Fitter<'_> {
    /// Fits `kind` on `trajectories`: splits them ([`Dad::split`], for the kinds that
    /// split) with `rng`, which then drives DaD's sub-sampling; `seed` goes to the learner.
    ///
    /// # Errors
    /// [`FitError`] when the learner fails on the (initial) training pairs.
    pub fn fit(
        &self,
        kind: FitKind,
        trajectories: &[Trajectory],
        seed: u64,
        rng: &mut TrialRng,
    ) -> Result<Fitted, FitError> {
        self.fit_labelled(kind, trajectories, None, seed, rng)
    }

    /// [`Fitter::fit`] with `closed_loop[i]` true for the trajectories a learned policy
    /// drove; with `dad.sources = "exploration"` DaD draws no synthetic pairs from them.
    ///
    /// # Errors
    /// As [`Fitter::fit`].
    pub fn fit_labelled(
        &self,
        kind: FitKind,
        trajectories: &[Trajectory],
        closed_loop: Option<&[bool]>,
        seed: u64,
        rng: &mut TrialRng,
    ) -> Result<Fitted, FitError> {
        let n = trajectories.len();
        if kind == FitKind::Plain {
            let model = self.plain(trajectories, seed)?;
            return Ok(Fitted {
                model,
                train: (0..n).collect(),
                validation: Vec::new(),
                dad: None,
            });
        }
        let (train, validation) = self.dad.split(n, rng);
        let synthetic: Option<Vec<bool>> = match (self.dad.sources, closed_loop) {
            (Sources::Exploration, Some(labels)) => {
                Some(train.iter().map(|&i| !labels[i]).collect())
            }
            _ => None,
        };
        if train.len() == n {
            // Nothing held out: no copies.
            return self.fit_split_from(
                kind,
                trajectories,
                synthetic.as_deref(),
                trajectories,
                seed,
                rng,
            );
        }
        let pick = |idx: &[usize]| -> Vec<Trajectory> {
            idx.iter().map(|&i| trajectories[i].clone()).collect()
        };
        let (tr, va) = (pick(&train), pick(&validation));
        let mut fitted = self.fit_split_from(kind, &tr, synthetic.as_deref(), &va, seed, rng)?;
        (fitted.train, fitted.validation) = (train, validation);
        Ok(fitted)
    }

    /// Fits `kind` with DaD's training and validation sets given (`dad fit` with
    /// trajectories marked `validation`): [`FitKind::Plain`] and [`FitKind::PlainSplit`]
    /// both fit `train`. Indices in the result are into `train` and `validation`.
    ///
    /// # Errors
    /// As [`Fitter::fit`].
    pub fn fit_split(
        &self,
        kind: FitKind,
        train: &[Trajectory],
        validation: &[Trajectory],
        seed: u64,
        rng: &mut TrialRng,
    ) -> Result<Fitted, FitError> {
        self.fit_split_from(kind, train, None, validation, seed, rng)
    }

    /// [`Fitter::fit_split`] with DaD's synthetic pairs from the training trajectories
    /// marked in `synthetic` only (all for `None`).
    fn fit_split_from(
        &self,
        kind: FitKind,
        train: &[Trajectory],
        synthetic: Option<&[bool]>,
        validation: &[Trajectory],
        seed: u64,
        rng: &mut TrialRng,
    ) -> Result<Fitted, FitError> {
        let (model, dad) = match kind {
            FitKind::Plain | FitKind::PlainSplit => (self.plain(train, seed)?, None),
            FitKind::Dad => {
                let r = self.dad.run_from(
                    self.learner,
                    train,
                    synthetic,
                    validation,
                    self.project,
                    seed,
                    rng,
                )?;
                (r.model.clone(), Some(r))
            }
        };
        let validation = if kind == FitKind::Plain {
            Vec::new()
        } else {
            (0..validation.len()).collect()
        };
        Ok(Fitted {
            model,
            train: (0..train.len()).collect(),
            validation,
            dad,
        })
    }

    /// The learner on the one-step pairs of `trajectories` (Alg. 1, line 2).
    ///
    /// # Errors
    /// [`FitError`] from the learner.
    pub fn plain(
        &self,
        trajectories: &[Trajectory],
        seed: u64,
    ) -> Result<Arc<dyn Model>, FitError> {
        let first = trajectories.first().ok_or(FitError::Empty)?;
        let (n_x, n_u) = (
            first.states.first().map_or(0, <[f64]>::len),
            first.controls.first().map_or(0, <[f64]>::len),
        );
        let pairs = PairSet::from_trajectories(n_x, n_u, trajectories);
        Ok(self.learner.fit(&pairs, seed)?.into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::Series;
    use crate::rng::{stream, Purpose};

    /// `n` trajectories of 6 steps of a damped linear system under seeded random controls.
    fn trajectories(n: usize) -> Vec<Trajectory> {
        use faer::Col;
        use rand::Rng;
        let mut rng = stream(5, 0, Purpose::Test, 0);
        (0..n)
            .map(|_| {
                let mut x = Col::from_fn(2, |_| rng.random_range(-1.0..1.0));
                let mut tr = Trajectory {
                    states: std::iter::once(x.clone()).collect(),
                    controls: Series::new(1),
                };
                for _ in 0..6 {
                    let u = Col::from_fn(1, |_| rng.random_range(-1.0..1.0));
                    x = Col::from_fn(2, |i| 0.9 * x[i] + 0.1 * u[0] * (i as f64 + 1.0));
                    tr.states.push_col(x.as_ref());
                    tr.controls.push_col(u.as_ref());
                }
                tr
            })
            .collect()
    }

    #[test]
    fn validation_key_decides_what_the_split_kinds_train_on() {
        let data = trajectories(7);
        let ridge = crate::learn::ridge::Ridge::default();
        let predict = |f: &Fitted| {
            let (x, u) = (
                faer::Col::from_fn(2, |i| 0.3 - i as f64),
                faer::Col::zeros(1),
            );
            f.model.predict(x.as_ref(), u.as_ref())
        };
        let fit = |dad: &Dad, kind: FitKind| {
            let fitter = Fitter {
                learner: &ridge,
                dad,
                project: None,
            };
            let mut rng = stream(0, 0, Purpose::Dad, 0);
            fitter.fit(kind, &data, 0, &mut rng).unwrap()
        };
        let train = Dad {
            validation: Some(Validation::Train),
            iterations: 2,
            ..Dad::default()
        };
        let holdout = Dad {
            validation: Some(Validation::Holdout),
            ..train.clone()
        };
        // With `train` the null control is `dagger` itself.
        let plain = fit(&train, FitKind::Plain);
        let same = fit(&train, FitKind::PlainSplit);
        assert_eq!(predict(&plain), predict(&same));
        assert_eq!(same.train.len(), 7);
        // With `holdout` it fits ⌊7/2⌋ = 3 trajectories, and DaD the same 3, selecting on
        // the other 4 (the same draw: the same stream).
        let half = fit(&holdout, FitKind::PlainSplit);
        assert_eq!((half.train.len(), half.validation.len()), (3, 4));
        assert_ne!(predict(&plain), predict(&half));
        let dad = fit(&holdout, FitKind::Dad);
        assert_eq!(
            (dad.train.clone(), dad.validation.len()),
            (half.train.clone(), 4)
        );
        let r = dad.dad.as_ref().unwrap();
        assert_eq!(r.iterations[0].dataset_size, 3 * 6);
        // DaD's initial model is the null control's model.
        let zero = Dad {
            iterations: 0,
            ..holdout.clone()
        };
        assert_eq!(predict(&fit(&zero, FitKind::Dad)), predict(&half));
    }

    #[test]
    fn exploration_sources_draw_no_pairs_from_closed_loop_trajectories() {
        let data = trajectories(6);
        let ridge = crate::learn::ridge::Ridge::default();
        let kept = |sources: Sources, closed: &[bool]| {
            let dad = Dad {
                sources,
                iterations: 3,
                validation: Some(Validation::Train),
                ..Dad::default()
            };
            let fitter = Fitter {
                learner: &ridge,
                dad: &dad,
                project: None,
            };
            let mut rng = stream(0, 0, Purpose::Dad, 0);
            let f = fitter
                .fit_labelled(FitKind::Dad, &data, Some(closed), 0, &mut rng)
                .unwrap();
            let r = f.dad.unwrap();
            r.iterations.iter().map(|i| i.generated).collect::<Vec<_>>()
        };
        let all_closed = [true; 6];
        let half_closed = [true, false, true, false, true, false];
        // Authors' preset: a pair per step from t = 0, 6 steps per trajectory.
        assert_eq!(kept(Sources::All, &all_closed), vec![0, 36, 36, 36]);
        assert_eq!(kept(Sources::Exploration, &all_closed), vec![0, 0, 0, 0]);
        assert_eq!(
            kept(Sources::Exploration, &half_closed),
            vec![0, 18, 18, 18]
        );
    }

    #[test]
    fn holdout_split_halves_as_shuffle_split_and_partitions() {
        for n in [2, 3, 7, 10, 25] {
            let mut rng = stream(3, 1, Purpose::Dad, 0);
            let (train, val) = holdout_split(n, 0.5, &mut rng);
            assert_eq!(train.len(), n / 2, "n = {n}");
            let mut all: Vec<usize> = train.iter().chain(&val).copied().collect();
            all.sort_unstable();
            assert_eq!(all, (0..n).collect::<Vec<_>>());
        }
        let mut rng = stream(3, 1, Purpose::Dad, 0);
        assert_eq!(holdout_split(1, 0.5, &mut rng), (vec![0], vec![0]));
    }

    #[test]
    fn validation_on_the_training_set_reuses_its_rollouts_with_the_same_bits() {
        // The linear system with a nonlinear wobble, so the linear model errs and DaD keeps
        // pairs.
        let mut data = trajectories(7);
        for tr in &mut data {
            for x in tr.states.iter_mut() {
                x[0] += 0.3 * (3.0 * x[1]).sin();
            }
        }
        let copy = data.clone();
        let ridge = crate::learn::ridge::Ridge::default();
        for preset in [super::super::Preset::Authors, super::super::Preset::Aligned] {
            let dad = Dad {
                preset,
                validation: Some(Validation::Train),
                iterations: 4,
                ..Dad::default()
            };
            let run = |validation: &[Trajectory]| {
                let mut rng = stream(0, 0, Purpose::Dad, 0);
                let p = None;
                dad.run(&ridge, &data, validation, p, 0, &mut rng).unwrap()
            };
            // The same slice: the validation roll-outs are taken over; a copy: recomputed.
            let (shared, alone) = (run(&data), run(&copy));
            let key = |r: &DadResult| {
                let its: Vec<_> = r
                    .iterations
                    .iter()
                    .map(|i| {
                        let e = (i.validation_error, i.validation_aligned_error);
                        (i.kept, i.dataset_size, e.0.to_bits(), e.1.to_bits())
                    })
                    .collect();
                (r.best_iteration, r.validation_error.to_bits(), its)
            };
            assert_eq!(key(&shared), key(&alone), "{preset:?}");
            assert!(shared.iterations.iter().any(|i| i.kept > 0));
        }
    }
}

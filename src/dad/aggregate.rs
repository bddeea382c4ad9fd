//! DaD's aggregated data set D (Alg. 1, lines 1 and 7): the real pairs, then each
//! iteration's synthetic ones. Its rows are read only to sub-sample it (`max_pairs`,
//! `max_train_pairs`); every iteration's pairs reach the learner's incremental fit directly.
//! So when D can never outgrow the caps, only its size is kept, and an iteration's pairs
//! are not copied a second time.

use rand::seq::index::sample;

use crate::data::PairSet;
use crate::rng::TrialRng;

/// D, or its size and the real pairs when no sub-sample can ever be drawn from it.
pub(super) struct Aggregate {
    /// D (`stored`), else the real pairs only.
    set: PairSet,
    /// |D|.
    len: usize,
    /// Whether `set` is all of D.
    stored: bool,
}

impl Aggregate {
    /// D = `first`, to which at most `more` pairs will be added; its rows are kept only when
    /// `first` and `more` together exceed `cap` (the smaller sub-sampling cap).
    pub(super) fn new(first: PairSet, more: usize, cap: usize) -> Self {
        let len = first.len();
        let stored = len.saturating_add(more) > cap;
        let mut set = first;
        if stored {
            set.reserve(more.min(cap.saturating_sub(len)));
        }
        Self { set, len, stored }
    }

    /// |D|.
    pub(super) fn len(&self) -> usize {
        self.len
    }

    /// The real pairs D started as (or its last sub-sample, when stored).
    pub(super) fn first(&self) -> &PairSet {
        &self.set
    }

    /// Adds `part` to D.
    pub(super) fn add(&mut self, part: &PairSet) {
        self.len += part.len();
        if self.stored {
            self.set.extend(part);
        }
    }

    /// D becomes `set` (a sub-sample of it).
    pub(super) fn replace(&mut self, set: PairSet) {
        self.len = set.len();
        self.set = set;
    }

    /// All of D as one set.
    pub(super) fn whole(&self) -> PairSet {
        debug_assert!(self.stored || self.len == self.set.len());
        self.set.clone()
    }

    /// `cap` rows of D drawn from `rng` without replacement, in D's order, when D holds more
    /// than `cap` (nothing drawn otherwise).
    pub(super) fn subsampled(&self, cap: usize, rng: &mut TrialRng) -> Option<PairSet> {
        (self.len > cap).then(|| {
            // Unstored, D stays within every cap (see `new`), so this runs only on its rows.
            debug_assert!(self.stored || self.len == self.set.len());
            let mut rows = sample(rng, self.len, cap).into_vec();
            rows.sort_unstable();
            self.set.select(&rows)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Purpose};

    fn pairs(from: usize, count: usize) -> PairSet {
        let mut p = PairSet::new(2, 1);
        for i in from..from + count {
            let v = i as f64;
            p.push_values(&[v, -v], &[0.5 * v], &[v + 1.0, 2.0 * v]);
        }
        p
    }

    #[test]
    fn rows_are_kept_exactly_when_a_cap_can_be_reached() {
        // 5 real pairs and up to 7 more: a cap of 12 is never exceeded, one of 11 may be.
        let mut unstored = Aggregate::new(pairs(0, 5), 7, 12);
        let mut stored = Aggregate::new(pairs(0, 5), 7, 11);
        for d in [&mut unstored, &mut stored] {
            d.add(&pairs(5, 3));
            d.add(&pairs(8, 4));
            assert_eq!(d.len(), 12);
        }
        assert_eq!(unstored.first().len(), 5);
        assert_eq!(stored.whole().inputs, pairs(0, 12).inputs);
        assert_eq!(stored.whole().targets, pairs(0, 12).targets);
        let mut rng = stream(1, 0, Purpose::Test, 0);
        assert!(unstored.subsampled(12, &mut rng).is_none());
        let (mut r1, mut r2) = (rng.clone(), rng);
        let got = stored.subsampled(7, &mut r1).expect("12 > 7");
        let mut rows = sample(&mut r2, 12, 7).into_vec();
        rows.sort_unstable();
        assert_eq!(got.inputs, pairs(0, 12).select(&rows).inputs);
        stored.replace(pairs(3, 2));
        assert_eq!(
            (stored.len(), stored.whole().inputs),
            (2, pairs(3, 2).inputs)
        );
    }
}

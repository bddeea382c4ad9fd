//! Seedable random streams. Every draw in a run comes from a stream derived from
//! (experiment seed, trial, purpose, index), never from the method, so both methods of a
//! trial see the same data and noise (paired comparison) and results do not depend on the
//! number of threads.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The one random generator type used by simulators, policies and learners.
pub type TrialRng = ChaCha8Rng;

/// What a random stream is used for; part of the stream id.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Purpose {
    /// Initial exploration roll-outs (DAgger line 1).
    InitialData = 1,
    /// Roll-outs of the current policy that are added to the data set.
    Collect = 2,
    /// Exploration roll-outs added each DAgger iteration.
    Explore = 3,
    /// Evaluation roll-outs (the same for every method and iteration of a trial).
    Eval = 4,
    /// Random features, sub-sampling and other draws inside a learner.
    Learner = 5,
    /// Train/validation splits and sub-sampling inside DaD.
    Dad = 6,
    /// Draws made while building a controller or reference policy.
    Control = 7,
    /// Held-out trajectories used only to report multi-step prediction error.
    Test = 8,
    /// Evaluation roll-outs of the returned (best-so-far) policy that no selection saw.
    FreshEval = 9,
}

/// The stream for (seed, trial, purpose, index): `ChaCha8Rng::seed_from_u64(seed)` with
/// stream id `trial << 40 | purpose << 32 | index`.
pub fn stream(seed: u64, trial: u32, purpose: Purpose, index: u32) -> TrialRng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(((trial as u64) << 40) | ((purpose as u64) << 32) | index as u64);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_differ_by_purpose_and_repeat_for_same_id() {
        let a: u64 = stream(1, 2, Purpose::Eval, 0).random();
        let b: u64 = stream(1, 2, Purpose::Eval, 0).random();
        let c: u64 = stream(1, 2, Purpose::Collect, 0).random();
        let d: u64 = stream(1, 3, Purpose::Eval, 0).random();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }
}

//! A model that diverges is a result to record, never a panic.

use std::sync::Arc;

use dad::config::{load_str, validate::validate, Method};
use dad::data::PairSet;
use dad::learn::ridge::RidgeModel;
use dad::learn::{Fit, FitError, Learned, Learner, Model, Standardizer};
use dad::trial::{Shared, TrialData};
use faer::{Col, Mat};

/// x̂' = 1e3·x + 1: every roll-out of this model explodes within a few dozen steps. A real
/// ridge model (a learner can only return one of the registered learners' models), its
/// weights set by hand: Δ = 999·x + 1 on standardised inputs of mean 0 and std 1.
fn exploding() -> Learned {
    let (n, m) = (4, 1);
    let weights = Mat::from_fn(n + m + 1, n, |j, i| match j {
        _ if j == i => 999.0,
        _ if j == n + m => 1.0,
        _ => 0.0,
    });
    let scaler = Standardizer {
        mean: vec![0.0; n + m],
        std: vec![1.0; n + m],
    };
    Learned::Ridge(RidgeModel::new(weights, scaler, n, m))
}

#[derive(Clone)]
struct ExplodingFit(usize);

#[test]
fn the_exploding_model_is_1e3_x_plus_1_with_jacobian_1e3() {
    let model = exploding();
    let (x, u) = (
        Col::from_fn(4, |i| i as f64 - 1.5),
        Col::from_fn(1, |_| 0.7),
    );
    let next = model.predict(x.as_ref(), u.as_ref());
    for i in 0..4 {
        assert_eq!(next[i], 1e3 * x[i] + 1.0);
    }
    let (a, b) = model.jacobians(x.as_ref(), u.as_ref());
    assert!((0..4).all(|i| (0..4).all(|j| a[(i, j)] == if i == j { 1e3 } else { 0.0 })));
    assert!((0..4).all(|i| b[(i, 0)] == 0.0));
}

impl Fit for ExplodingFit {
    fn add(&mut self, pairs: &PairSet) {
        self.0 += pairs.len();
    }
    fn solve(&self) -> Result<Learned, FitError> {
        Ok(exploding())
    }
    fn rows(&self) -> usize {
        self.0
    }
}

struct ExplodingLearner;
impl Learner for ExplodingLearner {
    fn name(&self) -> &'static str {
        "exploding"
    }
    fn start(&self, first: &PairSet, _seed: u64) -> Result<Box<dyn Fit>, FitError> {
        Ok(Box::new(ExplodingFit(first.len())))
    }
}

#[test]
fn diverging_learned_model_ends_with_a_status_not_a_panic() {
    let text = "[experiment]\ntrials = 1\niterations = 2\neval_rollouts = 2\ninitial_rollouts = 2\n[system.cartpole]\n[dad]\niterations = 3\n";
    let (cfg, src) = load_str("t.toml", text, &[]).unwrap();
    let mut spec = validate(cfg, &src).unwrap();
    spec.controller = Arc::new(dad::control::ilqr::Ilqr {
        max_iterations: 5,
        ..Default::default()
    });
    let shared = Shared::build(&spec);
    spec.learner = Arc::new(ExplodingLearner);
    let data = TrialData::build(&spec, &shared, 0);
    for method in [Method::Dagger, Method::DaggerHalf, Method::DaggerDad] {
        let records = dad::dagger::run(&spec, &shared, &data, method, &|| ());
        assert_eq!(records.len(), 2);
        for r in &records {
            assert_eq!(r.status, "diverged", "{r:?}");
            assert_eq!(r.cost, spec.task.cost_cap);
            assert!(r.validation_error.is_infinite());
        }
    }
}

/// A learner with a bug: it panics.
struct PanickingLearner;
impl Learner for PanickingLearner {
    fn name(&self) -> &'static str {
        "panicking"
    }
    fn start(&self, _first: &PairSet, _seed: u64) -> Result<Box<dyn Fit>, FitError> {
        panic!("a bug in a learner")
    }
}

#[test]
fn in_a_sweep_a_diverging_point_is_recorded_and_a_panicking_one_fails_alone() {
    let text = "[experiment]\ntrials = 2\niterations = 2\neval_rollouts = 2\ninitial_rollouts = 2\n[system.cartpole]\nmax_substep = 0.01\n[controller.ilqr]\nmax_iterations = 5\n[dad]\niterations = 2\n";
    let spec = || {
        let (cfg, src) = load_str("t.toml", text, &[]).unwrap();
        validate(cfg, &src).unwrap()
    };
    let (mut diverging, mut panicking, fine) = (spec(), spec(), spec());
    diverging.learner = Arc::new(ExplodingLearner);
    panicking.learner = Arc::new(PanickingLearner);
    let specs = [&diverging, &panicking, &fine];
    let written = std::sync::Mutex::new(Vec::new());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let failed = pool
        .install(|| {
            dad::runner::run_points(
                &specs,
                &indicatif::ProgressBar::hidden(),
                |i, result| -> Result<(), ()> {
                    written.lock().unwrap().push((i, result));
                    Ok(())
                },
            )
        })
        .unwrap();
    assert_eq!(failed.len(), 1);
    assert_eq!(failed[0].0, 1);
    assert!(
        failed[0].1.message.contains("a bug in a learner"),
        "{}",
        failed[0].1
    );
    let mut written = written.into_inner().unwrap();
    written.sort_by_key(|w| w.0);
    assert_eq!(written.iter().map(|w| w.0).collect::<Vec<_>>(), [0, 2]);
    let learned = |r: &&dad::dagger::IterationRecord| r.method.starts_with("dagger");
    for r in written[0].1.records.iter().filter(learned) {
        assert_eq!(r.status, "diverged", "{r:?}");
    }
    // 2 trials × 3 methods (dagger, dagger_half, dagger+dad) × 2 iterations.
    assert!(written[1].1.records.iter().filter(learned).count() == 2 * 3 * 2);
}

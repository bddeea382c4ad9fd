//! The authors' DaD demo job (docs/method.md, "The authors' demo job"), rebuilt for the benchmark, the `dad fit`
//! timing and the tests: 50 cartpole trajectories × 50 steps, half for DaD's training and
//! half for validation, ridge α = 1e-4 with an intercept, 25 DaD iterations.
//!
//! Data: the cartpole (the authors' equations and RK4 sub-steps) under a fixed random linear
//! policy u_t = K (x_t − x̄_0) + 2 ε_t, ε_t ~ N(0, 1), clipped to the force limit, from
//! initial states x̄_0 + N(0, 0.2²) per coordinate, with the transition noise off. As in
//! the authors' demo the simulated state evolves without noise; unlike it, there is no
//! observation noise and the force is the policy's (their demo applies a constant 0.1 by a
//! call-order slip). `tests/dad_learning.rs` found that DaD helps a linear model on cartpole
//! only in this noise-free setting.

use faer::Col;
use rand_distr::{Distribution, StandardNormal};

use crate::commands::fit::{select, FitConfig};
use crate::config::load::ConfigError;
use crate::dad::Dad;
use crate::data::{Series, Trajectory};
use crate::rng::{stream, Purpose, TrialRng};
use crate::system::cartpole::Cartpole;
use crate::system::System;
use crate::trajio::TrajectoryFile;

/// Trajectories in the demo.
pub const TRAJECTORIES: usize = 50;
/// Steps per trajectory.
pub const STEPS: usize = 50;
/// K of the random linear policy (drawn once, written down).
pub const GAIN: [f64; 4] = [0.8, -0.5, 1.5, 0.3];
/// Std of the policy's Gaussian force term, N.
pub const POLICY_STD: f64 = 2.0;

/// The demo's cartpole: defaults with initial std 0.2 and no transition noise.
pub fn system() -> Cartpole {
    Cartpole {
        initial_std: vec![0.2; 4],
        transition_noise_std: vec![0.0; 4],
        ..Cartpole::default()
    }
}

/// `n` trajectories of `steps` steps under the demo policy; trajectory i draws from stream
/// (seed, 0, `purpose`, i).
pub fn trajectories(
    sys: &Cartpole,
    n: usize,
    steps: usize,
    seed: u64,
    purpose: Purpose,
) -> Vec<Trajectory> {
    (0..n as u32)
        .map(|i| {
            let mut rng = stream(seed, 0, purpose, i);
            let mut x = sys.sample_initial_state(&mut rng);
            let mut states = Series::with_capacity(x.nrows(), steps + 1);
            states.push_col(x.as_ref());
            let mut controls = Series::with_capacity(1, steps);
            for _ in 0..steps {
                let z: f64 = StandardNormal.sample(&mut rng);
                let lin: f64 = (0..4)
                    .map(|j| GAIN[j] * (x[j] - sys.initial_state[j]))
                    .sum();
                let f = (lin + POLICY_STD * z).clamp(-sys.force_limit, sys.force_limit);
                let u = Col::from_fn(1, |_| f);
                x = sys.step(x.as_ref(), u.as_ref(), None);
                states.push_col(x.as_ref());
                controls.push_col(u.as_ref());
            }
            Trajectory { states, controls }
        })
        .collect()
}

/// The demo data set as a trajectory file (no `split` column: `dad fit` holds out half).
pub fn file(seed: u64) -> TrajectoryFile {
    let sys = system();
    TrajectoryFile::from_trajectories(
        4,
        1,
        trajectories(&sys, TRAJECTORIES, STEPS, seed, Purpose::InitialData),
    )
}

/// The demo data set followed by `test` more trajectories (stream purpose `Test`) marked
/// `split = test`; the first [`TRAJECTORIES`] are `train` (so `dad fit` holds out half of
/// them for validation).
pub fn file_with_test(seed: u64, test: usize) -> TrajectoryFile {
    let mut f = file(seed);
    let sys = system();
    let more = trajectories(&sys, test, STEPS, seed, Purpose::Test);
    let extra = TrajectoryFile::from_trajectories(4, 1, more);
    f.has_split = true;
    for (k, mut l) in extra.trajectories.into_iter().enumerate() {
        l.id = (TRAJECTORIES + k).to_string();
        l.split = crate::trajio::Split::Test;
        f.trajectories.push(l);
    }
    f
}

/// The `--set` that makes `dad fit` the authors' demo job: their DaD exactly.
pub const AUTHORS: &str = "dad.preset=\"authors\"";

/// The DaD part of the demo job as `dad fit --set dad.preset='"authors"'` runs it on [`file()`].
pub struct DadJob {
    /// The training trajectories (the half `dad fit` keeps).
    pub train: Vec<Trajectory>,
    /// The validation trajectories (the seeded half it holds out).
    pub validation: Vec<Trajectory>,
    /// The authors' `[dad]` settings (25 iterations, a seeded half held out).
    pub dad: Dad,
    /// The generator DaD continues with after the hold-out draw.
    pub rng: TrialRng,
}

/// The [`DadJob`] of `file(seed)` (the benchmark's and `examples/demo_dad_loop.rs`'s job).
///
/// # Errors
/// [`ConfigError`] if `dad fit`'s built-in defaults did not parse (a bug).
pub fn dad_job(seed: u64) -> Result<DadJob, ConfigError> {
    let file = file(seed);
    let (cfg, _) = FitConfig::load(None, &[AUTHORS.to_string()])?;
    let sel = select(&file, &cfg);
    let pick = |idx: &[usize]| -> Vec<Trajectory> {
        idx.iter()
            .map(|&i| file.trajectories[i].trajectory.clone())
            .collect()
    };
    Ok(DadJob {
        train: pick(&sel.train),
        validation: pick(&sel.validation),
        dad: cfg.dad,
        rng: sel.rng,
    })
}

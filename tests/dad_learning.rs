//! DaD (Alg. 1) on data with known answers: a linear system it must recover, and the
//! cartpole under a fixed random linear policy, where the aligned variant lowers the
//! multi-step error on held-out trajectories compared with the same learner on the same
//! data, and the authors' algorithm lowers its own offset error while raising that one.

use dad::dad::{multistep_error, Dad, Preset};
use dad::data::{PairSet, Trajectory};
use dad::learn::ridge::Ridge;
use dad::learn::Learner;
use dad::rng::{stream, Purpose};
use dad::system::cartpole::Cartpole;
use dad::system::System;
use faer::{Col, Mat};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

fn linear_trajectories(n: usize, t: usize, seed: u32) -> (Vec<Trajectory>, Mat<f64>, Mat<f64>) {
    let a = faer::mat![[0.98, 0.05, 0.0], [-0.05, 0.97, 0.02], [0.0, 0.0, 0.9]];
    let b = faer::mat![[0.0], [0.1], [0.05]];
    let mut rng = stream(7, seed, Purpose::Test, 0);
    let trajs = (0..n)
        .map(|_| {
            let mut x = Col::from_fn(3, |_| rng.random_range(-1.0..1.0));
            let mut states = vec![x.clone()];
            let mut controls = vec![];
            for _ in 0..t {
                let u = Col::from_fn(1, |_| rng.random_range(-1.0..1.0));
                x = &a * &x + &b * &u;
                states.push(x.clone());
                controls.push(u);
            }
            Trajectory {
                states: states.into(),
                controls: controls.into(),
            }
        })
        .collect();
    (trajs, a, b)
}

#[test]
fn dad_on_a_noise_free_linear_system_recovers_it() {
    let (train, a, b) = linear_trajectories(10, 30, 0);
    let dad = Dad {
        iterations: 5,
        ..Dad::default()
    };
    let mut rng = stream(0, 0, Purpose::Dad, 0);
    let ridge = Ridge {
        alpha: 1e-10,
        standardize: true,
        penalty: None,
    };
    let res = dad.run(&ridge, &train, &train, None, 0, &mut rng).unwrap();
    let (ah, bh) = res
        .model
        .jacobians(Col::zeros(3).as_ref(), Col::zeros(1).as_ref());
    assert!(
        (&ah - &a).norm_max() < 1e-6,
        "A error {}",
        (&ah - &a).norm_max()
    );
    assert!(
        (&bh - &b).norm_max() < 1e-6,
        "B error {}",
        (&bh - &b).norm_max()
    );
    // The recovered model predicts the training trajectories exactly (the aligned error);
    // the authors' offset error is the trajectories' own step size, not 0.
    let last = res.iterations.len() - 1;
    assert!(res.iterations[res.best_iteration].validation_aligned_error < 1e-6);
    assert!(res.iterations[last].validation_error.is_nan());
}

/// Cartpole trajectories under u = K x + noise, with K fixed for the whole data set.
fn cartpole_trajectories(
    sys: &Cartpole,
    k: &[f64; 4],
    n: usize,
    t: usize,
    purpose: Purpose,
) -> Vec<Trajectory> {
    (0..n as u32)
        .map(|i| {
            let mut rng = stream(11, 0, purpose, i);
            let mut x = sys.sample_initial_state(&mut rng);
            let mut states = vec![x.clone()];
            let mut controls = vec![];
            for _ in 0..t {
                let z: f64 = StandardNormal.sample(&mut rng);
                let lin: f64 = (0..4).map(|j| k[j] * (x[j] - sys.initial_state[j])).sum();
                let u = Col::from_fn(1, |_| (lin + 2.0 * z).clamp(-10.0, 10.0));
                x = sys.step(x.as_ref(), u.as_ref(), Some(&mut rng));
                states.push(x.clone());
                controls.push(u);
            }
            Trajectory {
                states: states.into(),
                controls: controls.into(),
            }
        })
        .collect()
}

/// The cartpole data of the authors' demo setting (no transition noise in the simulated
/// state), under a fixed "random" linear policy (drawn once, written down so the test is
/// explicit): (train, validation, test).
fn demo_like_cartpole() -> (Vec<Trajectory>, Vec<Trajectory>, Vec<Trajectory>) {
    let sys = Cartpole {
        max_substep: 1e-3,
        initial_std: vec![0.2; 4],
        transition_noise_std: vec![0.0; 4],
        ..Cartpole::default()
    };
    let k = [0.8, -0.5, 1.5, 0.3];
    (
        cartpole_trajectories(&sys, &k, 25, 50, Purpose::InitialData),
        cartpole_trajectories(&sys, &k, 25, 50, Purpose::Eval),
        cartpole_trajectories(&sys, &k, 50, 50, Purpose::Test),
    )
}

/// Plain and DaD test errors (aligned) with `dad` and the ridge penalty of its preset.
fn plain_and_dad(dad: &Dad) -> (f64, f64, dad::dad::DadResult) {
    let (train, val, test) = demo_like_cartpole();
    let ridge = Ridge {
        penalty: Some(dad.preset.ridge_penalty()),
        ..Ridge::default()
    };
    let plain = ridge
        .fit(&PairSet::from_trajectories(4, 1, &train), 0)
        .unwrap();
    let mut rng = stream(0, 0, Purpose::Dad, 0);
    let res = dad.run(&ridge, &train, &val, None, 0, &mut rng).unwrap();
    let e_plain = multistep_error(plain.as_ref(), &test, None);
    let e_dad = multistep_error(res.model.as_ref(), &test, None);
    eprintln!(
        "{:?}: test error plain {e_plain}, dad {e_dad} (iteration {})",
        dad.preset, res.best_iteration
    );
    (e_plain, e_dad, res)
}

#[test]
fn aligned_dad_lowers_cartpole_multistep_error_on_held_out_trajectories() {
    // Measured here: plain 0.0718, DaD 0.0638 (ratio 0.89, the ratio of the authors' demo).
    // With the default transition noise DaD does not lower this error (README, findings).
    let dad = Dad {
        preset: Preset::Aligned,
        ..Dad::default()
    };
    let (e_plain, e_dad, res) = plain_and_dad(&dad);
    assert!(
        res.best_iteration > 0,
        "DaD kept the initial model: {:?}",
        res.iterations
    );
    assert!(e_dad < 0.95 * e_plain, "plain {e_plain}, dad {e_dad}");
}

#[test]
fn authors_dad_lowers_its_offset_error_but_raises_the_aligned_error_fivefold() {
    // The authors' algorithm on the same data: its offset metric (prediction and truth one
    // step apart) rewards a model that runs a step ahead. Measured: validation offset error
    // 0.350 → 0.339 at iteration 1 (selected), aligned test error 0.0718 → 0.360 (5.0×);
    // its filter keeps 1085 of 1250 pairs at iteration 1 (the aligned variant: 115).
    let (e_plain, e_dad, res) = plain_and_dad(&Dad::default());
    let it = &res.iterations;
    assert!(res.best_iteration > 0, "{it:?}");
    assert!(it[res.best_iteration].validation_error < it[0].validation_error);
    assert!(e_dad > 3.0 * e_plain, "plain {e_plain}, dad {e_dad}");
    assert!(it[1].kept > 1000 && it[1].generated == 1250, "{:?}", it[1]);
}

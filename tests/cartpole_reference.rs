//! The cartpole against trajectories computed from the equations of docs/systems.md at 50
//! significant digits (`scripts/cartpole_reference.py`, stored in
//! `tests/fixtures/cartpole_reference.csv`): the same RK4 scheme as the authors' simulator,
//! without round-off. dad's noise-free steps must stay within 1e-9 of them, and the lane
//! kernel must give the scalar step's bits on every instruction set.

use dad::simd::Isa;
use dad::system::cartpole::{integrate_batch, Cartpole};
use dad::system::System;
use faer::Col;

/// The forces of the script's cases, step by step.
fn forces(case: usize, t: usize) -> f64 {
    match case {
        0 => 0.0,
        1 => 3.0 * if t.is_multiple_of(2) { 1.0 } else { -1.0 },
        2 => t as f64 - 8.0,
        _ => [12.5, -7.25][t % 2],
    }
}

/// (case, step, state) rows of the fixture.
fn reference() -> Vec<(usize, usize, [f64; 4])> {
    let text = include_str!("fixtures/cartpole_reference.csv");
    text.lines()
        .skip(1)
        .map(|line| {
            let v: Vec<&str> = line.split(',').collect();
            let s: Vec<f64> = v[2..6].iter().map(|x| x.parse().unwrap()).collect();
            (
                v[0].parse().unwrap(),
                v[1].parse().unwrap(),
                [s[0], s[1], s[2], s[3]],
            )
        })
        .collect()
}

#[test]
fn noise_free_steps_stay_within_1e_9_of_the_high_precision_trajectories() {
    let c = Cartpole::default();
    let rows = reference();
    let cases = rows.iter().map(|r| r.0).max().unwrap() + 1;
    assert_eq!(cases, 4);
    let mut worst = 0.0f64;
    for case in 0..cases {
        let traj: Vec<[f64; 4]> = rows.iter().filter(|r| r.0 == case).map(|r| r.2).collect();
        assert_eq!(traj.len(), 21);
        let mut x = Col::from_fn(4, |i| traj[0][i]);
        for (t, want) in traj.iter().enumerate().skip(1) {
            let u = Col::from_fn(1, |_| forces(case, t - 1));
            x = c.step(x.as_ref(), u.as_ref(), None);
            for i in 0..4 {
                let err = (x[i] - want[i]).abs() / want[i].abs().max(1.0);
                worst = worst.max(err);
                assert!(
                    err <= 1e-9,
                    "case {case} step {t} coordinate {i}: {} vs {}",
                    x[i],
                    want[i]
                );
            }
        }
    }
    eprintln!("cartpole: max error against the 50-digit trajectories {worst:e}");
}

#[test]
fn every_instruction_set_steps_the_cartpole_with_the_scalar_bits() {
    let c = Cartpole::default();
    // 11 states (not a multiple of any lane count), the 4 starts and more.
    let starts: Vec<[f64; 4]> = (0..11)
        .map(|k| {
            let k = k as f64;
            [0.1 * k - 0.5, 0.3 - 0.05 * k, 0.6 * k - 2.0, 1.0 - 0.2 * k]
        })
        .collect();
    let u: Vec<f64> = (0..11).map(|k| 1.8 * k as f64 - 9.0).collect();
    let scalar: Vec<u64> = starts
        .iter()
        .zip(&u)
        .flat_map(|(s, &f)| {
            let x = Col::from_fn(4, |i| s[i]);
            let next = c.step(x.as_ref(), Col::from_fn(1, |_| f).as_ref(), None);
            (0..4).map(move |i| next[i].to_bits())
        })
        .collect();
    for isa in Isa::supported() {
        let mut s: Vec<f64> = starts.iter().flatten().copied().collect();
        integrate_batch(isa, &c, &mut s, &u);
        let got: Vec<u64> = s.iter().map(|v| v.to_bits()).collect();
        assert_eq!(got, scalar, "{isa:?}");
    }
}

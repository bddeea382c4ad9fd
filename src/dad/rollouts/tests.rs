//! The lockstep roll-outs against single ones, bit for bit.

use super::*;
use crate::data::PairSet;
use crate::learn::ridge::Ridge;
use crate::learn::Learner;
use faer::ColRef;

/// x' = 0.5 x + u₀ in n dimensions, NaN once x₀ > 10: a model that is not ridge
/// (predict_batch is the trait's default).
struct Halving(usize);
impl Model for Halving {
    fn state_dim(&self) -> usize {
        self.0
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn predict(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64> {
        Col::from_fn(self.0, |i| {
            0.5 * x[i] + u[0] + if x[0] > 10.0 { f64::NAN } else { 0.0 }
        })
    }
    fn jacobians(
        &self,
        _: ColRef<'_, f64>,
        _: ColRef<'_, f64>,
    ) -> (faer::Mat<f64>, faer::Mat<f64>) {
        unimplemented!("not used")
    }
}

fn trajectory(len: usize, shift: f64) -> Trajectory {
    Trajectory {
        states: (0..=len)
            .map(|t| Col::from_fn(2, |i| (t as f64 + shift) * (i as f64 + 1.0)))
            .collect(),
        controls: (0..len)
            .map(|t| Col::from_fn(1, |_| 0.3 * t as f64 + shift))
            .collect(),
    }
}

fn one_by_one(model: &dyn Model, trs: &[Trajectory], project: Projection<'_>) -> Vec<f64> {
    trs.iter()
        .map(|tr| {
            if tr.is_empty() {
                return 0.0;
            }
            let xs = rollout(model, &tr.states[0], &tr.controls, project);
            if xs.len() < tr.states.len() || !xs[xs.len() - 1].iter().all(|v| v.is_finite()) {
                return f64::INFINITY;
            }
            let s: f64 = (1..tr.states.len())
                .map(|t| squared_distance(&tr.states[t], &xs[t]))
                .sum();
            (s / tr.len() as f64).sqrt()
        })
        .collect()
}

#[test]
fn lockstep_batches_give_the_bits_of_single_rollouts() {
    // Unequal lengths, an empty trajectory and one that diverges (x0 > 10 → NaN), so the
    // gathered path runs, with a ridge model (its own predict_batch) and the default.
    let trs = vec![
        trajectory(7, 0.1),
        trajectory(3, -0.4),
        trajectory(0, 0.2),
        trajectory(9, 4.0),
        trajectory(5, 11.0),
    ];
    let pairs = PairSet::from_trajectories(2, 1, &trs[..2]);
    let ridge = Ridge::default().fit(&pairs, 0).expect("fit");
    let scale = |x: &mut [f64]| x.iter_mut().for_each(|v| *v *= 0.999);
    for model in [ridge.as_ref(), &Halving(2) as &dyn Model] {
        for project in [None, Some(&scale as &(dyn Fn(&mut [f64]) + Sync))] {
            let mut r = Rollouts::default();
            r.run(model, &trs, project);
            let want = one_by_one(model, &trs, project);
            for (k, tr) in trs.iter().enumerate() {
                let got = r.aligned_error(k);
                assert_eq!(got.to_bits(), want[k].to_bits(), "trajectory {k}");
                assert_eq!(
                    got.to_bits(),
                    trajectory_error(model, tr, project).to_bits()
                );
            }
        }
    }
    // The diverging trajectory really diverged under the default-batch model, and the
    // empty one costs nothing.
    let mut r = Rollouts::default();
    r.run(&Halving(2), &trs, None);
    assert!(r.aligned_error(4).is_infinite());
    assert_eq!(r.aligned_error(2), 0.0);
}

#[test]
fn offset_terms_and_errors_match_single_rollouts() {
    // The one-pass sums against each trajectory's own roll-out, term by term, including
    // a trajectory that diverges part-way (its terms stop; its error is infinite).
    let trs = vec![
        trajectory(7, 0.1),
        trajectory(3, -0.4),
        trajectory(0, 0.2),
        trajectory(9, 9.0),
    ];
    let mut r = Rollouts::default();
    r.run(&Halving(2), &trs, None);
    for (k, tr) in trs.iter().enumerate() {
        let xs = rollout(&Halving(2), &tr.states[0], &tr.controls, None);
        let usable = xs.len().min(tr.len());
        let mut sum = 0.0;
        for (t, xh) in xs.iter().enumerate().take(usable) {
            let d = squared_distance(&tr.states[t + 1], xh);
            assert_eq!(
                r.offset(k, t).to_bits(),
                d.to_bits(),
                "trajectory {k}, t {t}"
            );
            sum += d;
        }
        let want = match (tr.len(), usable == tr.len()) {
            (0, _) => 0.0,
            (_, false) => f64::INFINITY,
            (steps, true) if (sum / steps as f64).sqrt().is_finite() => (sum / steps as f64).sqrt(),
            _ => f64::INFINITY,
        };
        assert_eq!(
            r.offset_error(k).to_bits(),
            want.to_bits(),
            "trajectory {k}"
        );
    }
    assert!(r.offset_error(3).is_infinite());
    assert!(r.offset_error(0).is_finite() && r.offset_error(0) > 0.0);
    // Offsets only: the same offset terms and errors, no aligned error.
    let mut o = Rollouts::default();
    o.prepare(2, 1, &trs);
    o.run_offsets(&Halving(2), None);
    for (k, tr) in trs.iter().enumerate() {
        assert_eq!(o.offset_error(k).to_bits(), r.offset_error(k).to_bits());
        for t in 0..o.len(k).min(tr.len()) {
            assert_eq!(o.offset(k, t).to_bits(), r.offset(k, t).to_bits());
        }
        assert!(o.aligned_error(k).is_nan());
    }
}

#[test]
fn both_errors_match_single_rollouts_at_every_state_size() {
    // The fixed-size passes (n ≤ 8) and the general one (n = 9, 12).
    for n in [1, 3, 4, 8, 9, 12] {
        let trs: Vec<Trajectory> = (0..4)
            .map(|k| Trajectory {
                states: (0..=5 + k)
                    .map(|t| Col::from_fn(n, |i| ((t * n + i) as f64).sin()))
                    .collect(),
                controls: (0..5 + k)
                    .map(|t| Col::from_fn(1, |_| 0.1 * t as f64))
                    .collect(),
            })
            .collect();
        let model = Halving(n);
        let mut r = Rollouts::default();
        r.run(&model, &trs, None);
        for (k, tr) in trs.iter().enumerate() {
            let xs = rollout(&model, &tr.states[0], &tr.controls, None);
            let steps = tr.len() as f64;
            let sum = |lag: usize| -> f64 {
                (0..tr.len())
                    .map(|t| squared_distance(&tr.states[t + 1], &xs[t + 1 - lag]))
                    .sum()
            };
            assert_eq!(
                r.aligned_error(k).to_bits(),
                (sum(0) / steps).sqrt().to_bits()
            );
            assert_eq!(
                r.offset_error(k).to_bits(),
                (sum(1) / steps).sqrt().to_bits()
            );
        }
    }
}

/// `below_root` turns DaD's deviation test √o < c into o < T without changing one outcome:
/// checked on random and adversarial o around T (its neighbours), and on edge bounds.
#[test]
fn the_squared_bound_keeps_exactly_the_pairs_the_root_test_keeps() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let mut bounds: Vec<f64> = (0..20_000)
        .map(|_| 10f64.powf(rng.random_range(-160.0..160.0)) * rng.random::<f64>())
        .collect();
    bounds.extend([
        0.0,
        -0.0,
        -1.0,
        f64::MIN_POSITIVE,
        5e-324,
        1.0,
        2.0,
        1e154,
        1.4e154,
        1e300,
    ]);
    bounds.extend([f64::MAX, f64::INFINITY, f64::NEG_INFINITY, f64::NAN]);
    let mut checked = 0;
    for &c in &bounds {
        let t = below_root(c);
        let mut probes = vec![
            0.0,
            -0.0,
            5e-324,
            1.0,
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
            c * c,
        ];
        if t.is_finite() {
            let (mut lo, mut hi) = (t, t);
            for _ in 0..4 {
                probes.extend([lo, hi]);
                (lo, hi) = (lo.next_down(), hi.next_up());
            }
        }
        for o in probes.into_iter().filter(|o| *o >= 0.0 || o.is_nan()) {
            let root = o.sqrt();
            let by_root = root.is_finite() && root < c;
            let by_square = o.is_finite() && o < t;
            assert_eq!(by_root, by_square, "c = {c:e}, o = {o:e}, T = {t:e}");
            checked += 1;
        }
    }
    assert!(checked > 300_000, "{checked}");
}

/// Everything of a model but its whole-horizon roll-out: `Rollouts` then steps.
struct Stepwise<'a>(&'a dyn Model);
impl Model for Stepwise<'_> {
    fn state_dim(&self) -> usize {
        self.0.state_dim()
    }
    fn control_dim(&self) -> usize {
        self.0.control_dim()
    }
    fn predict(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64> {
        self.0.predict(x, u)
    }
    fn jacobians(
        &self,
        x: ColRef<'_, f64>,
        u: ColRef<'_, f64>,
    ) -> (faer::Mat<f64>, faer::Mat<f64>) {
        self.0.jacobians(x, u)
    }
    fn predict_batch(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        self.0.predict_batch(x, u, out)
    }
    fn predict_lanes(&self, b: usize, x: &[f64], u: &[f64], out: &mut [f64], s: &mut Vec<f64>) {
        self.0.predict_lanes(b, x, u, out, s)
    }
}

#[test]
fn whole_horizon_rollouts_stop_and_sum_as_step_by_step_ones() {
    // x' = x + 5e9 (x₀ + x₁): from x₀ of 1e200 down to 1e-70 the roll-outs overflow at
    // different steps (∞, then NaN) or not at all; one starts at 0 and stays there.
    use crate::learn::ridge::RidgeModel;
    use crate::learn::{Learned, Standardizer};
    let w = faer::Mat::from_fn(4, 2, |j, _| if j < 2 { 5e9 } else { 0.0 });
    let scaler = Standardizer {
        mean: vec![0.0; 3],
        std: vec![1.0; 3],
    };
    let model = Learned::Ridge(RidgeModel::new(w, scaler, 2, 1));
    let trs: Vec<Trajectory> = (0..12)
        .map(|k| {
            let scale = if k == 11 {
                0.0
            } else {
                10f64.powi(200 - 27 * k)
            };
            Trajectory {
                states: (0..=30)
                    .map(|t| Col::from_fn(2, |i| scale * (1.0 + (t * 2 + i) as f64).sin()))
                    .collect(),
                controls: (0..30)
                    .map(|t| Col::from_fn(1, |_| 0.1 * t as f64))
                    .collect(),
            }
        })
        .collect();
    let (mut whole, mut steps) = (Rollouts::default(), Rollouts::default());
    whole.run(&model, &trs, None);
    steps.run(&Stepwise(&model), &trs, None);
    let mut stopped = 0;
    for k in 0..trs.len() {
        assert_eq!(whole.len(k), steps.len(k), "trajectory {k}");
        stopped += usize::from(whole.len(k) < 31);
        for t in 0..whole.len(k).min(30) {
            assert_eq!(whole.offset(k, t).to_bits(), steps.offset(k, t).to_bits());
        }
        assert_eq!(
            whole.offset_error(k).to_bits(),
            steps.offset_error(k).to_bits()
        );
        assert_eq!(
            whole.aligned_error(k).to_bits(),
            steps.aligned_error(k).to_bits()
        );
    }
    assert!(
        (3..11).contains(&stopped),
        "{stopped} of 12 roll-outs overflowed"
    );
    assert!(whole.offset_error(11).is_finite() && whole.offset_error(0).is_infinite());
    let (mut a, mut b) = (PairSet::new(2, 1), PairSet::new(2, 1));
    let all = (f64::INFINITY, f64::INFINITY);
    assert_eq!(
        whole.set_pairs(0, all, &mut a),
        steps.set_pairs(0, all, &mut b)
    );
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.inputs), bits(&b.inputs));
    assert_eq!(bits(&a.targets), bits(&b.targets));
    assert!(a.len() > 100);
}

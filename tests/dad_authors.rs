//! DaD with the `authors` preset is the authors' algorithm (docs/method.md, "DaD, the authors' algorithm"; "Data as
//! Demonstrator for control: the authors' algorithm, exactly"), checked iteration by
//! iteration against an independent re-implementation written here: plain loops over
//! trajectories and pairs, scikit-learn's `Ridge(alpha, fit_intercept=True)` solved from
//! its own normal equations, its own roll-outs, error metrics and filter. Nothing in the
//! reference part calls the crate's roll-outs, pair sets, ridge or DaD, so an agreement is
//! not one piece of code compared with itself. Kept and generated counts, dataset sizes and
//! the selected iteration must be equal exactly (the data are chosen so that no candidate
//! deviation sits near a filter threshold, which the test checks); errors are compared to
//! round-off. Each key that departs from the preset (`synthetic_from`, `evaluate_last`,
//! `selection_error`, `filter_error`, the ridge `penalty`) then gets a test showing it
//! changes exactly what it says.

use dad::dad::{Dad, DadResult, ErrorMetric, Preset};
use dad::data::{PairSet, Trajectory};
use dad::learn::ridge::{Penalty, Ridge};
use dad::learn::Learner;
use dad::rng::{stream, Purpose};
use dad::system::cartpole::Cartpole;
use dad::system::System;
use faer::prelude::Solve;
use faer::{Col, Mat, Side};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// The authors' ridge penalty.
const ALPHA: f64 = 1e-4;
/// DaD iterations N of the comparison runs.
const ITERATIONS: usize = 10;

// ---------------------------------------------------------------------------------------
// Data
// ---------------------------------------------------------------------------------------

/// Plain copies of a trajectory's states and controls, for the reference.
struct Plain {
    states: Vec<Vec<f64>>,
    controls: Vec<Vec<f64>>,
}

fn plain(trajs: &[Trajectory]) -> Vec<Plain> {
    trajs
        .iter()
        .map(|tr| Plain {
            states: tr.states.iter().map(<[f64]>::to_vec).collect(),
            controls: tr.controls.iter().map(<[f64]>::to_vec).collect(),
        })
        .collect()
}

/// `count` cartpole trajectories of `steps` steps from the hanging position under uniform
/// random forces in ±`force`, with the default transition noise.
fn cartpole_trajectories(count: usize, steps: usize, force: f64, seed: u64) -> Vec<Trajectory> {
    let sys = Cartpole::default();
    (0..count as u32)
        .map(|i| {
            let mut rng = stream(seed, 0, Purpose::Test, i);
            let mut x = sys.sample_initial_state(&mut rng);
            let mut states = vec![x.clone()];
            let mut controls = vec![];
            for _ in 0..steps {
                let u = Col::from_fn(1, |_| rng.random_range(-force..force));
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

/// The fixed data set of the comparison: 20 trajectories × 30 steps, the first half for
/// DaD's training, the second for validation.
fn authors_data() -> (Vec<Trajectory>, Vec<Trajectory>) {
    let mut all = cartpole_trajectories(20, 30, 5.0, 3);
    let val = all.split_off(10);
    (all, val)
}

/// Trajectories of a linear system under the state feedback u = K x plus 1e-6 noise, so the
/// inputs [x, u] are collinear to 1e-6. The state coordinates have different scales, so a
/// penalty on standardised coefficients picks a different solution than one on raw ones.
fn collinear_trajectories() -> Vec<Trajectory> {
    let a = [[0.95, 0.1, 0.0], [-0.1, 0.9, 0.05], [0.0, 0.02, 0.97]];
    let b = [0.0, 0.2, 0.05];
    let k = [0.5, -0.3, 0.8];
    let scale = [1.0, 5.0, 0.2];
    (0..20)
        .map(|i| {
            let mut rng = stream(5, 0, Purpose::Test, i);
            let mut x: Vec<f64> = (0..3)
                .map(|j| scale[j] * rng.random_range(-1.0..1.0))
                .collect();
            let mut states = vec![Col::from_fn(3, |j| x[j])];
            let mut controls = vec![];
            for _ in 0..30 {
                let z: f64 = StandardNormal.sample(&mut rng);
                let u = (0..3).map(|j| k[j] * x[j]).sum::<f64>() + 1e-6 * z;
                x = (0..3)
                    .map(|r| {
                        let w: f64 = StandardNormal.sample(&mut rng);
                        (0..3).map(|c| a[r][c] * x[c]).sum::<f64>() + b[r] * u + 0.05 * scale[r] * w
                    })
                    .collect();
                states.push(Col::from_fn(3, |j| x[j]));
                controls.push(Col::from_fn(1, |_| u));
            }
            Trajectory {
                states: states.into(),
                controls: controls.into(),
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// Reference: docs/method.md's steps, written out
// ---------------------------------------------------------------------------------------

/// A delta model x̂' = x + Wᵀ z + b on z = [x, u]; `w[j]` holds the n weights of input j.
struct RefModel {
    w: Vec<Vec<f64>>,
    b: Vec<f64>,
}

impl RefModel {
    fn predict(&self, x: &[f64], u: &[f64]) -> Vec<f64> {
        let z: Vec<f64> = x.iter().chain(u).copied().collect();
        (0..x.len())
            .map(|i| {
                let mut delta = self.b[i];
                for (j, zj) in z.iter().enumerate() {
                    delta += self.w[j][i] * zj;
                }
                x[i] + delta
            })
            .collect()
    }
}

/// An input z = [x, u] and its target Δ.
type RefPair = (Vec<f64>, Vec<f64>);

/// scikit-learn's `Ridge(alpha, fit_intercept=True)`: centre inputs and targets on their
/// means over all pairs, solve (XcᵀXc + α I) W = Xcᵀ Yc by Cholesky, intercept ȳ − Wᵀ x̄.
/// The penalty falls on the raw coefficients.
fn ref_ridge(pairs: &[RefPair], alpha: f64) -> RefModel {
    let (d, n) = (pairs[0].0.len(), pairs[0].1.len());
    let count = pairs.len() as f64;
    let mut x_mean = vec![0.0; d];
    let mut y_mean = vec![0.0; n];
    for (z, y) in pairs {
        for j in 0..d {
            x_mean[j] += z[j] / count;
        }
        for i in 0..n {
            y_mean[i] += y[i] / count;
        }
    }
    let mut g = Mat::<f64>::zeros(d, d);
    let mut c = Mat::<f64>::zeros(d, n);
    for (z, y) in pairs {
        for j in 0..d {
            let zj = z[j] - x_mean[j];
            for k in 0..d {
                g[(j, k)] += zj * (z[k] - x_mean[k]);
            }
            for i in 0..n {
                c[(j, i)] += zj * (y[i] - y_mean[i]);
            }
        }
    }
    for j in 0..d {
        g[(j, j)] += alpha;
    }
    let w = g.llt(Side::Lower).expect("positive definite").solve(&c);
    let w: Vec<Vec<f64>> = (0..d)
        .map(|j| (0..n).map(|i| w[(j, i)]).collect())
        .collect();
    let b = (0..n)
        .map(|i| y_mean[i] - (0..d).map(|j| w[j][i] * x_mean[j]).sum::<f64>())
        .collect();
    RefModel { w, b }
}

/// The real pairs ([x_t, u_t], x_{t+1} − x_t) of every trajectory.
fn real_pairs(trajs: &[Plain]) -> Vec<RefPair> {
    let mut out = vec![];
    for tr in trajs {
        for t in 0..tr.controls.len() {
            let z = tr.states[t]
                .iter()
                .chain(&tr.controls[t])
                .copied()
                .collect();
            let y = (0..tr.states[t].len())
                .map(|i| tr.states[t + 1][i] - tr.states[t][i])
                .collect();
            out.push((z, y));
        }
    }
    out
}

/// x̂_0 = x_0, x̂_{t+1} = model(x̂_t, u_t) along the recorded controls (T + 1 states).
fn ref_rollout(model: &RefModel, tr: &Plain) -> Vec<Vec<f64>> {
    let mut xs = vec![tr.states[0].clone()];
    for u in &tr.controls {
        let next = model.predict(xs.last().expect("x̂_0"), u);
        xs.push(next);
    }
    xs
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q) * (p - q))
        .sum::<f64>()
        .sqrt()
}

/// The authors' metric on one trajectory: sqrt(mean over k = 0…T−1 of ‖x̂_k − x_{k+1}‖²),
/// predicted and true states one step apart.
fn offset_error_one(xh: &[Vec<f64>], tr: &Plain) -> f64 {
    let steps = tr.controls.len();
    let s: f64 = (0..steps)
        .map(|k| distance(&xh[k], &tr.states[k + 1]).powi(2))
        .sum();
    (s / steps as f64).sqrt()
}

/// The aligned metric on one trajectory: sqrt(mean over t = 1…T of ‖x_t − x̂_t‖²).
fn aligned_error_one(xh: &[Vec<f64>], tr: &Plain) -> f64 {
    let steps = tr.controls.len();
    let s: f64 = (1..=steps)
        .map(|t| distance(&tr.states[t], &xh[t]).powi(2))
        .sum();
    (s / steps as f64).sqrt()
}

/// Which per-trajectory metric.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Metric {
    Offset,
    Aligned,
}

/// The mean over trajectories of a metric of `model`'s roll-outs.
fn ref_error(model: &RefModel, trajs: &[Plain], metric: Metric) -> f64 {
    let sum: f64 = trajs
        .iter()
        .map(|tr| {
            let xh = ref_rollout(model, tr);
            match metric {
                Metric::Offset => offset_error_one(&xh, tr),
                Metric::Aligned => aligned_error_one(&xh, tr),
            }
        })
        .sum();
    sum / trajs.len() as f64
}

/// mean over trajectories of sqrt(mean over t = 0…T of ‖x_t‖²).
fn mean_traj_pwr(trajs: &[Plain]) -> f64 {
    let sum: f64 = trajs
        .iter()
        .map(|tr| {
            let s: f64 = tr
                .states
                .iter()
                .map(|x| x.iter().map(|v| v * v).sum::<f64>())
                .sum();
            (s / tr.states.len() as f64).sqrt()
        })
        .sum();
    sum / trajs.len() as f64
}

/// What the reference varies to follow a key away from the authors' choice.
#[derive(Clone, Copy)]
struct RefOptions {
    /// Metric of the roll-out error threshold (authors: offset).
    filter: Metric,
    /// First step t of the synthetic pairs (authors: 0).
    synthetic_from: usize,
}

const AUTHORS: RefOptions = RefOptions {
    filter: Metric::Offset,
    synthetic_from: 0,
};

/// One refit's record. Row 0 is model_0; row n ≥ 1 holds the pairs generated from model_{n−1}
/// and the errors of model_n.
#[derive(Debug)]
struct RefRow {
    generated: usize,
    kept: usize,
    dataset_size: usize,
    offset: f64,
    aligned: f64,
    /// Deviations ‖x_{t+1} − x̂_t‖ of this row's candidates, with their t.
    deviations: Vec<(usize, f64)>,
    /// The two thresholds they were held against (power, error).
    thresholds: (f64, f64),
}

struct RefDad {
    rows: Vec<RefRow>,
    /// First strict minimum of the offset validation error over models 0…N−1.
    best: usize,
    /// Smallest |deviation − threshold| / threshold over every candidate and both thresholds.
    margin: f64,
}

/// The authors' DaD on `train`, selecting on `val`. The errors of model_N are computed too
/// (the authors never look at them; the `evaluate_last` key does).
fn reference_dad(train: &[Plain], val: &[Plain], iterations: usize, opt: RefOptions) -> RefDad {
    let mut data = real_pairs(train);
    let mut model = ref_ridge(&data, ALPHA);
    let power = mean_traj_pwr(train);
    let mut rows = vec![RefRow {
        generated: 0,
        kept: 0,
        dataset_size: data.len(),
        offset: ref_error(&model, val, Metric::Offset),
        aligned: ref_error(&model, val, Metric::Aligned),
        deviations: vec![],
        thresholds: (f64::NAN, f64::NAN),
    }];
    let mut margin = f64::INFINITY;
    for _ in 0..iterations {
        let rollouts: Vec<Vec<Vec<f64>>> = train.iter().map(|tr| ref_rollout(&model, tr)).collect();
        let per_traj: Vec<f64> = train
            .iter()
            .zip(&rollouts)
            .map(|(tr, xh)| match opt.filter {
                Metric::Offset => offset_error_one(xh, tr),
                Metric::Aligned => aligned_error_one(xh, tr),
            })
            .collect();
        let rollout_err = per_traj.iter().sum::<f64>() / train.len() as f64;
        let thresholds = (1.0 * power, 1.5 * rollout_err);
        let (mut generated, mut kept) = (0, 0);
        let mut deviations = vec![];
        for (tr, xh) in train.iter().zip(&rollouts) {
            // Candidates ([x̂_t, u_t] → x_{t+1} − x̂_t), t = synthetic_from…T−1.
            let steps = tr.controls.len();
            for (t, xt) in xh.iter().enumerate().take(steps).skip(opt.synthetic_from) {
                let next = &tr.states[t + 1];
                generated += 1;
                let dev = distance(next, xt);
                deviations.push((t, dev));
                for thr in [thresholds.0, thresholds.1] {
                    margin = margin.min((dev - thr).abs() / thr);
                }
                if dev < thresholds.0 && dev < thresholds.1 {
                    kept += 1;
                    let z = xt.iter().chain(&tr.controls[t]).copied().collect();
                    let y = next.iter().zip(xt).map(|(a, b)| a - b).collect();
                    data.push((z, y));
                }
            }
        }
        model = ref_ridge(&data, ALPHA);
        rows.push(RefRow {
            generated,
            kept,
            dataset_size: data.len(),
            offset: ref_error(&model, val, Metric::Offset),
            aligned: ref_error(&model, val, Metric::Aligned),
            deviations,
            thresholds,
        });
    }
    let mut best = 0;
    for n in 1..iterations {
        if rows[n].offset < rows[best].offset {
            best = n;
        }
    }
    RefDad { rows, best, margin }
}

/// Kept count of a row's candidates against `thresholds`, counting only steps t ≥ `from`.
fn count_kept(row: &RefRow, thresholds: (f64, f64), from: usize) -> usize {
    row.deviations
        .iter()
        .filter(|&&(t, dev)| t >= from && dev < thresholds.0 && dev < thresholds.1)
        .count()
}

// ---------------------------------------------------------------------------------------
// The crate
// ---------------------------------------------------------------------------------------

fn raw_ridge() -> Ridge {
    Ridge {
        alpha: ALPHA,
        standardize: true,
        penalty: Some(Penalty::Raw),
    }
}

fn crate_dad(dad: &Dad, train: &[Trajectory], val: &[Trajectory]) -> DadResult {
    let mut rng = stream(0, 0, Purpose::Dad, 0);
    dad.run(&raw_ridge(), train, val, None, 0, &mut rng)
        .expect("dad runs")
}

fn authors_dad() -> Dad {
    Dad {
        preset: Preset::Authors,
        iterations: ITERATIONS,
        ..Dad::default()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

// ---------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------

#[test]
fn authors_preset_matches_an_independent_reimplementation() {
    let (train, val) = authors_data();
    let want = reference_dad(&plain(&train), &plain(&val), ITERATIONS, AUTHORS);
    let got = crate_dad(&authors_dad(), &train, &val);
    eprintln!(
        "reference: kept {:?}, best {}, margin {:.3e}",
        want.rows.iter().map(|r| r.kept).collect::<Vec<_>>(),
        want.best,
        want.margin
    );
    // No candidate within 1e-9 (relative) of a threshold: round-off between two correct
    // implementations cannot flip a filter decision, so the counts must agree exactly.
    assert!(want.margin > 1e-9, "margin {}", want.margin);
    // The comparison means something: DaD keeps pairs and leaves the initial model.
    assert!(want.rows[1..].iter().all(|r| r.kept > 0));
    assert!(want.best > 0);

    assert_eq!(got.iterations.len(), ITERATIONS + 1);
    // Measured: kept 259, 262, 263, 268, 263, 269, 262, 263, 261, 262 of 300 generated per
    // iteration, model 1 selected, margin 1.8e-4, validation errors within 3.7e-14
    // (relative). A penalty on standardised coefficients instead of raw ones already moves
    // err_0 by 7.5e-6, so 1e-8 also pins the learner.
    let mut max_rel: f64 = 0.0;
    for (n, (g, w)) in got.iterations.iter().zip(&want.rows).enumerate() {
        assert_eq!(g.iteration, n);
        assert_eq!(g.generated, w.generated, "generated, iteration {n}");
        assert_eq!(g.kept, w.kept, "kept, iteration {n}");
        assert_eq!(
            g.dataset_size, w.dataset_size,
            "dataset size, iteration {n}"
        );
        if n < ITERATIONS {
            let r = rel(g.validation_error, w.offset);
            max_rel = max_rel.max(r);
            assert!(
                r < 1e-8,
                "iteration {n}: {} vs {}",
                g.validation_error,
                w.offset
            );
        }
    }
    eprintln!("max relative validation error difference {max_rel:.3e}");
    let last = &got.iterations[ITERATIONS];
    assert!(last.validation_error.is_nan(), "{last:?}");
    assert_eq!(got.best_iteration, want.best);
    assert!(rel(got.validation_error, want.rows[want.best].offset) < 1e-8);
}

#[test]
fn synthetic_from_zero_adds_one_pair_per_training_trajectory() {
    let (train, val) = authors_data();
    let want = reference_dad(&plain(&train), &plain(&val), 1, AUTHORS);
    let row = &want.rows[1];
    let passing_t0 = count_kept(row, row.thresholds, 0) - count_kept(row, row.thresholds, 1);
    // Every first step passes here, so the difference is one pair per trajectory.
    assert_eq!(passing_t0, train.len());
    let run = |from| {
        crate_dad(
            &Dad {
                synthetic_from: Some(from),
                iterations: 1,
                ..authors_dad()
            },
            &train,
            &val,
        )
    };
    let (zero, one) = (run(0), run(1));
    let (z, o) = (&zero.iterations[1], &one.iterations[1]);
    assert_eq!(z.generated - o.generated, train.len());
    assert_eq!(z.kept - o.kept, passing_t0);
    assert_eq!(o.kept, count_kept(row, row.thresholds, 1));
    assert_eq!(z.kept, row.kept);
}

#[test]
fn evaluate_last_makes_the_last_refit_a_candidate() {
    let (train, val) = authors_data();
    let want = reference_dad(&plain(&train), &plain(&val), ITERATIONS, AUTHORS);
    let run = |last, iterations| {
        crate_dad(
            &Dad {
                evaluate_last: Some(last),
                iterations,
                ..authors_dad()
            },
            &train,
            &val,
        )
    };
    let (with, without) = (run(true, ITERATIONS), run(false, ITERATIONS));
    let e = with.iterations[ITERATIONS].validation_error;
    let w = want.rows[ITERATIONS].offset;
    // Measured: relative difference 2.8e-14.
    eprintln!(
        "model_N validation error: crate {e}, reference {w}, rel {:.3e}",
        rel(e, w)
    );
    assert!(e.is_finite());
    assert!(rel(e, w) < 1e-12, "{e} vs {w}");
    // The selection runs over models 0…N.
    let mut best = 0;
    for n in 1..=ITERATIONS {
        if want.rows[n].offset < want.rows[best].offset {
            best = n;
        }
    }
    assert_eq!(with.best_iteration, best);
    assert!(without.iterations[ITERATIONS].validation_error.is_nan());
    assert!(without.best_iteration < ITERATIONS);
    // With N = 1 the last refit is the better model here (the reference's err_1 < err_0), so
    // the key alone decides whether it is returned.
    assert!(want.rows[1].offset < want.rows[0].offset);
    assert_eq!(run(true, 1).best_iteration, 1);
    assert_eq!(run(false, 1).best_iteration, 0);
}

#[test]
fn selection_error_aligned_uses_the_aligned_metric() {
    let (train, val) = authors_data();
    let want = reference_dad(&plain(&train), &plain(&val), ITERATIONS, AUTHORS);
    let run = |metric| {
        crate_dad(
            &Dad {
                selection_error: Some(metric),
                ..authors_dad()
            },
            &train,
            &val,
        )
    };
    let (aligned, offset) = (run(ErrorMetric::Aligned), run(ErrorMetric::Offset));
    for (n, row) in aligned.iterations.iter().enumerate().take(ITERATIONS) {
        assert_eq!(
            row.validation_error.to_bits(),
            row.validation_aligned_error.to_bits(),
            "iteration {n}"
        );
        assert!(rel(row.validation_aligned_error, want.rows[n].aligned) < 1e-8);
    }
    for (n, row) in offset.iterations.iter().enumerate().take(ITERATIONS) {
        assert!(rel(row.validation_error, want.rows[n].offset) < 1e-8);
        assert!(rel(row.validation_aligned_error, want.rows[n].aligned) < 1e-8);
    }
    // The filter does not depend on the selection metric.
    for (a, o) in aligned.iterations.iter().zip(&offset.iterations) {
        assert_eq!(a.kept, o.kept);
    }
    let last = &aligned.iterations[ITERATIONS];
    assert!(last.validation_error.is_nan() && last.validation_aligned_error.is_nan());
    let mut best = 0;
    for n in 1..ITERATIONS {
        if want.rows[n].aligned < want.rows[best].aligned {
            best = n;
        }
    }
    // Here the two metrics pick different models (measured: aligned 0, offset 1).
    eprintln!(
        "selected: aligned {}, offset {}",
        aligned.best_iteration, offset.best_iteration
    );
    assert_eq!(aligned.best_iteration, best);
    assert_eq!(offset.best_iteration, want.best);
    assert_ne!(best, want.best);
}

#[test]
fn filter_error_aligned_changes_the_kept_counts() {
    let (train, val) = authors_data();
    let (train_p, val_p) = (plain(&train), plain(&val));
    let offset = reference_dad(&train_p, &val_p, 1, AUTHORS);
    let aligned = reference_dad(
        &train_p,
        &val_p,
        ITERATIONS,
        RefOptions {
            filter: Metric::Aligned,
            ..AUTHORS
        },
    );
    let got = crate_dad(
        &Dad {
            filter_error: Some(ErrorMetric::Aligned),
            ..authors_dad()
        },
        &train,
        &val,
    );
    eprintln!(
        "iteration 1 kept: offset threshold {}, aligned threshold {} (crate {}); margin {:.3e}",
        offset.rows[1].kept, aligned.rows[1].kept, got.iterations[1].kept, aligned.margin
    );
    assert!(aligned.margin > 1e-9, "margin {}", aligned.margin);
    assert_ne!(aligned.rows[1].kept, offset.rows[1].kept);
    assert_eq!(got.iterations[1].kept, aligned.rows[1].kept);
    // And the whole run follows the reference with that threshold.
    for (n, (g, w)) in got.iterations.iter().zip(&aligned.rows).enumerate() {
        assert_eq!(
            (g.generated, g.kept),
            (w.generated, w.kept),
            "iteration {n}"
        );
        assert_eq!(g.dataset_size, w.dataset_size, "iteration {n}");
    }
}

#[test]
fn raw_penalty_is_scikit_learns_ridge() {
    let trajs = collinear_trajectories();
    let want = ref_ridge(&real_pairs(&plain(&trajs)), ALPHA);
    let pairs = PairSet::from_trajectories(3, 1, &trajs);
    let fit = |standardize, penalty| {
        Ridge {
            alpha: ALPHA,
            standardize,
            penalty: Some(penalty),
        }
        .fit(&pairs, 0)
        .expect("ridge fits")
    };
    // Points off the data's manifold u = K x, where the collinear direction shows.
    let points: Vec<([f64; 3], f64)> = vec![
        ([0.3, -1.0, 0.1], 0.7),
        ([-0.8, 2.0, -0.15], -0.4),
        ([0.0, 0.0, 0.0], 1.0),
    ];
    // Largest |crate − reference| over the Jacobian and prediction entries, relative to the
    // largest reference entry of each.
    let compare = |model: &dyn dad::learn::Model| -> f64 {
        let (wa, wb) = (
            Mat::from_fn(3, 3, |i, j| want.w[j][i] + if i == j { 1.0 } else { 0.0 }),
            Mat::from_fn(3, 1, |i, _| want.w[3][i]),
        );
        let (ga, gb) = model.jacobians(Col::zeros(3).as_ref(), Col::zeros(1).as_ref());
        let mut worst =
            ((&ga - &wa).norm_max() / wa.norm_max()).max((&gb - &wb).norm_max() / wb.norm_max());
        for (x, u) in &points {
            let y = model.predict(
                Col::from_fn(3, |j| x[j]).as_ref(),
                Col::from_fn(1, |_| *u).as_ref(),
            );
            let r = want.predict(x, &[*u]);
            let scale = r.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            for i in 0..3 {
                worst = worst.max((y[i] - r[i]).abs() / scale);
            }
        }
        worst
    };
    let raw = compare(fit(true, Penalty::Raw).as_ref());
    let raw_unscaled = compare(fit(false, Penalty::Raw).as_ref());
    let standardized = compare(fit(true, Penalty::Standardized).as_ref());
    eprintln!(
        "relative difference from scikit-learn's ridge: raw {raw:.3e}, raw unstandardised \
         {raw_unscaled:.3e}, standardised penalty {standardized:.3e}"
    );
    // Measured: raw 1.0e-9, raw without standardisation 1.8e-9 (the collinear direction is
    // set by α against a Gram eigenvalue near 1e-10, so round-off is amplified), standardised
    // penalty 0.62.
    assert!(raw < 1e-8, "raw {raw}");
    assert!(
        raw_unscaled < 1e-8,
        "raw, no standardisation {raw_unscaled}"
    );
    assert!(standardized > 1e-2, "standardised {standardized}");
}

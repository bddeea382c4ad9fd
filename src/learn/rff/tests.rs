//! Tests of the RFF learner, its fit and its model.
use super::*;
use crate::learn::normal::{solve_ridge, NormalEquations};
use crate::learn::ridge::Ridge;
use crate::learn::Model;

/// Σ aᵢbᵢ with eight independent partial sums (so the loop vectorises without reordering
/// a single sum).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    acc.iter().sum::<f64>() + tail
}

const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    send_sync::<Rff>();
    send_sync::<RffFit>();
    send_sync::<RffModel>();
};

/// x ∈ U[−3, 3]², u ∈ U[−1, 1], Δ = [sin(x₀ + u), cos(x₀)·sin(x₁)] + noise.
fn sine_pairs(n: usize, noise: f64, seed: u64) -> PairSet {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut p = PairSet::new(2, 1);
    for _ in 0..n {
        let x = Col::from_fn(2, |_| rng.random_range(-3.0..3.0f64));
        let u = Col::from_fn(1, |_| rng.random_range(-1.0..1.0f64));
        let delta = [(x[0] + u[0]).sin(), x[0].cos() * x[1].sin()];
        let next = Col::from_fn(2, |i| x[i] + delta[i] + noise * rng.random_range(-1.0..1.0));
        p.push(&x, &u, &next);
    }
    p
}

fn held_out_mse(model: &dyn Model, test: &PairSet) -> f64 {
    let mut se = 0.0;
    for r in 0..test.len() {
        let z = test.input(r);
        let x = Col::from_fn(2, |i| z[i]);
        let u = Col::from_fn(1, |_| z[2]);
        let y = model.predict(x.as_ref(), u.as_ref());
        for i in 0..2 {
            se += (y[i] - x[i] - test.target(r)[i]).powi(2);
        }
    }
    se / (2 * test.len()) as f64
}

fn kernel_mae(count: usize) -> f64 {
    let (d, sigma) = (5, 1.5);
    let f = RandomFeatures::draw(d, count, sigma, 11);
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let (mut pa, mut pb) = (vec![0.0; count], vec![0.0; count]);
    let mut err = 0.0;
    let pairs = 400;
    for _ in 0..pairs {
        let a: Vec<f64> = (0..d).map(|_| rng.sample(StandardNormal)).collect();
        let spread = rng.random_range(0.0..1.5);
        let b: Vec<f64> = a
            .iter()
            .map(|v| v + spread * rng.sample::<f64, _>(StandardNormal))
            .collect();
        f.map(&a, &mut pa);
        f.map(&b, &mut pb);
        let r2: f64 = a.iter().zip(&b).map(|(p, q)| (p - q) * (p - q)).sum();
        let k = (-r2 / (2.0 * sigma * sigma)).exp();
        err += (dot(&pa, &pb) - k).abs();
    }
    err / pairs as f64
}

#[test]
fn kernel_approximation_error_shrinks_with_feature_count() {
    let e: Vec<f64> = [100, 1000, 10000].iter().map(|&c| kernel_mae(c)).collect();
    eprintln!("rff kernel MAE at D = 100, 1000, 10000: {e:?}");
    // Monte-Carlo error ∝ 1/√D: each tenfold D should cut it by about √10 ≈ 3.2.
    assert!(e[0] > 2.0 * e[1], "{e:?}");
    assert!(e[1] > 2.0 * e[2], "{e:?}");
    assert!(e[2] < 0.02, "{e:?}");
}

#[test]
fn analytic_jacobians_match_central_differences() {
    let data = sine_pairs(800, 0.01, 3);
    for include_linear in [true, false] {
        let learner = Rff {
            features: 300,
            include_linear,
            ..Rff::default()
        };
        let model = learner.fit(&data, 5).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for _ in 0..5 {
            let x = Col::from_fn(2, |_| rng.random_range(-2.5..2.5));
            let u = Col::from_fn(1, |_| rng.random_range(-1.0..1.0f64));
            let (a, b) = model.jacobians(x.as_ref(), u.as_ref());
            let h = 1e-5;
            let mut worst = 0.0f64;
            for j in 0..3 {
                let (mut xp, mut xm, mut up, mut um) = (x.clone(), x.clone(), u.clone(), u.clone());
                if j < 2 {
                    xp[j] += h;
                    xm[j] -= h;
                } else {
                    up[0] += h;
                    um[0] -= h;
                }
                let fd = (model.predict(xp.as_ref(), up.as_ref())
                    - model.predict(xm.as_ref(), um.as_ref()))
                    / (2.0 * h);
                for i in 0..2 {
                    let an = if j < 2 { a[(i, j)] } else { b[(i, 0)] };
                    worst = worst.max((an - fd[i]).abs() / (1.0 + an.abs()));
                }
            }
            eprintln!("jacobian vs central difference, linear = {include_linear}: {worst:e}");
            assert!(worst < 1e-7, "linear = {include_linear}: {worst:e}");
        }
    }
}

#[test]
fn rff_fits_a_sine_map_ridge_cannot() {
    let train = sine_pairs(2000, 0.01, 6);
    let test = sine_pairs(500, 0.0, 7);
    let rff = Rff {
        features: 500,
        ..Rff::default()
    }
    .fit(&train, 8)
    .unwrap();
    let ridge = Ridge::default().fit(&train, 8).unwrap();
    let (e_rff, e_ridge) = (held_out_mse(&*rff, &test), held_out_mse(&*ridge, &test));
    eprintln!(
        "held-out MSE: rff {e_rff:e}, ridge {e_ridge:e}, ratio {:.0}",
        e_ridge / e_rff
    );
    assert!(e_ridge > 5.0 * e_rff, "rff {e_rff:e} vs ridge {e_ridge:e}");
}

fn probe(model: &dyn Model) -> Vec<f64> {
    let mut out = Vec::new();
    for t in 0..4 {
        let x = Col::from_fn(2, |i| 0.7 * t as f64 - 1.0 + 0.3 * i as f64);
        let u = Col::from_fn(1, |_| 0.2 * t as f64 - 0.3);
        out.extend(model.predict(x.as_ref(), u.as_ref()).iter());
        let (a, b) = model.jacobians(x.as_ref(), u.as_ref());
        out.extend(
            a.col_iter()
                .flat_map(|c| c.iter().copied().collect::<Vec<_>>()),
        );
        out.extend(b.col(0).iter());
    }
    out
}

#[test]
fn incremental_rows_match_one_batch_fit() {
    let p = sine_pairs(1300, 0.05, 9);
    let first = p.select(&(0..300).collect::<Vec<_>>());
    let learner = Rff {
        features: 200,
        ..Rff::default()
    };
    let mut batch = learner.start(&first, 1).unwrap();
    batch.add(&p.select(&(300..1300).collect::<Vec<_>>()));
    let mut pieces = learner.start(&first, 1).unwrap();
    let mut at = 300;
    for len in [1, 63, 256, 257, 300, 123] {
        pieces.add(&p.select(&(at..at + len).collect::<Vec<_>>()));
        at += len;
    }
    assert_eq!(at, 1300);
    assert_eq!((batch.rows(), pieces.rows()), (1300, 1300));
    let (a, b) = (
        probe(&batch.solve().unwrap()),
        probe(&pieces.solve().unwrap()),
    );
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs() / (1.0 + x.abs()))
        .fold(0.0, f64::max);
    eprintln!("incremental vs batch: {worst:e}");
    assert!(worst < 1e-9, "{worst:e}");
    // A clone keeps the rows so far and grows independently.
    let mut copy = batch.boxed_clone();
    copy.add(&first);
    assert_eq!((batch.rows(), copy.rows()), (1300, 1600));
}

#[test]
fn blocked_lower_gram_and_normal_equations_hold() {
    let p = sine_pairs(600, 0.05, 10);
    let learner = Rff {
        features: 150,
        alpha: 1e-3,
        ..Rff::default()
    };
    let fit = learner.start_fit(&p, 2).unwrap();
    let (d, nf) = (3, 150);
    let pw = nf + d + 1;
    // Ψ built row by row through the single-state map.
    let mut psi = Mat::<f64>::zeros(p.len(), pw);
    let mut y = Mat::<f64>::zeros(p.len(), 2);
    let (mut z, mut phi) = (vec![0.0; d], vec![0.0; nf]);
    for r in 0..p.len() {
        fit.scaler.apply(p.input(r), &mut z);
        fit.features.map(&z, &mut phi);
        for c in 0..nf {
            psi[(r, c)] = phi[c];
        }
        for c in 0..d {
            psi[(r, nf + c)] = z[c];
        }
        psi[(r, pw - 1)] = 1.0;
        y[(r, 0)] = p.target(r)[0];
        y[(r, 1)] = p.target(r)[1];
    }
    // 600 rows: two full blocks accumulated, 88 pending until the statistics are asked for.
    assert_eq!(fit.pending_z.len(), 88 * d);
    let NormalEquations { gram, cross, .. } = fit.statistics();
    let g = psi.transpose() * &psi;
    let c = psi.transpose() * &y;
    let scale = g.norm_max();
    for j in 0..pw {
        for i in j..pw {
            assert!((gram[(i, j)] - g[(i, j)]).abs() < 1e-12 * scale);
        }
    }
    assert!((&cross - &c).norm_max() < 1e-12 * c.norm_max());
    let model = fit.solve().unwrap();
    let _ = model;
    let w = solve_ridge(&gram, &cross, 1e-3 * p.len() as f64, true).unwrap();
    let mut a = g.clone();
    for i in 0..pw - 1 {
        a[(i, i)] += 1e-3 * p.len() as f64;
    }
    let res = &a * &w - &c;
    assert!(res.norm_l2() < 1e-9 * c.norm_l2(), "{:e}", res.norm_l2());
}

#[test]
fn bandwidth_is_the_multiplier_times_the_median_distance() {
    let p = sine_pairs(300, 0.0, 13);
    let s = Standardizer::from_pairs(&p);
    let mut sq = Vec::new();
    let (mut a, mut b) = (vec![0.0; 3], vec![0.0; 3]);
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            s.apply(p.input(i), &mut a);
            s.apply(p.input(j), &mut b);
            sq.push(
                a.iter()
                    .zip(&b)
                    .map(|(x, y)| (x - y) * (x - y))
                    .sum::<f64>(),
            );
        }
    }
    sq.sort_by(f64::total_cmp);
    let med = sq[sq.len() / 2].sqrt();
    let fit = Rff {
        features: 10,
        bandwidth: 2.5,
        ..Rff::default()
    }
    .start_fit(&p, 0)
    .unwrap();
    assert!((fit.sigma() - 2.5 * med).abs() < 1e-12 * med);
    // Beyond BANDWIDTH_SAMPLE rows a subsample is used: close to the full median.
    let big = sine_pairs(3000, 0.0, 14);
    let sub = median_distance(&big, &Standardizer::from_pairs(&big), 0);
    assert!((sub - med).abs() < 0.05 * med, "{sub} vs {med}");
    // One row: the √(2d) fallback.
    let one = p.select(&[0]);
    assert_eq!(
        median_distance(&one, &Standardizer::from_pairs(&one), 0),
        6f64.sqrt()
    );
}

#[test]
fn same_seed_same_model_other_seed_other_features() {
    let p = sine_pairs(200, 0.05, 15);
    let l = Rff {
        features: 50,
        ..Rff::default()
    };
    let (a, b, c) = (
        probe(&*l.fit(&p, 3).unwrap()),
        probe(&*l.fit(&p, 3).unwrap()),
        probe(&*l.fit(&p, 4).unwrap()),
    );
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn bad_data_is_an_error_not_a_panic() {
    let mut p = sine_pairs(10, 0.0, 16);
    assert_eq!(
        Rff::default().start(&PairSet::new(2, 1), 0).err(),
        Some(FitError::Empty)
    );
    p.inputs[4] = f64::INFINITY;
    assert_eq!(
        Rff::default().start(&p, 0).err(),
        Some(FitError::NonFinite("training pairs"))
    );
}

#[test]
fn validate_rejects_features_out_of_range() {
    for (f, ok) in [
        (0, false),
        (1, true),
        (1000, true),
        (20_000, true),
        (20_001, false),
    ] {
        let r = Rff {
            features: f,
            ..Rff::default()
        }
        .validate();
        assert_eq!(r.is_ok(), ok, "features = {f}");
        if let Err(e) = r {
            assert_eq!(e.field, "features");
        }
    }
}

#[test]
fn validate_rejects_non_positive_bandwidth() {
    for (v, ok) in [(0.0, false), (-1.0, false), (f64::NAN, false), (0.3, true)] {
        let r = Rff {
            bandwidth: v,
            ..Rff::default()
        }
        .validate();
        assert_eq!(r.is_ok(), ok, "bandwidth = {v}");
        if let Err(e) = r {
            assert_eq!(e.field, "bandwidth");
        }
    }
}

#[test]
fn validate_rejects_negative_alpha() {
    for (v, ok) in [
        (-1e-9, false),
        (f64::INFINITY, false),
        (0.0, true),
        (1.0, true),
    ] {
        let r = Rff {
            alpha: v,
            ..Rff::default()
        }
        .validate();
        assert_eq!(r.is_ok(), ok, "alpha = {v}");
        if let Err(e) = r {
            assert_eq!(e.field, "alpha");
        }
    }
}

#[test]
fn include_linear_parses_defaults_fill_in_and_unknown_keys_fail() {
    let r: Rff = toml::from_str("include_linear = false\nfeatures = 64").unwrap();
    assert_eq!(
        r,
        Rff {
            include_linear: false,
            features: 64,
            ..Rff::default()
        }
    );
    assert!(r.validate().is_ok());
    assert!(toml::from_str::<Rff>("include_linear = 1").is_err());
    assert!(toml::from_str::<Rff>("feature = 64").is_err());
    let p = sine_pairs(50, 0.0, 17);
    let m = r.fit(&p, 0).unwrap();
    assert_eq!((m.state_dim(), m.control_dim()), (2, 1));
}

/// Timings for the report: `cargo test --release --lib rff::tests::timing -- --ignored
/// --nocapture`. Prints only; no wall-clock assertion.
#[test]
#[ignore]
fn timing_fit_5000x25_d1000_and_predict() {
    use std::time::Instant;
    let (nx, nu, rows) = (21, 4, 5000);
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let mut p = PairSet::new(nx, nu);
    for _ in 0..rows {
        let x = Col::from_fn(nx, |_| rng.random_range(-1.0..1.0f64));
        let u = Col::from_fn(nu, |_| rng.random_range(-1.0..1.0f64));
        let next = Col::from_fn(nx, |i| x[i] + (x[(i + 1) % nx] + u[i % nu]).sin());
        p.push(&x, &u, &next);
    }
    let l = Rff::default();
    let t = Instant::now();
    let fit = l.start(&p, 1).unwrap();
    let t_start = t.elapsed();
    let t = Instant::now();
    let model = fit.solve().unwrap();
    let t_solve = t.elapsed();
    let x = Col::from_fn(nx, |i| 0.1 * i as f64 - 1.0);
    let u = Col::from_fn(nu, |i| 0.2 * i as f64);
    let calls = 20_000;
    let t = Instant::now();
    let mut acc = 0.0;
    for _ in 0..calls {
        acc += std::hint::black_box(model.predict(x.as_ref(), u.as_ref()))[0];
    }
    let t_pred = t.elapsed() / calls;
    let t = Instant::now();
    for _ in 0..2000 {
        acc += std::hint::black_box(model.jacobians(x.as_ref(), u.as_ref())).0[(0, 0)];
    }
    let t_jac = t.elapsed() / 2000;
    let t = Instant::now();
    let mut more = fit.boxed_clone();
    more.add(&p.select(&(0..1000).collect::<Vec<_>>()));
    let t_add = t.elapsed();
    // cos right after a faer product, with and without vzeroupper.
    let a = Mat::<f64>::from_fn(256, 25, |i, j| (i * 25 + j) as f64 * 1e-3);
    let b = Mat::<f64>::from_fn(25, 1000, |i, j| (i + j) as f64 * 1e-3);
    let mut c = Mat::<f64>::zeros(256, 1000);
    let mut time_cos = |clear: bool| {
        matmul(&mut c, Accum::Replace, &a, &b, 1.0, Par::Seq);
        if clear {
            clear_avx_upper();
        }
        let t = Instant::now();
        let mut s = 0.0;
        for j in 0..1000 {
            for v in c.col_as_slice(j) {
                s += v.cos();
            }
        }
        std::hint::black_box(s);
        t.elapsed().as_nanos() as f64 / 256_000.0
    };
    let dirty = time_cos(false);
    let clean = time_cos(true);
    eprintln!(
        "rff D=1000, 5000x25: start+add {t_start:?}, solve {t_solve:?}, add 1000 rows \
         {t_add:?}, predict {t_pred:?}/call, jacobians {t_jac:?}/call; cos after matmul: \
         {dirty:.1} ns/elem dirty, {clean:.1} ns/elem cleared ({acc:.1})"
    );
}

/// A model of D = 41 features (not a multiple of the feature chunk; padded to 11 chunks, an
/// odd number, so the kernels' last single chunk runs) on 3 inputs, n = 2.
fn odd_model() -> Box<dyn Model> {
    let data = sine_pairs(500, 0.01, 21);
    let learner = Rff {
        features: 41,
        ..Rff::default()
    };
    learner.fit(&data, 9).unwrap()
}

#[test]
fn batched_predictions_have_the_bits_of_single_ones_on_every_isa() {
    let model = odd_model();
    let Some(crate::learn::Fitted::Rff(rff)) = model.fitted() else {
        panic!("an rff fit gives an rff model")
    };
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let b = 11; // not a multiple of any lane count
    let x: Vec<f64> = (0..2 * b).map(|_| rng.random_range(-3.0..3.0)).collect();
    let u: Vec<f64> = (0..b).map(|_| rng.random_range(-1.0..1.0)).collect();
    let bits = |v: &[f64]| v.iter().map(|y| y.to_bits()).collect::<Vec<_>>();
    let mut want = vec![0.0; 2 * b];
    model.predict_batch(&x, &u, &mut want);
    for isa in crate::simd::Isa::supported() {
        let mut got = vec![0.0; 2 * b];
        block::predict(isa, &rff.layout, &x, &u, &mut got);
        assert_eq!(bits(&got), bits(&want), "{isa:?}");
    }
    // One state alone and the first three as a batch: the same bits.
    for k in 0..b {
        let xk = Col::from_fn(2, |i| x[2 * k + i]);
        let uk = Col::from_fn(1, |_| u[k]);
        let one = model.predict(xk.as_ref(), uk.as_ref());
        assert_eq!(bits(&[one[0], one[1]]), bits(&want[2 * k..2 * k + 2]));
    }
    let mut three = vec![0.0; 6];
    model.predict_batch(&x[..6], &u[..3], &mut three);
    assert_eq!(bits(&three), bits(&want[..6]));
}

#[test]
fn batched_predictions_match_the_formula_to_round_off() {
    let model = odd_model();
    let Some(crate::learn::Fitted::Rff(rff)) = model.fitted() else {
        panic!("an rff fit gives an rff model")
    };
    let (x, u) = (
        Col::from_fn(2, |i| 0.7 - 1.3 * i as f64),
        Col::from_fn(1, |_| 0.4),
    );
    let got = model.predict(x.as_ref(), u.as_ref());
    // x + Wᵀ[φ(z̃); z̃; 1] with libm's cos, summed plainly.
    let mut z = vec![0.0; 3];
    let raw = [x[0], x[1], u[0]];
    rff.scaler().apply(&raw, &mut z);
    let mut phi = vec![0.0; 41];
    rff.features().map(&z, &mut phi);
    let w = rff.weights();
    for i in 0..2 {
        let mut want = x[i] + w[(41 + 3, i)];
        for k in 0..41 {
            want += w[(k, i)] * phi[k];
        }
        for j in 0..3 {
            want += w[(41 + j, i)] * z[j];
        }
        assert!(
            (got[i] - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "{i}: {} vs {want}",
            got[i]
        );
    }
}

#[test]
fn the_gram_holds_the_same_rows_whatever_the_add_calls() {
    let p = sine_pairs(700, 0.05, 4);
    let learner = Rff {
        features: 64,
        ..Rff::default()
    };
    let one = learner.start_fit(&p, 3).unwrap();
    let mut parts = learner
        .start_fit(&p.select(&(0..100).collect::<Vec<_>>()), 3)
        .unwrap();
    // The same features and scaling (fixed by the first batch) are needed for equality:
    // give both fits the first batch's scaler and features.
    parts.scaler = one.scaler.clone();
    parts.features = one.features.clone();
    parts.lanes = one.lanes.clone();
    parts.stats.gram.fill(0.0);
    parts.stats.cross.fill(0.0);
    parts.pending_z.clear();
    parts.pending_y.clear();
    parts.stats.rows = 0;
    for (a, b) in [(0, 3), (3, 250), (250, 251), (251, 700)] {
        parts.add(&p.select(&(a..b).collect::<Vec<_>>()));
    }
    let bits = |m: &Mat<f64>| {
        (0..m.ncols())
            .flat_map(|j| (0..m.nrows()).map(move |i| (i, j)))
            .map(|(i, j)| m[(i, j)].to_bits())
            .collect::<Vec<_>>()
    };
    let NormalEquations {
        gram: g1,
        cross: c1,
        ..
    } = one.statistics();
    let NormalEquations {
        gram: g2,
        cross: c2,
        ..
    } = parts.statistics();
    assert_eq!(bits(&g1), bits(&g2));
    assert_eq!(bits(&c1), bits(&c2));
}

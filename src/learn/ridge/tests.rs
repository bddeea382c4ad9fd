//! Tests of [`super`].

use super::*;
use crate::learn::normal::solve_ridge;
use crate::learn::Model;
use rand::{Rng, SeedableRng};

fn linear_pairs(n: usize, noise: f64, seed: u64) -> PairSet {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut p = PairSet::new(2, 1);
    for _ in 0..n {
        let x = Col::from_fn(2, |_| rng.random_range(-3.0..3.0));
        let u = Col::from_fn(1, |_| rng.random_range(-1.0..1.0));
        let next = Col::from_fn(2, |i| {
            let lin = if i == 0 {
                0.9 * x[0] + 0.1 * x[1]
            } else {
                -0.2 * x[0] + 0.8 * x[1] + 0.5 * u[0]
            };
            lin + 0.3 + noise * rng.random_range(-1.0..1.0)
        });
        p.push(&x, &u, &next);
    }
    p
}

#[test]
fn recovers_a_noise_free_affine_system() {
    let p = linear_pairs(200, 0.0, 1);
    let m = Ridge {
        alpha: 1e-10,
        standardize: true,
        penalty: None,
    }
    .fit(&p, 0)
    .unwrap();
    let (a, b) = m.jacobians(Col::zeros(2).as_ref(), Col::zeros(1).as_ref());
    let want_a = [[0.9, 0.1], [-0.2, 0.8]];
    for i in 0..2 {
        for j in 0..2 {
            assert!((a[(i, j)] - want_a[i][j]).abs() < 1e-8);
        }
    }
    assert!((b[(1, 0)] - 0.5).abs() < 1e-8 && b[(0, 0)].abs() < 1e-8);
    let y = m.predict(Col::zeros(2).as_ref(), Col::zeros(1).as_ref());
    assert!((y[0] - 0.3).abs() < 1e-8);
}

#[test]
fn incremental_rows_match_one_batch_fit() {
    let p = linear_pairs(500, 0.1, 2);
    let rows: Vec<usize> = (0..200).collect();
    let rest: Vec<usize> = (200..500).collect();
    let first = p.select(&rows);
    let mut fit = Ridge::default().start(&first, 0).unwrap();
    fit.add(&p.select(&rest));
    // Same standardisation for the reference: start from `first`, add everything else at once.
    let m1 = fit.solve().unwrap();
    let mut f2 = Ridge::default().start(&first, 0).unwrap();
    for i in 200..500 {
        f2.add(&p.select(&[i]));
    }
    let m2 = f2.solve().unwrap();
    let x = Col::from_fn(2, |i| i as f64 + 0.5);
    let u = Col::from_fn(1, |_| 0.2);
    let (y1, y2) = (
        m1.predict(x.as_ref(), u.as_ref()),
        m2.predict(x.as_ref(), u.as_ref()),
    );
    assert!((&y1 - &y2).norm_l2() < 1e-10);
}

#[test]
fn normal_equations_hold_at_the_solution() {
    let p = linear_pairs(300, 0.5, 3);
    let fit = Ridge {
        alpha: 0.7,
        standardize: true,
        penalty: Some(Penalty::Standardized),
    }
    .start(&p, 0)
    .unwrap();
    // Rebuild G, C directly and check (G + αD) W = C.
    let s = Standardizer::from_pairs(&p);
    let mut phi = Mat::<f64>::zeros(p.len(), 4);
    let mut y = Mat::<f64>::zeros(p.len(), 2);
    let mut z = vec![0.0; 3];
    for r in 0..p.len() {
        s.apply(p.input(r), &mut z);
        for c in 0..3 {
            phi[(r, c)] = z[c];
        }
        phi[(r, 3)] = 1.0;
        y[(r, 0)] = p.target(r)[0];
        y[(r, 1)] = p.target(r)[1];
    }
    let g = phi.transpose() * &phi;
    let c = phi.transpose() * &y;
    let w = solve_ridge(&g, &c, 0.7, true).unwrap();
    let mut a = g.clone();
    for i in 0..3 {
        a[(i, i)] += 0.7;
    }
    let res = &a * &w - &c;
    assert!(res.norm_l2() < 1e-9 * c.norm_l2());
    // The learner's own fit is that solution.
    let m = fit.solve().unwrap();
    let (x, u) = (
        Col::from_fn(2, |i| 0.3 - i as f64),
        Col::from_fn(1, |_| 0.4),
    );
    let mut zin = vec![0.0; 3];
    s.apply(&[x[0], x[1], u[0]], &mut zin);
    let y = m.predict(x.as_ref(), u.as_ref());
    for k in 0..2 {
        let want = x[k] + w[(3, k)] + (0..3).map(|c| w[(c, k)] * zin[c]).sum::<f64>();
        assert!((y[k] - want).abs() < 1e-10);
    }
}

#[test]
fn raw_penalty_solves_scikit_learns_normal_equations() {
    // Inputs on very different scales, one nearly collinear with another, so the two
    // penalties give different models: raw must satisfy (XcᵀXc + αI) β = Xcᵀ yc in raw
    // units with the data's own centring (scikit-learn's `Ridge`, fit_intercept=True).
    let mut p = linear_pairs(300, 0.2, 5);
    for r in 0..p.len() {
        let w = p.input_dim();
        p.inputs[r * w] *= 40.0;
        p.inputs[r * w + 2] = 0.5 * p.inputs[r * w + 1] + 1e-4 * ((r % 7) as f64 - 3.0);
    }
    let alpha = 0.3;
    let fit = |penalty| {
        Ridge {
            alpha,
            standardize: true,
            penalty: Some(penalty),
        }
        .fit(&p, 0)
        .unwrap()
    };
    let (raw, standardized) = (fit(Penalty::Raw), fit(Penalty::Standardized));
    let (d, n, rows) = (3, 2, p.len());
    let mean_in: Vec<f64> = (0..d)
        .map(|c| (0..rows).map(|r| p.input(r)[c]).sum::<f64>() / rows as f64)
        .collect();
    let mean_out: Vec<f64> = (0..n)
        .map(|c| (0..rows).map(|r| p.target(r)[c]).sum::<f64>() / rows as f64)
        .collect();
    let xc = Mat::from_fn(rows, d, |r, c| p.input(r)[c] - mean_in[c]);
    let yc = Mat::from_fn(rows, n, |r, c| p.target(r)[c] - mean_out[c]);
    let (a, b) = raw.jacobians(Col::zeros(2).as_ref(), Col::zeros(1).as_ref());
    let beta = Mat::from_fn(d, n, |j, i| {
        if j < 2 {
            a[(i, j)] - if i == j { 1.0 } else { 0.0 }
        } else {
            b[(i, 0)]
        }
    });
    let mut lhs = xc.transpose() * &xc;
    for j in 0..d {
        lhs[(j, j)] += alpha;
    }
    let rhs = xc.transpose() * &yc;
    let res = (&lhs * &beta - &rhs).norm_l2();
    assert!(res < 1e-9 * rhs.norm_l2(), "residual {res}");
    // The intercept is ȳ − x̄ᵀβ: the prediction at the input mean is x̄ + ȳ.
    let (xm, um) = (
        Col::from_fn(2, |i| mean_in[i]),
        Col::from_fn(1, |_| mean_in[2]),
    );
    let y = raw.predict(xm.as_ref(), um.as_ref());
    for i in 0..n {
        assert!((y[i] - mean_in[i] - mean_out[i]).abs() < 1e-9);
    }
    // The standardised penalty is a different model on these inputs (measured: the
    // collinear pair's weights differ by far more than round-off).
    let (a2, b2) = standardized.jacobians(Col::zeros(2).as_ref(), Col::zeros(1).as_ref());
    let gap = (&a - &a2).norm_max().max((&b - &b2).norm_max());
    assert!(gap > 1e-3, "penalties agree to {gap}");
}

#[test]
fn non_finite_data_is_an_error_not_a_panic() {
    let mut p = linear_pairs(10, 0.0, 4);
    p.targets[3] = f64::NAN;
    assert_eq!(
        Ridge::default().start(&p, 0).err(),
        Some(FitError::NonFinite("training pairs"))
    );
}

#[test]
fn inputs_near_the_largest_floats_are_an_error_not_an_infinite_model() {
    // Finite, but their variance overflows: the standardisation would divide by ∞.
    let mut p = linear_pairs(10, 0.0, 4);
    let d = p.input_dim();
    p.inputs[0] = -1e308;
    p.inputs[d] = 1e308;
    assert_eq!(
        Ridge::default().start(&p, 0).err(),
        Some(FitError::NonFinite("input standardisation"))
    );
}

//! Paired statistics for comparing two methods on the same trials: mean and standard error,
//! ratios, the geometric mean of per-trial ratios with its interval, wins/losses with a
//! two-sided sign test, the Wilcoxon signed-rank test on the per-trial log ratios (exact
//! without ties, normal approximation with them), the exact McNemar test of two paired
//! yes/no outcomes, and Holm's step-down adjustment of a family of p-values.

/// Mean of `v` (NaN when empty).
pub fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.iter().sum::<f64>() / v.len() as f64
}

/// Sample standard deviation (n − 1), NaN for fewer than 2 values.
pub fn std(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// Standard error of the mean, std / √n.
pub fn stderr(v: &[f64]) -> f64 {
    std(v) / (v.len() as f64).sqrt()
}

/// Comparison of method B against method A on paired trials (lower is better).
#[derive(Debug, Clone, PartialEq)]
pub struct Paired {
    /// Number of pairs.
    pub n: usize,
    /// Mean of A.
    pub mean_a: f64,
    /// Mean of B.
    pub mean_b: f64,
    /// mean(B) / mean(A).
    pub ratio_of_means: f64,
    /// exp(mean(ln(B_i / A_i))): robust to one heavy-tailed trial.
    pub geometric_mean_ratio: f64,
    /// Smallest per-trial ratio B_i / A_i (the spread a mean hides).
    pub ratio_min: f64,
    /// Median per-trial ratio.
    pub ratio_median: f64,
    /// Largest per-trial ratio.
    pub ratio_max: f64,
    /// 95 % interval of `geometric_mean_ratio` ([`geometric_ratio_interval`]).
    pub interval: (f64, f64),
    /// Trials where B < A.
    pub wins: usize,
    /// Trials where B > A.
    pub losses: usize,
    /// Trials where B = A.
    pub ties: usize,
    /// Two-sided sign-test p-value on wins vs losses.
    pub sign_p: f64,
    /// Two-sided Wilcoxon signed-rank p-value on the per-trial log ratios ln(B_i / A_i) of
    /// the pairs where both are positive and finite: the scale of the geometric mean, so a
    /// capped crash counts as one large ratio, not as a difference that outweighs the rest.
    pub wilcoxon_p: f64,
}

/// Paired comparison of `b` against `a` (same length, same trial order).
pub fn paired(a: &[f64], b: &[f64]) -> Paired {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let logs: Vec<f64> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| **x > 0.0 && **y > 0.0)
        .map(|(x, y)| (y / x).ln())
        .collect();
    let wins = a.iter().zip(b).filter(|(x, y)| y < x).count();
    let losses = a.iter().zip(b).filter(|(x, y)| y > x).count();
    let ties = a.iter().zip(b).filter(|(x, y)| y == x).count();
    let mut ratios: Vec<f64> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| **x > 0.0 && **y > 0.0)
        .map(|(x, y)| y / x)
        .collect();
    ratios.sort_by(f64::total_cmp);
    let median = match ratios.len() {
        0 => f64::NAN,
        k if k % 2 == 1 => ratios[k / 2],
        k => 0.5 * (ratios[k / 2 - 1] + ratios[k / 2]),
    };
    Paired {
        n,
        mean_a: mean(a),
        mean_b: mean(b),
        ratio_of_means: mean(b) / mean(a),
        ratio_min: ratios.first().copied().unwrap_or(f64::NAN),
        ratio_median: median,
        ratio_max: ratios.last().copied().unwrap_or(f64::NAN),
        geometric_mean_ratio: if logs.is_empty() {
            f64::NAN
        } else {
            mean(&logs).exp()
        },
        interval: geometric_ratio_interval(a, b),
        wins,
        losses,
        ties,
        sign_p: sign_test(wins, losses),
        wilcoxon_p: wilcoxon(&logs),
    }
}

/// Two paired yes/no outcomes (a stable policy found, per trial) of methods A and B.
#[derive(Debug, Clone, PartialEq)]
pub struct PairedOutcomes {
    /// Pairs.
    pub n: usize,
    /// Trials where A said yes.
    pub a: usize,
    /// Trials where B said yes.
    pub b: usize,
    /// Trials where only A said yes.
    pub only_a: usize,
    /// Trials where only B said yes.
    pub only_b: usize,
    /// The exact two-sided McNemar p-value: the sign test on the discordant trials.
    pub p: f64,
}

/// McNemar's test of `b` against `a` (same length, same trial order).
pub fn mcnemar(a: &[bool], b: &[bool]) -> PairedOutcomes {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let count = |v: &[bool]| v.iter().filter(|x| **x).count();
    let only_a = a.iter().zip(b).filter(|(x, y)| **x && !**y).count();
    let only_b = a.iter().zip(b).filter(|(x, y)| !**x && **y).count();
    PairedOutcomes {
        n,
        a: count(a),
        b: count(b),
        only_a,
        only_b,
        p: sign_test(only_a, only_b),
    }
}

/// Holm's step-down adjustment of the family `p` (in any order): the k-th smallest
/// p-value of m becomes max over j ≤ k of min(1, (m − j + 1) p_(j)). Rejecting where the
/// adjusted value is below α keeps the chance of any false rejection in the family below
/// α. NaN p-values (no test) stay NaN and do not count in m.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    order.sort_by(|&i, &j| p[i].total_cmp(&p[j]));
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running = 0.0f64;
    for (k, &i) in order.iter().enumerate() {
        running = running.max(((m - k) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// The 97.5 % quantile of Student's t with `df` degrees of freedom: table values for
/// df ≤ 10, the Cornish–Fisher expansion beyond (error below 5e-4 at df = 11, falling as
/// 1/df⁴); NaN for df = 0.
pub fn t_quantile_975(df: usize) -> f64 {
    const TABLE: [f64; 10] = [
        12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281,
    ];
    if df == 0 {
        return f64::NAN;
    }
    if df <= TABLE.len() {
        return TABLE[df - 1];
    }
    let (z, n) = (1.959_963_985_f64, df as f64);
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    z + (z3 + z) / (4.0 * n)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * n * n)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * n * n * n)
}

/// 95 % interval of the geometric mean of the per-trial ratios b/a: a t interval on the
/// logs of the positive finite pairs, exponentiated; (NaN, NaN) with fewer than 2 pairs.
pub fn geometric_ratio_interval(a: &[f64], b: &[f64]) -> (f64, f64) {
    let logs: Vec<f64> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| **x > 0.0 && **y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(x, y)| (y / x).ln())
        .collect();
    if logs.len() < 2 {
        return (f64::NAN, f64::NAN);
    }
    let half = t_quantile_975(logs.len() - 1) * stderr(&logs);
    let m = mean(&logs);
    ((m - half).exp(), (m + half).exp())
}

/// Two-sided binomial sign test p-value for `w` successes against `l` failures.
pub fn sign_test(w: usize, l: usize) -> f64 {
    let n = w + l;
    if n == 0 {
        return 1.0;
    }
    let k = w.min(l);
    // P(X ≤ k) for X ~ Bin(n, 1/2), summed in log space.
    let mut total = 0.0;
    let mut log_c = 0.0f64; // ln C(n, 0)
    for i in 0..=k {
        if i > 0 {
            log_c += ((n - i + 1) as f64).ln() - (i as f64).ln();
        }
        total += (log_c - n as f64 * std::f64::consts::LN_2).exp();
    }
    (2.0 * total).min(1.0)
}

/// Two-sided Wilcoxon signed-rank p-value of the differences `d` (zeros dropped). Exact
/// (by counting rank sums) when there are no tied magnitudes and n ≤ 60; otherwise the
/// normal approximation with tie correction.
pub fn wilcoxon(d: &[f64]) -> f64 {
    wilcoxon_with(d, false)
}

fn wilcoxon_with(d: &[f64], force_normal: bool) -> f64 {
    let mut v: Vec<f64> = d
        .iter()
        .copied()
        .filter(|x| *x != 0.0 && x.is_finite())
        .collect();
    let n = v.len();
    if n == 0 {
        return 1.0;
    }
    v.sort_by(|x, y| x.abs().total_cmp(&y.abs()));
    // Average ranks over ties.
    let mut ranks = vec![0.0; n];
    let mut ties = false;
    let mut tie_term = 0.0;
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j + 1 < n && v[j + 1].abs() == v[i].abs() {
            j += 1;
        }
        let r = (i + j) as f64 / 2.0 + 1.0;
        for rank in ranks.iter_mut().take(j + 1).skip(i) {
            *rank = r;
        }
        let t = (j - i + 1) as f64;
        if t > 1.0 {
            ties = true;
            tie_term += t * t * t - t;
        }
        i = j + 1;
    }
    let w_plus: f64 = v
        .iter()
        .zip(&ranks)
        .filter(|(x, _)| **x > 0.0)
        .map(|(_, r)| r)
        .sum();
    let total = (n * (n + 1)) as f64 / 2.0;
    let w = w_plus.min(total - w_plus);
    if !ties && n <= 60 && !force_normal {
        // counts[s] = number of subsets of {1..n} with rank sum s.
        let max = n * (n + 1) / 2;
        let mut counts = vec![0.0f64; max + 1];
        counts[0] = 1.0;
        for r in 1..=n {
            for s in (r..=max).rev() {
                counts[s] += counts[s - r];
            }
        }
        let all: f64 = counts.iter().sum();
        let tail: f64 = counts.iter().take(w.floor() as usize + 1).sum();
        return (2.0 * tail / all).min(1.0);
    }
    let mean = total / 2.0;
    let var = (n * (n + 1) * (2 * n + 1)) as f64 / 24.0 - tie_term / 48.0;
    if var <= 0.0 {
        return 1.0;
    }
    let z = (w - mean + 0.5) / var.sqrt();
    (2.0 * normal_cdf(z)).min(1.0)
}

/// Standard normal CDF via erfc (Abramowitz–Stegun 7.1.26-class rational approximation
/// replaced by a continued fraction-free series good to ~1e-7).
fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / std::f64::consts::SQRT_2)
}

/// Complementary error function (Numerical Recipes' erfcc Chebyshev fit, |error| < 1.2e-7).
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_the_tables() {
        // Published 97.5 % points.
        for (df, want) in [
            (5, 2.5706),
            (11, 2.2010),
            (15, 2.1314),
            (29, 2.0452),
            (100, 1.9840),
        ] {
            let got = t_quantile_975(df);
            assert!((got - want).abs() < 1e-3, "df {df}: {got} vs {want}");
        }
        // Ratios of exactly 2 and 0.5 alternating: geometric mean 1, interval around it.
        let a = vec![1.0; 10];
        let b: Vec<f64> = (0..10)
            .map(|i| if i % 2 == 0 { 2.0 } else { 0.5 })
            .collect();
        let (lo, hi) = geometric_ratio_interval(&a, &b);
        assert!(lo < 1.0 && hi > 1.0 && (lo * hi - 1.0).abs() < 1e-12);
    }

    #[test]
    fn sign_test_matches_binomial_tails() {
        // 5 of 5 wins: p = 2 / 32.
        assert!((sign_test(5, 0) - 0.0625).abs() < 1e-12);
        assert!((sign_test(3, 2) - 1.0).abs() < 1e-12);
        // 8 vs 2: 2·(1 + 10 + 45)/1024.
        assert!((sign_test(8, 2) - 112.0 / 1024.0).abs() < 1e-12);
    }

    #[test]
    fn exact_wilcoxon_matches_hand_count() {
        // n = 4, all positive: W⁻ = 0, P(W ≤ 0) = 1/16, two-sided 1/8.
        assert!((wilcoxon(&[1.0, 2.0, 3.0, 4.0]) - 0.125).abs() < 1e-12);
        // Symmetric sample: p = 1.
        assert!(wilcoxon(&[-1.0, 1.5, -2.0, 2.5]) > 0.5);
    }

    #[test]
    fn normal_approximation_is_close_to_exact_for_moderate_n() {
        let d: Vec<f64> = (1..=20)
            .map(|i| if i % 3 == 0 { -(i as f64) } else { i as f64 })
            .collect();
        let exact = wilcoxon(&d);
        let approx = wilcoxon_with(&d, true);
        assert!((exact - approx).abs() < 0.01, "{exact} vs {approx}");
    }

    #[test]
    fn wilcoxon_reads_the_log_ratios_so_one_large_cost_does_not_outweigh_the_rest() {
        // Costs over ten decades: B is 20–29 % cheaper in nine trials and 10 % dearer in the
        // trial whose costs are largest. On raw differences that trial has the top rank
        // (W⁺ = 10 of 55, exact p = 0.084); on the log ratios it is the smallest (W⁺ = 1,
        // p = 4/1024).
        let a: Vec<f64> = (1..=10).map(|i| 10f64.powi(i)).collect();
        let mut b: Vec<f64> = a
            .iter()
            .enumerate()
            .map(|(i, x)| (0.8 - 0.01 * i as f64) * x)
            .collect();
        b[9] = 1.1 * a[9];
        let p = paired(&a, &b);
        let raw: Vec<f64> = a.iter().zip(&b).map(|(x, y)| y - x).collect();
        assert!(
            (wilcoxon(&raw) - 86.0 / 1024.0).abs() < 1e-12,
            "{}",
            wilcoxon(&raw)
        );
        assert!(
            (p.wilcoxon_p - 4.0 / 1024.0).abs() < 1e-12,
            "{}",
            p.wilcoxon_p
        );
        assert_eq!((p.wins, p.losses, p.ties), (9, 1, 0));
    }

    #[test]
    fn holm_multiplies_the_k_th_smallest_by_m_minus_k_and_keeps_the_order() {
        let adj = holm(&[0.01, 0.04, f64::NAN, 0.03, 0.5]);
        // m = 4: 0.01·4, 0.03·3 = 0.09, 0.04·2 = 0.08 → raised to 0.09, 0.5·1.
        assert!((adj[0] - 0.04).abs() < 1e-15);
        assert!((adj[3] - 0.09).abs() < 1e-15);
        assert!((adj[1] - 0.09).abs() < 1e-15);
        assert!((adj[4] - 0.5).abs() < 1e-15);
        assert!(adj[2].is_nan());
        assert_eq!(holm(&[0.6, 0.7]), vec![1.0, 1.0]);
    }

    #[test]
    fn mcnemar_counts_the_discordant_trials() {
        let a = [true, true, true, false, true, true];
        let b = [false, false, false, false, true, false];
        let t = mcnemar(&a, &b);
        assert_eq!((t.n, t.a, t.b, t.only_a, t.only_b), (6, 5, 1, 4, 0));
        assert!((t.p - 0.125).abs() < 1e-12);
    }

    #[test]
    fn geometric_mean_ratio_ignores_scale_of_one_outlier() {
        let a = [1.0, 1.0, 1.0, 1000.0];
        let b = [0.5, 0.5, 0.5, 500.0];
        let p = paired(&a, &b);
        assert!((p.geometric_mean_ratio - 0.5).abs() < 1e-12);
        assert_eq!((p.wins, p.losses), (4, 0));
        assert_eq!((p.ratio_min, p.ratio_median, p.ratio_max), (0.5, 0.5, 0.5));
        let q = paired(&[1.0, 2.0, 4.0], &[3.0, 1.0, 4.0]);
        assert_eq!((q.ratio_min, q.ratio_median, q.ratio_max), (0.5, 1.0, 3.0));
    }
}

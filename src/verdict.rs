//! The rule that turns paired trials into a verdict, stated once and used by `dad run`'s
//! summary and by `dad report` (docs/method.md, "Verdicts"):
//!
//! - a comparison of method B against method A reads the final iteration's **fresh cost**
//!   (the returned policy on roll-outs no selection saw), paired by trial;
//! - its test is the two-sided Wilcoxon signed-rank test on the per-trial log ratios
//!   ln(B_i / A_i), the scale of the geometric mean that states its size
//!   ([`crate::stats::paired`]);
//! - the p-values of one table (the summary's lines, the report's claims) are adjusted
//!   together by Holm's method, and the verdict reads the adjusted one;
//! - a geometric-mean ratio inside [`BAND`] is **no practical difference**, whatever p says;
//! - fewer than [`MIN_TRIALS`] pairs is **underpowered**, whatever the numbers;
//! - whether a trial found a stable policy is tested apart from its cost (McNemar,
//!   [`crate::stats::mcnemar`]): a crash is a stability outcome, not just a large cost.

use std::fmt::Write as _;

use crate::dagger::IterationRecord;
use crate::stats::{holm, mcnemar, paired, Paired, PairedOutcomes};

/// Significance level of every test.
pub const ALPHA: f64 = 0.05;
/// Pairs a verdict needs; fewer give [`Verdict::Underpowered`].
pub const MIN_TRIALS: usize = 30;
/// Geometric-mean ratios inside this band (inclusive) are no practical difference.
pub const BAND: (f64, f64) = (0.95, 1.05);

/// The rule in one paragraph, as the summary and the report print it.
pub const RULE: &str = "fresh cost of the returned policy, paired by trial; two-sided Wilcoxon \
    signed-rank test on the per-trial log ratios, Holm-adjusted over the table, at α = 0.05; a \
    geometric-mean ratio within [0.95, 1.05] is no practical difference whatever p says; fewer \
    than 30 trials is underpowered; stable policies are tested apart from cost (McNemar)";

/// What one paired comparison says, B against A (lower is better).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Fewer than [`MIN_TRIALS`] pairs.
    Underpowered,
    /// The geometric-mean ratio lies inside [`BAND`].
    NoPracticalDifference,
    /// B is significantly lower (better).
    Lower,
    /// B is significantly higher (worse).
    Higher,
    /// Neither.
    NoSignificantDifference,
}

impl Verdict {
    /// The verdict of `c` with its Holm-adjusted p-value `p_adjusted`.
    pub fn of(c: &Paired, p_adjusted: f64) -> Verdict {
        let r = c.geometric_mean_ratio;
        if c.n < MIN_TRIALS {
            Verdict::Underpowered
        } else if (BAND.0..=BAND.1).contains(&r) {
            Verdict::NoPracticalDifference
        } else if p_adjusted < ALPHA && r < 1.0 {
            Verdict::Lower
        } else if p_adjusted < ALPHA && r > 1.0 {
            Verdict::Higher
        } else {
            Verdict::NoSignificantDifference
        }
    }

    /// Plain words: "better", "worse", "no practical difference", …
    pub fn words(self) -> &'static str {
        match self {
            Verdict::Underpowered => "underpowered",
            Verdict::NoPracticalDifference => "no practical difference",
            Verdict::Lower => "better",
            Verdict::Higher => "worse",
            Verdict::NoSignificantDifference => "no significant difference",
        }
    }
}

/// The final iteration's value of `field` per trial for `method`, in trial order.
pub fn finals(
    records: &[IterationRecord],
    method: &str,
    field: fn(&IterationRecord) -> f64,
) -> Vec<f64> {
    let last = records
        .iter()
        .filter(|r| r.method == method)
        .map(|r| r.iteration)
        .max();
    let mut rows: Vec<&IterationRecord> = records
        .iter()
        .filter(|r| r.method == method && Some(r.iteration) == last)
        .collect();
    rows.sort_by_key(|r| r.trial);
    rows.into_iter().map(field).collect()
}

/// Per trial of `trials`, whether some iteration's policy of `method` survived every
/// evaluation roll-out (`stable_fraction` = 1): the trial "found a stable policy".
pub fn found_stable(records: &[IterationRecord], method: &str, trials: usize) -> Vec<bool> {
    let mut out = vec![false; trials];
    for r in records.iter().filter(|r| r.method == method) {
        if r.stable_fraction >= 1.0 {
            if let Some(v) = out.get_mut(r.trial as usize) {
                *v = true;
            }
        }
    }
    out
}

/// One comparison line of the summary: B against A.
struct Line {
    label: &'static str,
    a: &'static str,
    b: &'static str,
    /// Why the line has no test (the methods are missing, or nothing is held out).
    none: Option<&'static str>,
}

/// The verdict lines that end every `dad run` summary: DaD against DAgger and against the
/// null control `dagger_half`, DAgger against the expert and against doing nothing, each
/// under the rule ([`RULE`]) with the four p-values Holm-adjusted together. `split` says
/// whether DaD holds trajectories out (`dad.validation = "holdout"`); without a split the
/// null control is DAgger itself and its line says so. A line whose methods did not run is
/// left out.
pub fn summary_lines(records: &[IterationRecord], methods: &[String], split: bool) -> String {
    let has = |m: &str| methods.iter().any(|x| x == m);
    let lines = [
        Line {
            label: "DaD vs DAgger",
            a: "dagger",
            b: "dagger+dad",
            none: None,
        },
        Line {
            label: "DaD vs the null control",
            a: "dagger_half",
            b: "dagger+dad",
            none: (!split).then_some(
                "n/a: no split (dad.validation = \"train\": the null control is DAgger itself)",
            ),
        },
        Line {
            label: "DAgger vs the expert",
            a: "expert",
            b: "dagger",
            none: None,
        },
        Line {
            label: "DAgger vs doing nothing",
            a: "zero",
            b: "dagger",
            none: None,
        },
    ];
    let shown: Vec<&Line> = lines
        .iter()
        .filter(|l| has(l.a) && has(l.b) || l.none.is_some() && has(l.b))
        .collect();
    let fresh = |m: &str| finals(records, m, |r| r.fresh_cost);
    let tests: Vec<Option<Paired>> = shown
        .iter()
        .map(|l| l.none.is_none().then(|| paired(&fresh(l.a), &fresh(l.b))))
        .collect();
    let raw: Vec<f64> = tests
        .iter()
        .map(|t| t.as_ref().map_or(f64::NAN, |t| t.wilcoxon_p))
        .collect();
    let adjusted = holm(&raw);
    let trials = records
        .iter()
        .map(|r| r.trial as usize + 1)
        .max()
        .unwrap_or(0);
    let mut s = String::new();
    if shown.is_empty() {
        return s;
    }
    let _ = writeln!(s, "verdicts ({RULE}):");
    for ((l, t), p_adj) in shown.iter().zip(&tests).zip(&adjusted) {
        let Some(t) = t else {
            let _ = writeln!(s, "  {}: {}", l.label, l.none.unwrap_or(""));
            continue;
        };
        let v = Verdict::of(t, *p_adj);
        let head = match v {
            Verdict::Underpowered => format!(
                "underpowered ({} trials; a verdict needs {MIN_TRIALS}), as measured",
                t.n
            ),
            _ => v.words().to_string(),
        };
        let _ = write!(
            s,
            "  {}: {head}: {}'s fresh cost is {}x {}'s (geometric mean over {} trials, 95 % [{}, {}]), lower in {} and higher in {}; p {} (Holm {})",
            l.label,
            l.b,
            fmt(t.geometric_mean_ratio),
            l.a,
            t.n,
            fmt(t.interval.0),
            fmt(t.interval.1),
            t.wins,
            t.losses,
            p_value(t.wilcoxon_p),
            p_value(*p_adj),
        );
        let st: PairedOutcomes = mcnemar(
            &found_stable(records, l.a, trials),
            &found_stable(records, l.b, trials),
        );
        let _ = writeln!(
            s,
            "; found a stable policy in {}/{} trials against {}/{} (McNemar p {})",
            st.b,
            st.n,
            st.a,
            st.n,
            p_value(st.p)
        );
    }
    s
}

/// Four significant digits, or the value's own form when not finite (the summary's and
/// the report's numbers; the CSV files keep every digit).
pub fn fmt(v: f64) -> String {
    if !v.is_finite() {
        return crate::table::num(v);
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        let digits = if a >= 1.0 {
            (3 - a.log10().floor() as i32).max(0)
        } else if a == 0.0 {
            0
        } else {
            3 - a.log10().floor() as i32
        };
        format!("{v:.*}", digits as usize)
    }
}

/// A p-value for tables: `<0.001` below that, `n/a` for no test.
pub fn p_value(p: f64) -> String {
    if p.is_nan() {
        "n/a".into()
    } else if p < 1e-3 {
        "<0.001".into()
    } else {
        format!("{p:.3}")
    }
}

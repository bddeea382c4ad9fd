//! The paper's claims, one row each per DaD preset found, judged by the rule of
//! [`crate::verdict`] and the claim-specific rules stated in [`RULES`].
//!
//! Every p-value a verdict reads enters one family, the whole table: they are adjusted
//! together by Holm's method, and each row shows the raw and the adjusted value; the
//! verdict reads the adjusted one. A number shown only for context (the Erratic's fresh
//! cost, 3b's other learner) carries its raw p and no verdict.

use std::fmt::Write as _;

use super::{compare, fmt, p_value, tested, Comparison, Experiment, ALPHA, MIN_TRIALS};
use crate::stats::{holm, mcnemar, PairedOutcomes};
use crate::verdict::{found_stable, Verdict, RULE};

/// The claim-specific rules, printed above the table.
pub const RULES: &str = "A comparison claim (\"DaD beats DAgger\") is **reproduced** when `dagger+dad` is \
    better than `dagger` and also better than the null control `dagger_half` (DaD's split with no DaD \
    iterations); **split alone** when it beats `dagger` but not the null control; **reversed** when it is \
    worse than `dagger`; otherwise **not reproduced** (with no practical or no significant difference). \
    Where the preset holds nothing out (`dad.validation = \"train\"`) the null control is `dagger` itself \
    and its test is n/a. 2b: the per-trial ratio dad/dagger is higher with actuation noise than without \
    (paired by trial), testable only when 2a shows a gain. 3b: RFF against the linear learner on the \
    helicopter, paired by trial, once with DAgger alone and once with DaD. 6a: a trial \"found a stable \
    policy\" when some iteration's policy survived all its evaluation roll-outs; reproduced when `dagger` \
    found one in at most half the trials and `dagger+dad` in more (McNemar on the discordant trials). \
    6b: reproduced when DaD against DAgger shows no practical or no significant difference. 4: the \
    held-out multi-step test error instead of cost. 5: both methods found a stable policy in ≥ 90 % of \
    the trials (a count, no test).";

/// One test a verdict reads: a paired comparison or a paired yes/no outcome.
enum Test {
    Cost(Comparison),
    Stable(PairedOutcomes),
}

impl Test {
    fn p(&self) -> f64 {
        match self {
            Test::Cost(c) => c.wilcoxon_p,
            Test::Stable(s) => s.p,
        }
    }
    fn n(&self) -> usize {
        match self {
            Test::Cost(c) => c.n,
            Test::Stable(s) => s.n,
        }
    }
}

/// A test as a claim's row holds it, with the adjusted p filled in after the family is known.
struct Tested {
    label: String,
    test: Test,
    adjusted: f64,
}

impl Tested {
    fn new(label: impl Into<String>, test: Test) -> Self {
        Tested {
            label: label.into(),
            test,
            adjusted: f64::NAN,
        }
    }
    /// The cost verdict under the rule (a stable-outcome test has none: underpowered or not).
    fn verdict(&self) -> Verdict {
        match &self.test {
            Test::Cost(c) => Verdict::of(c, self.adjusted),
            Test::Stable(_) => Verdict::NoSignificantDifference,
        }
    }
    /// `label ratio [lo, hi], W/L/T, p raw (Holm adj)`.
    fn show(&self) -> String {
        match &self.test {
            Test::Cost(c) => format!("{} {}", self.label, tested(c, self.adjusted)),
            Test::Stable(s) => format!(
                "{} {}/{n}, {}/{n} (discordant {}, {}; McNemar p {} (Holm {}))",
                self.label,
                s.a,
                s.b,
                s.only_a,
                s.only_b,
                p_value(s.p),
                p_value(self.adjusted),
                n = s.n
            ),
        }
    }
}

/// A claim's row before its verdict: the tests its verdict reads, context, and the rule.
struct Row {
    figure: &'static str,
    says: &'static str,
    preset: &'static str,
    tests: Vec<Tested>,
    /// Numbers shown for context, or why a test is missing.
    context: Vec<String>,
    decide: Decide,
}

/// A claim's verdict from its tests (adjusted p filled in).
type Decide = fn(&[Tested]) -> String;

impl Row {
    /// A row with no tests yet.
    fn new(figure: &'static str, says: &'static str, preset: &'static str, decide: Decide) -> Self {
        Row {
            figure,
            says,
            preset,
            tests: Vec::new(),
            context: Vec::new(),
            decide,
        }
    }
}

/// Per-trial fresh costs.
fn fresh(e: &Experiment, m: &str) -> Vec<f64> {
    e.finals(m, |r| r.fresh_cost)
}

/// The experiment named `name` with `preset`.
fn get<'a>(all: &'a [Experiment], name: &str, preset: &str) -> Option<&'a Experiment> {
    all.iter()
        .find(|e| e.name() == name && e.preset() == preset)
}

/// Whether the claim has enough trials (every test of the row).
fn powered(tests: &[Tested]) -> bool {
    !tests.is_empty() && tests.iter().all(|t| t.test.n() >= MIN_TRIALS)
}

/// The not-reproduced verdict with its reason.
fn not_reproduced(v: Verdict) -> String {
    match v {
        Verdict::NoPracticalDifference => "not reproduced (no practical difference)".into(),
        _ => "not reproduced (no significant difference)".into(),
    }
}

/// "DaD beats DAgger": tests[0] dad/dagger, tests[1] (if the preset splits) dad/dagger_half.
fn decide_beats(t: &[Tested]) -> String {
    if !powered(t) {
        return "underpowered".into();
    }
    let main = t[0].verdict();
    match main {
        Verdict::Lower => match t.get(1).map(Tested::verdict) {
            Some(Verdict::Lower) | None => "reproduced".into(),
            Some(_) => "split alone".into(),
        },
        Verdict::Higher => "reversed".into(),
        v => not_reproduced(v),
    }
}

/// A one-test claim that B is better than A: reproduced / reversed / not reproduced.
fn decide_lower(t: &[Tested]) -> String {
    if !powered(t) {
        return "underpowered".into();
    }
    match t[0].verdict() {
        Verdict::Lower => "reproduced".into(),
        Verdict::Higher => "reversed".into(),
        v => not_reproduced(v),
    }
}

fn comparison_row(
    all: &[Experiment],
    name: &'static str,
    preset: &'static str,
    figure: &'static str,
    says: &'static str,
) -> Row {
    let mut row = Row::new(figure, says, preset, decide_beats);
    let Some(e) = get(all, name, preset) else {
        row.context.push(format!("no `{name}` result"));
        return row;
    };
    row.tests.push(Tested::new(
        "dad/dagger",
        Test::Cost(compare(&fresh(e, "dagger"), &fresh(e, "dagger+dad"))),
    ));
    if !e.splits() {
        row.context
            .push("dad/dagger_half n/a: no split (the null control is dagger)".into());
    } else if e.methods().iter().any(|m| m == "dagger_half") {
        row.tests.push(Tested::new(
            "dad/dagger_half",
            Test::Cost(compare(&fresh(e, "dagger_half"), &fresh(e, "dagger+dad"))),
        ));
    } else {
        row.context
            .push("dad/dagger_half: no null control in this run".into());
    }
    row
}

/// Per-trial dad / dagger of the fresh costs.
fn ratios(e: &Experiment) -> Vec<f64> {
    fresh(e, "dagger")
        .iter()
        .zip(fresh(e, "dagger+dad"))
        .map(|(a, b)| b / a)
        .collect()
}

/// 2b: DaD's gain is smaller with actuation noise than without (2a).
fn smaller_gain_with_noise(all: &[Experiment], preset: &'static str) -> Row {
    let mut row = Row::new(
        "2b",
        "… with less gain under actuation noise",
        preset,
        |t| {
            if !powered(t) {
                return "underpowered".into();
            }
            if t[0].verdict() != Verdict::Lower {
                return "not testable (no gain without noise)".into();
            }
            match t[1].verdict() {
                Verdict::Higher => "reproduced".into(),
                v => not_reproduced(v),
            }
        },
    );
    let (Some(a), Some(b)) = (
        get(all, "cartpole", preset),
        get(all, "cartpole_control_noise", preset),
    ) else {
        row.context
            .push("no `cartpole` / `cartpole_control_noise` result".into());
        return row;
    };
    row.tests.push(Tested::new(
        "dad/dagger without noise",
        Test::Cost(compare(&fresh(a, "dagger"), &fresh(a, "dagger+dad"))),
    ));
    // Paired by trial index (the same seeds): is dad/dagger higher with noise?
    row.tests.push(Tested::new(
        "(dad/dagger with noise)/(without)",
        Test::Cost(compare(&ratios(a), &ratios(b))),
    ));
    row
}

/// 3b: RFF beats the linear learner on the helicopter, with `method` (paired by trial: the
/// same seeds give the same initial data and evaluation roll-outs).
fn rff_beats_linear(
    all: &[Experiment],
    preset: &'static str,
    method: &'static str,
    figure: &'static str,
) -> Row {
    let mut row = Row::new(
        figure,
        "RFF beats the linear learner on the helicopter",
        preset,
        decide_lower,
    );
    let (Some(rff), Some(lin)) = (
        get(all, "helicopter", preset),
        get(all, "helicopter_linear", preset),
    ) else {
        row.context
            .push("no `helicopter` / `helicopter_linear` result".into());
        return row;
    };
    row.tests.push(Tested::new(
        "rff/linear",
        Test::Cost(compare(&fresh(lin, method), &fresh(rff, method))),
    ));
    row
}

/// Stable-policy outcomes of `dagger` (A) and `dagger+dad` (B).
fn stable_outcomes(e: &Experiment) -> PairedOutcomes {
    mcnemar(
        &found_stable(&e.rows, "dagger", e.trials()),
        &found_stable(&e.rows, "dagger+dad", e.trials()),
    )
}

/// 6a: with random exploration DAgger alone often finds no stable policy (and DaD does).
fn dagger_unstable_random(all: &[Experiment], preset: &'static str) -> Row {
    let mut row = Row::new(
        "6a",
        "with random exploration DAgger-only often finds no stable policy",
        preset,
        |t| {
            if !powered(t) {
                return "underpowered".into();
            }
            let Test::Stable(s) = &t[0].test else {
                return "not testable".into();
            };
            if 2 * s.a <= s.n && s.only_b > s.only_a && t[0].adjusted < ALPHA {
                "reproduced".into()
            } else {
                "not reproduced".into()
            }
        },
    );
    let Some(e) = get(all, "helicopter_random_explore", preset) else {
        row.context
            .push("no `helicopter_random_explore` result".into());
        return row;
    };
    row.tests.push(Tested::new(
        "found a stable policy: dagger, dagger+dad",
        Test::Stable(stable_outcomes(e)),
    ));
    row
}

/// 6b: without exploration roll-outs DaD makes no significant difference.
fn no_difference_without_exploration(all: &[Experiment], preset: &'static str) -> Row {
    let mut row = Row::new(
        "6b",
        "without exploration roll-outs DaD brings no significant gain",
        preset,
        |t| {
            if !powered(t) {
                return "underpowered".into();
            }
            match t[0].verdict() {
                Verdict::NoPracticalDifference | Verdict::NoSignificantDifference => {
                    "reproduced".into()
                }
                Verdict::Lower => "not reproduced (DaD better)".into(),
                _ => "not reproduced (DaD worse)".into(),
            }
        },
    );
    let Some(e) = get(all, "helicopter_no_explore", preset) else {
        row.context.push("no `helicopter_no_explore` result".into());
        return row;
    };
    row.tests.push(Tested::new(
        "dad/dagger",
        Test::Cost(compare(&fresh(e, "dagger"), &fresh(e, "dagger+dad"))),
    ));
    row
}

/// 4: on the Erratic DaD gives a better forward model (held-out multi-step test error).
fn better_forward_model(all: &[Experiment], preset: &'static str) -> Row {
    let mut row = Row::new(
        "4",
        "on the Erratic DaD gives a better forward model",
        preset,
        decide_lower,
    );
    let Some(e) = get(all, "erratic", preset) else {
        row.context.push("no `erratic` result".into());
        return row;
    };
    let test = |m: &str| e.finals(m, |r| r.test_error);
    row.tests.push(Tested::new(
        "test error dad/dagger",
        Test::Cost(compare(&test("dagger"), &test("dagger+dad"))),
    ));
    let cost = compare(&fresh(e, "dagger"), &fresh(e, "dagger+dad"));
    row.context.push(format!(
        "context: fresh cost dad/dagger {} [{}, {}], raw p {}",
        fmt(cost.geometric_mean_ratio),
        fmt(cost.interval.0),
        fmt(cost.interval.1),
        p_value(cost.wilcoxon_p)
    ));
    row
}

/// 5: on the Baxter arm both methods reach a stable policy (the gain is small).
fn both_stable_baxter(all: &[Experiment], preset: &'static str) -> Row {
    let mut row = Row::new(
        "5",
        "on the Baxter arm both reach a stable policy (small gain)",
        preset,
        |_| String::new(),
    );
    let Some(e) = get(all, "baxter", preset) else {
        row.context.push("no `baxter` result".into());
        row.decide = |_| "not testable".into();
        return row;
    };
    let s = stable_outcomes(e);
    let c = compare(&fresh(e, "dagger"), &fresh(e, "dagger+dad"));
    row.context.push(format!(
        "found a stable policy: dagger {}/{n}, dagger+dad {}/{n}; context: fresh cost dad/dagger {} [{}, {}], raw p {}",
        s.a,
        s.b,
        fmt(c.geometric_mean_ratio),
        fmt(c.interval.0),
        fmt(c.interval.1),
        p_value(c.wilcoxon_p),
        n = s.n
    ));
    // Both "reach a stable policy": in at least 90 % of the trials each.
    row.decide = if s.n < MIN_TRIALS {
        |_| "underpowered".into()
    } else if 10 * s.a >= 9 * s.n && 10 * s.b >= 9 * s.n {
        |_| "reproduced".into()
    } else {
        |_| "not reproduced".into()
    };
    row
}

/// Every claim's row for `preset`, in the paper's order.
fn rows(all: &[Experiment], preset: &'static str) -> Vec<Row> {
    vec![
        comparison_row(
            all,
            "cartpole",
            preset,
            "2a",
            "DAgger+DaD beats DAgger-only on the cartpole swing-up",
        ),
        comparison_row(
            all,
            "cartpole_rff",
            preset,
            "2a (RFF)",
            "… judged with a learner that can swing the pole up (RFF, `configs/cartpole_rff.toml`)",
        ),
        smaller_gain_with_noise(all, preset),
        comparison_row(
            all,
            "helicopter",
            preset,
            "3a",
            "DAgger+DaD beats DAgger-only dramatically on the helicopter (RFF)",
        ),
        rff_beats_linear(all, preset, "dagger", "3b (DAgger alone)"),
        rff_beats_linear(all, preset, "dagger+dad", "3b (with DaD)"),
        dagger_unstable_random(all, preset),
        no_difference_without_exploration(all, preset),
        better_forward_model(all, preset),
        both_stable_baxter(all, preset),
    ]
}

/// The presets of `all`, sorted.
fn presets(all: &[Experiment]) -> Vec<&'static str> {
    let mut presets: Vec<&'static str> = all.iter().map(|e| e.preset()).collect();
    presets.sort_unstable();
    presets.dedup();
    presets
}

/// The claims table, one row per claim and preset present, its p-values Holm-adjusted as
/// one family.
pub fn render(all: &[Experiment]) -> String {
    let mut table: Vec<Row> = presets(all)
        .into_iter()
        .flat_map(|p| rows(all, p))
        .collect();
    let raw: Vec<f64> = table
        .iter()
        .flat_map(|r| r.tests.iter().map(|t| t.test.p()))
        .collect();
    let mut adjusted = holm(&raw).into_iter();
    for t in table.iter_mut().flat_map(|r| r.tests.iter_mut()) {
        t.adjusted = adjusted.next().unwrap_or(f64::NAN);
    }
    let mut s = String::from("## Claims of the paper\n\n");
    let _ = writeln!(
        s,
        "Verdict rule: {RULE}. The family of the Holm adjustment is every p-value below that a verdict \
         reads ({} tests). {RULES}\n",
        raw.iter().filter(|p| !p.is_nan()).count()
    );
    s.push_str(
        "| figure | the paper says | preset | measured: ratio [95 %], W/L/T, p (Holm) | verdict |\n|---|---|---|---|---|\n",
    );
    for r in &table {
        let measured: Vec<String> = r
            .tests
            .iter()
            .map(Tested::show)
            .chain(r.context.iter().cloned())
            .collect();
        let verdict = if r.tests.is_empty() && r.context.iter().any(|c| c.starts_with("no `")) {
            "not testable".to_string()
        } else {
            (r.decide)(&r.tests)
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | **{verdict}** |",
            r.figure,
            r.says,
            r.preset,
            measured.join("; ")
        );
    }
    s
}

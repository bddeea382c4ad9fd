//! The paper's claims, one row each per DaD preset found, judged by stated rules.
//!
//! Rule for a comparison claim ("DaD beats DAgger"): the final fresh cost (the returned
//! policy on roll-outs no selection saw) of `dagger+dad` against `dagger`, paired by trial,
//! two-sided Wilcoxon signed-rank test at α = 0.05. With fewer than 30 trials the verdict is
//! **underpowered**, whatever the numbers. Otherwise: p < α and geometric mean ratio < 1 →
//! **reproduced**, unless the same test against the null control `dagger_half` (the same
//! split, no DaD) is not also significant in that direction → **split alone**; p < α and
//! ratio > 1 → **reversed**; else **not reproduced**. A claim whose experiment is missing is
//! **not testable**. The other claims' rules are stated in their rows.

use std::fmt::Write as _;

use super::{compare, fmt, p_value, Comparison, Experiment, ALPHA, MIN_TRIALS};

/// What a claim's row says.
struct Judged {
    measured: String,
    verdict: String,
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

/// `ratio [lo, hi], W/L/T, p`.
fn show(c: &Comparison) -> String {
    format!(
        "{} [{}, {}], {}/{}/{}, p {}",
        fmt(c.geometric_mean_ratio),
        fmt(c.interval.0),
        fmt(c.interval.1),
        c.wins,
        c.losses,
        c.ties,
        p_value(c.wilcoxon_p)
    )
}

/// Direction of a significant comparison: -1 better, +1 worse, 0 not significant.
fn direction(c: &Comparison) -> i32 {
    if c.wilcoxon_p < ALPHA && c.geometric_mean_ratio < 1.0 {
        -1
    } else if c.wilcoxon_p < ALPHA && c.geometric_mean_ratio > 1.0 {
        1
    } else {
        0
    }
}

/// The plain verdict of a comparison claim: underpowered below [`MIN_TRIALS`], else from
/// [`direction`].
fn verdict(c: &Comparison) -> &'static str {
    if c.n < MIN_TRIALS {
        return "underpowered";
    }
    match direction(c) {
        -1 => "reproduced",
        1 => "reversed",
        _ => "not reproduced",
    }
}

/// "DaD beats DAgger" on experiment `name` (the module's rule).
fn dad_beats_dagger(all: &[Experiment], name: &str, preset: &str) -> Judged {
    let Some(e) = get(all, name, preset) else {
        return missing(name);
    };
    let c = compare(&fresh(e, "dagger"), &fresh(e, "dagger+dad"));
    let half = e
        .methods()
        .iter()
        .any(|m| m == "dagger_half")
        .then(|| compare(&fresh(e, "dagger_half"), &fresh(e, "dagger+dad")));
    let mut measured = format!("dad/dagger {}", show(&c));
    if let Some(h) = &half {
        let _ = write!(measured, "; dad/dagger_half {}", show(h));
    }
    let split_alone = c.n >= MIN_TRIALS
        && direction(&c) == -1
        && half.as_ref().is_some_and(|h| direction(h) != -1);
    Judged {
        measured,
        verdict: if split_alone {
            "split alone"
        } else {
            verdict(&c)
        }
        .into(),
    }
}

fn missing(name: &str) -> Judged {
    Judged {
        measured: format!("no `{name}` result"),
        verdict: "not testable".into(),
    }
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
fn smaller_gain_with_noise(all: &[Experiment], preset: &str) -> Judged {
    let (Some(a), Some(b)) = (
        get(all, "cartpole", preset),
        get(all, "cartpole_control_noise", preset),
    ) else {
        return missing("cartpole / cartpole_control_noise");
    };
    let gain_a = compare(&fresh(a, "dagger"), &fresh(a, "dagger+dad"));
    // Paired by trial index (the same seeds): is dad/dagger higher with noise?
    let c = crate::stats::paired(&ratios(a), &ratios(b));
    let measured = format!(
        "dad/dagger without noise {}, with noise {}; with-noise ratio higher in {}/{} trials, p {}",
        fmt(gain_a.geometric_mean_ratio),
        fmt(compare(&fresh(b, "dagger"), &fresh(b, "dagger+dad")).geometric_mean_ratio),
        c.losses,
        c.n,
        p_value(c.wilcoxon_p)
    );
    let verdict = if gain_a.n < MIN_TRIALS {
        "underpowered"
    } else if direction(&gain_a) != -1 {
        "not testable (no gain without noise)"
    } else if c.wilcoxon_p < ALPHA && c.geometric_mean_ratio > 1.0 {
        "reproduced"
    } else {
        "not reproduced"
    };
    Judged {
        measured,
        verdict: verdict.into(),
    }
}

/// 3b: RFF beats the linear learner on the helicopter (DaD's models; paired by trial, the
/// same seeds give the same initial data and evaluation roll-outs).
fn rff_beats_linear(all: &[Experiment], preset: &str) -> Judged {
    let (Some(rff), Some(lin)) = (
        get(all, "helicopter", preset),
        get(all, "helicopter_linear", preset),
    ) else {
        return missing("helicopter / helicopter_linear");
    };
    let c = compare(&fresh(lin, "dagger+dad"), &fresh(rff, "dagger+dad"));
    let d = compare(&fresh(lin, "dagger"), &fresh(rff, "dagger"));
    Judged {
        measured: format!("rff/linear with DaD {}; without {}", show(&c), show(&d)),
        verdict: verdict(&c).into(),
    }
}

/// Trials in which some iteration's policy survived every evaluation roll-out.
fn found_stable(e: &Experiment, method: &str) -> Vec<bool> {
    let mut out = vec![false; e.trials()];
    for r in e.rows.iter().filter(|r| r.method == method) {
        if r.stable_fraction >= 1.0 {
            if let Some(v) = out.get_mut(r.trial as usize) {
                *v = true;
            }
        }
    }
    out
}

/// 6a: with random exploration DAgger alone often finds no stable policy (and DaD does).
fn dagger_unstable_random(all: &[Experiment], preset: &str) -> Judged {
    let Some(e) = get(all, "helicopter_random_explore", preset) else {
        return missing("helicopter_random_explore");
    };
    let (a, b) = (found_stable(e, "dagger"), found_stable(e, "dagger+dad"));
    let n = a.len();
    let count = |v: &[bool]| v.iter().filter(|x| **x).count();
    let only_dad = a.iter().zip(&b).filter(|(x, y)| !**x && **y).count();
    let only_dagger = a.iter().zip(&b).filter(|(x, y)| **x && !**y).count();
    let p = crate::stats::sign_test(only_dad, only_dagger);
    let verdict = if n < MIN_TRIALS {
        "underpowered"
    } else if 2 * count(&a) <= n && only_dad > only_dagger && p < ALPHA {
        "reproduced"
    } else {
        "not reproduced"
    };
    Judged {
        measured: format!(
            "found a stable policy: dagger {}/{n}, dagger+dad {}/{n} (only dad {only_dad}, only dagger {only_dagger}, sign p {})",
            count(&a),
            count(&b),
            p_value(p)
        ),
        verdict: verdict.into(),
    }
}

/// 6b: without exploration roll-outs DaD makes no significant difference.
fn no_difference_without_exploration(all: &[Experiment], preset: &str) -> Judged {
    let Some(e) = get(all, "helicopter_no_explore", preset) else {
        return missing("helicopter_no_explore");
    };
    let c = compare(&fresh(e, "dagger"), &fresh(e, "dagger+dad"));
    let verdict = if c.n < MIN_TRIALS {
        "underpowered"
    } else if direction(&c) == 0 {
        "reproduced"
    } else {
        "not reproduced"
    };
    Judged {
        measured: format!("dad/dagger {}", show(&c)),
        verdict: verdict.into(),
    }
}

/// 4: on the Erratic DaD gives a better forward model (held-out multi-step test error).
fn better_forward_model(all: &[Experiment], preset: &str) -> Judged {
    let Some(e) = get(all, "erratic", preset) else {
        return missing("erratic");
    };
    let test = |m: &str| e.finals(m, |r| r.test_error);
    let c = compare(&test("dagger"), &test("dagger+dad"));
    let cost = compare(&fresh(e, "dagger"), &fresh(e, "dagger+dad"));
    Judged {
        measured: format!(
            "test error dad/dagger {}; fresh cost {}",
            show(&c),
            show(&cost)
        ),
        verdict: verdict(&c).into(),
    }
}

/// 5: on the Baxter arm both methods reach a stable policy (the gain is small).
fn both_stable_baxter(all: &[Experiment], preset: &str) -> Judged {
    let Some(e) = get(all, "baxter", preset) else {
        return missing("baxter");
    };
    let (a, b) = (found_stable(e, "dagger"), found_stable(e, "dagger+dad"));
    let n = a.len();
    let count = |v: &[bool]| v.iter().filter(|x| **x).count();
    let c = compare(&fresh(e, "dagger"), &fresh(e, "dagger+dad"));
    // Both "reach a stable policy": in at least 90 % of the trials each.
    let verdict = if n < MIN_TRIALS {
        "underpowered"
    } else if 10 * count(&a) >= 9 * n && 10 * count(&b) >= 9 * n {
        "reproduced"
    } else {
        "not reproduced"
    };
    Judged {
        measured: format!(
            "found a stable policy: dagger {}/{n}, dagger+dad {}/{n}; dad/dagger fresh cost {}",
            count(&a),
            count(&b),
            show(&c)
        ),
        verdict: verdict.into(),
    }
}

/// The claims table, one row per claim and preset present.
pub fn render(all: &[Experiment]) -> String {
    let mut presets: Vec<&str> = all.iter().map(|e| e.preset()).collect();
    presets.sort_unstable();
    presets.dedup();
    let mut s = String::from("## Claims of the paper\n\n");
    s.push_str(
        "Verdict rule: the final fresh cost of `dagger+dad` against `dagger`, paired by trial, two-sided \
         Wilcoxon signed-rank test at α = 0.05; fewer than 30 trials → underpowered; p < α and geometric mean \
         ratio < 1 → reproduced, but **split alone** when the same test against the null control `dagger_half` \
         (DaD's split, no DaD iterations) is not also significant; p < α and ratio > 1 → reversed; otherwise not \
         reproduced. 2b: the per-trial log ratio is higher with noise (Wilcoxon, paired by trial), testable only \
         when 2a shows a gain. 3b: DaD's fresh cost with RFF against linear, paired by trial. 6a: a trial \"found a \
         stable policy\" when some iteration's policy survived all its evaluation roll-outs; reproduced when \
         `dagger` found one in at most half the trials and `dagger+dad` in significantly more (sign test on the \
         discordant trials). 6b: reproduced when the test finds no significant difference. 4: held-out \
         multi-step test error instead of cost. 5: both methods found a stable policy in ≥ 90 % of the trials.\n\n",
    );
    s.push_str(
        "| figure | the paper says | preset | measured | verdict |\n|---|---|---|---|---|\n",
    );
    type Judge = fn(&[Experiment], &str) -> Judged;
    let rows: [(&str, &str, Judge); 9] = [
        (
            "2a",
            "DAgger+DaD beats DAgger-only on the cartpole swing-up",
            |a, p| dad_beats_dagger(a, "cartpole", p),
        ),
        (
            "2a (RFF)",
            "… judged with a learner that can swing the pole up (RFF, `configs/cartpole_rff.toml`)",
            |a, p| dad_beats_dagger(a, "cartpole_rff", p),
        ),
        (
            "2b",
            "… with less gain under actuation noise",
            smaller_gain_with_noise,
        ),
        (
            "3a",
            "DAgger+DaD beats DAgger-only dramatically on the helicopter (RFF)",
            |a, p| dad_beats_dagger(a, "helicopter", p),
        ),
        (
            "3b",
            "RFF beats the linear learner on the helicopter",
            rff_beats_linear,
        ),
        (
            "6a",
            "with random exploration DAgger-only often finds no stable policy",
            dagger_unstable_random,
        ),
        (
            "6b",
            "without exploration roll-outs DaD brings no significant gain",
            no_difference_without_exploration,
        ),
        (
            "4",
            "on the Erratic DaD gives a better forward model",
            better_forward_model,
        ),
        (
            "5",
            "on the Baxter arm both reach a stable policy (small gain)",
            both_stable_baxter,
        ),
    ];
    for preset in presets {
        for (figure, says, judge) in rows {
            let j = judge(all, preset);
            let _ = writeln!(
                s,
                "| {figure} | {says} | {preset} | {} | **{}** |",
                j.measured, j.verdict
            );
        }
    }
    s
}

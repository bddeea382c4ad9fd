//! `dad report`: on a small real results tree its claims table has every claim's row and its
//! numbers are the ones recomputed from trials.csv; on hand-made 30-trial results its
//! verdicts follow the data and the rule (DaD better → reproduced, the methods' costs
//! swapped → reversed, DaD better than `dagger` only as much as the null control → split
//! alone; the test reads log ratios, not raw differences; Holm's adjustment over the table
//! can turn a raw p < 0.05 into no verdict; a ratio inside the practical band is no
//! practical difference; 3b is two rows; a preset without a split shows n/a for the null
//! control); bad folders exit 2 with one line naming the folder.

mod common;

use std::path::Path;

use common::{dad, small_run, FAST};

fn report(dirs: &[&Path], out: &Path) -> String {
    let mut cmd = dad();
    cmd.arg("report");
    for d in dirs {
        cmd.arg(d);
    }
    cmd.arg("--out").arg(out).assert().success();
    std::fs::read_to_string(out).unwrap()
}

/// The claims table's row for `figure` and `preset`.
fn claim<'a>(text: &'a str, figure: &str, preset: &str) -> &'a str {
    text.lines()
        .find(|l| l.starts_with(&format!("| {figure} |")) && l.contains(&format!("| {preset} |")))
        .unwrap_or_else(|| panic!("no claim row {figure} {preset} in\n{text}"))
}

/// Final-iteration fresh costs per trial of `method` from trials.csv.
fn fresh(trials: &str, method: &str, last: usize) -> Vec<f64> {
    let mut lines = trials.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (m, it, f) = (col("method"), col("iteration"), col("fresh_cost"));
    lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|c| c[m] == method && c[it] == last.to_string())
        .map(|c| c[f].parse().unwrap())
        .collect()
}

#[test]
fn report_on_a_small_run_has_every_claim_and_the_numbers_of_trials_csv() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("cartpole");
    small_run(&run);
    let text = report(&[dir.path()], &dir.path().join("REPORT.md"));
    for figure in [
        "2a",
        "2a (RFF)",
        "2b",
        "3a",
        "3b (DAgger alone)",
        "3b (with DaD)",
        "6a",
        "6b",
        "4",
        "5",
    ] {
        let row = claim(&text, figure, "authors");
        assert!(row.contains("**"), "{row}");
    }
    // 2 trials: underpowered; the systems that were not run: not testable.
    assert!(claim(&text, "2a", "authors").ends_with("**underpowered** |"));
    assert!(claim(&text, "3a", "authors").contains("**not testable**"));
    // The geometric mean ratio printed for 2a, recomputed from trials.csv (iteration 1 is
    // the last of FAST's 2).
    let trials = std::fs::read_to_string(run.join("trials.csv")).unwrap();
    let (a, b) = (fresh(&trials, "dagger", 1), fresh(&trials, "dagger+dad", 1));
    assert_eq!(a.len(), 2);
    let g = (a.iter().zip(&b).map(|(x, y)| (y / x).ln()).sum::<f64>() / 2.0).exp();
    let shown = dad::report::fmt(g);
    assert!(
        claim(&text, "2a", "authors").contains(&format!("dad/dagger {shown} [")),
        "{shown} not in {}",
        claim(&text, "2a", "authors")
    );
}

/// A hand-made finished 30-trial cartpole result in `dir`: the config of a real small run
/// (trials set to 30), and a trials.csv whose final fresh costs are `dagger`, `half` and
/// `dad` per trial.
fn fake_result(dir: &Path, template: &Path, dagger: &[f64], half: &[f64], dad: &[f64]) {
    fake_result_of(
        dir,
        template,
        &[
            ("dagger", dagger),
            ("dagger_half", half),
            ("dagger+dad", dad),
        ],
    );
}

/// [`fake_result`] with any methods (the reference rows `expert` and `zero` included).
fn fake_result_of(dir: &Path, template: &Path, methods: &[(&str, &[f64])]) {
    std::fs::create_dir_all(dir).unwrap();
    let config = std::fs::read_to_string(template.join("config.toml"))
        .unwrap()
        .replace("trials = 2\n", "trials = 30\n");
    std::fs::write(dir.join("config.toml"), config).unwrap();
    let mut csv = String::from("trial,method,iteration,cost,best_cost,fresh_cost,stable_fraction,validation_error,test_error,dataset_size,status,seconds\n");
    for &(method, costs) in methods {
        for (t, c) in costs.iter().enumerate() {
            csv.push_str(&format!(
                "{t},{method},0,{c},{c},{c},1,0.1,0.1,40,ok,0.001\n"
            ));
        }
    }
    std::fs::write(dir.join("trials.csv"), csv).unwrap();
    std::fs::write(dir.join("done"), "0\n").unwrap();
}

/// The 2a row of a report on one hand-made cartpole result.
fn verdict_2a(dir: &Path, template: &Path, name: &str, costs: [&[f64]; 3]) -> String {
    let d = dir.join(name);
    fake_result(&d, template, costs[0], costs[1], costs[2]);
    let text = report(&[&d], &dir.join(format!("{name}.md")));
    claim(&text, "2a", "authors").to_string()
}

#[test]
fn report_verdicts_follow_the_data() {
    let dir = tempfile::tempdir().unwrap();
    let template = dir.path().join("template");
    small_run(&template);
    let base: Vec<f64> = (0..30).map(|t| 100.0 + t as f64).collect();
    let better: Vec<f64> = base.iter().map(|c| 0.9 * c).collect();
    let v = |name: &str, costs: [&[f64]; 3]| verdict_2a(dir.path(), &template, name, costs);
    assert!(v("better", [&base, &base, &better]).ends_with("**reproduced** |"));
    // The same data with the methods' costs swapped.
    assert!(v("swapped", [&better, &better, &base]).ends_with("**reversed** |"));
    // DaD beats dagger, but no more than the null control does.
    assert!(v("split", [&base, &better, &better]).ends_with("**split alone** |"));
    // No difference at all: a ratio of 1 is inside the practical band.
    assert!(v("same", [&base, &base, &base])
        .ends_with("**not reproduced (no practical difference)** |"));
}

#[test]
fn a_consistent_gain_inside_the_practical_band_is_no_practical_difference() {
    let dir = tempfile::tempdir().unwrap();
    let template = dir.path().join("template");
    small_run(&template);
    let base: Vec<f64> = (0..30).map(|t| 100.0 + t as f64).collect();
    // 2 % cheaper in every trial: p < 0.001, but 0.98 lies inside [0.95, 1.05].
    let slightly: Vec<f64> = base.iter().map(|c| 0.98 * c).collect();
    let row = verdict_2a(dir.path(), &template, "band", [&base, &base, &slightly]);
    assert!(row.contains("p <0.001"), "{row}");
    assert!(
        row.ends_with("**not reproduced (no practical difference)** |"),
        "{row}"
    );
    // 6 % cheaper: outside the band, reproduced.
    let more: Vec<f64> = base.iter().map(|c| 0.94 * c).collect();
    let row = verdict_2a(dir.path(), &template, "outside", [&base, &base, &more]);
    assert!(row.ends_with("**reproduced** |"), "{row}");
}

#[test]
fn the_test_reads_log_ratios_so_the_trials_with_the_largest_costs_do_not_decide() {
    let dir = tempfile::tempdir().unwrap();
    let template = dir.path().join("template");
    small_run(&template);
    // Costs over ten decades; DaD 20 % cheaper in the 20 cheapest trials and 10 % dearer in
    // the 10 dearest. Raw differences are ranked by the dear trials (p = 0.66); the log
    // ratios see 20 gains and 10 smaller losses (p < 0.001, geometric mean 0.89).
    let base: Vec<f64> = (0..30).map(|i| 10f64.powf(i as f64 / 3.0)).collect();
    let with_dad: Vec<f64> = base
        .iter()
        .enumerate()
        .map(|(i, c)| if i < 20 { 0.8 * c } else { 1.1 * c })
        .collect();
    let raw: Vec<f64> = base.iter().zip(&with_dad).map(|(a, b)| b - a).collect();
    assert!(dad::stats::wilcoxon(&raw) > 0.5);
    let row = verdict_2a(dir.path(), &template, "scales", [&base, &base, &with_dad]);
    assert!(row.contains("dad/dagger 0.8896 ["), "{row}");
    assert!(row.ends_with("**reproduced** |"), "{row}");
}

#[test]
fn holm_over_the_table_turns_a_raw_p_below_0_05_into_no_significant_difference() {
    let dir = tempfile::tempdir().unwrap();
    let template = dir.path().join("template");
    small_run(&template);
    // Per-trial log ratios ±0.02·r for r = 1…30, positive for r ≤ 14 and r = 26: W⁺ = 131,
    // exact p = 0.0364, geometric mean 0.873. The row's two tests (against dagger and the
    // null control, which here has dagger's costs) are the table's family: Holm doubles
    // the smaller p to 0.0729.
    let base: Vec<f64> = (0..30).map(|t| 100.0 + t as f64).collect();
    let with_dad: Vec<f64> = base
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let r = (i + 1) as f64;
            let up = i < 14 || i == 25;
            c * (if up { 0.02 * r } else { -0.02 * r }).exp()
        })
        .collect();
    let row = verdict_2a(dir.path(), &template, "holm", [&base, &base, &with_dad]);
    assert!(row.contains("p 0.036 (Holm 0.073)"), "{row}");
    assert!(
        row.ends_with("**not reproduced (no significant difference)** |"),
        "{row}"
    );
}

#[test]
fn rff_against_linear_is_two_rows_and_a_preset_without_a_split_has_no_null_control() {
    let dir = tempfile::tempdir().unwrap();
    let template = dir.path().join("template");
    small_run(&template);
    let base: Vec<f64> = (0..30).map(|t| 100.0 + t as f64).collect();
    let half: Vec<f64> = base.iter().map(|c| 0.5 * c).collect();
    let double: Vec<f64> = base.iter().map(|c| 2.0 * c).collect();
    let results = dir.path().join("results");
    // RFF: DAgger alone half the linear learner's cost, with DaD double it.
    let write = |name: &str, dagger: &[f64], with_dad: &[f64], aligned: bool| {
        let d = results.join(name);
        fake_result(&d, &template, dagger, dagger, with_dad);
        let path = d.join("config.toml");
        let mut config = std::fs::read_to_string(&path)
            .unwrap()
            .replace("name = \"cartpole\"", &format!("name = \"{name}\""));
        if aligned {
            config = config
                .replace("preset = \"authors\"", "preset = \"aligned\"")
                .replace("validation = \"holdout\"", "validation = \"train\"");
        }
        std::fs::write(path, config).unwrap();
    };
    write("helicopter", &half, &double, false);
    write("helicopter_linear", &base, &base, false);
    write("cartpole", &base, &half, true);
    let text = report(&[&results], &dir.path().join("REPORT.md"));
    assert!(claim(&text, "3b (DAgger alone)", "authors").ends_with("**reproduced** |"));
    assert!(claim(&text, "3b (with DaD)", "authors").ends_with("**reversed** |"));
    let row = claim(&text, "2a", "aligned");
    assert!(row.contains("dad/dagger_half n/a: no split"), "{row}");
    assert!(!row.contains("dad/dagger_half 0.5"), "{row}");
    assert!(row.ends_with("**reproduced** |"), "{row}");
    let overview = text
        .lines()
        .find(|l| l.starts_with("| cartpole | aligned |"))
        .unwrap();
    assert!(overview.ends_with("| n/a: no split |"), "{overview}");
}

#[test]
fn the_expert_table_counts_the_trials_within_1_5_times_the_expert() {
    let dir = tempfile::tempdir().unwrap();
    let template = dir.path().join("template");
    small_run(&template);
    let expert = vec![100.0; 30];
    // 27 trials at 1.01× the expert, two at 8×, one at 300×.
    let dagger: Vec<f64> = (0..30)
        .map(|t| match t {
            3 | 17 => 800.0,
            25 => 30_000.0,
            _ => 101.0,
        })
        .collect();
    // Half at the expert, half at 1.5× (the bound counts as within) or just above it.
    let at = |above: f64| -> Vec<f64> {
        (0..30)
            .map(|t| if t % 2 == 0 { 100.0 } else { 150.0 + above })
            .collect()
    };
    let (on_bound, above) = (at(0.0), at(1.0));
    let table_row = |dad: &[f64], name: &str, method: &str| {
        let d = dir.path().join(name);
        let methods: [(&str, &[f64]); 4] = [
            ("dagger", &dagger),
            ("dagger_half", &dagger),
            ("dagger+dad", dad),
            ("expert", &expert),
        ];
        fake_result_of(&d, &template, &methods);
        let text = report(&[&d], &dir.path().join(format!("{name}.md")));
        let head = text
            .find("| fresh cost over the expert's, per trial |")
            .unwrap_or_else(|| panic!("no expert table in\n{text}"));
        text[head..]
            .lines()
            .find(|l| l.starts_with(&format!("| {method} |")))
            .unwrap_or_else(|| panic!("no {method} row in\n{text}"))
            .to_string()
    };
    assert_eq!(
        table_row(&on_bound, "bound", "dagger"),
        "| dagger | 30 | 27 | 1.010 | 300.0 |"
    );
    assert_eq!(
        table_row(&on_bound, "bound", "dagger+dad"),
        "| dagger+dad | 30 | 30 | 1.250 | 1.500 |"
    );
    assert_eq!(
        table_row(&above, "above", "dagger+dad"),
        "| dagger+dad | 30 | 15 | 1.255 | 1.510 |"
    );
}

#[test]
fn bad_folders_exit_2_naming_the_folder() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let run = dir.path().join("run");
    small_run(&run);
    let half = dir.path().join("half");
    std::fs::create_dir_all(&half).unwrap();
    for f in ["config.toml", "trials.csv"] {
        std::fs::copy(run.join(f), half.join(f)).unwrap();
    }
    let other = dir.path().join("other");
    dad()
        .args(["run", "configs/cartpole.toml", "--quiet"])
        .args(FAST)
        .args(["--set", "experiment.seed=1", "--out"])
        .arg(&other)
        .assert()
        .success();
    let fails = |dirs: &[&Path], want: &str| {
        let mut cmd = dad();
        cmd.arg("report");
        for d in dirs {
            cmd.arg(d);
        }
        let out = cmd
            .arg("--out")
            .arg(dir.path().join("r.md"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(want), "{err}");
        assert!(!dir.path().join("r.md").exists());
    };
    fails(
        &[&empty],
        &format!("{}: not a dad result folder", empty.display()),
    );
    fails(
        &[&half],
        &format!("{}: half-written result", half.display()),
    );
    let alpha = dir.path().join("alpha");
    dad()
        .args(["run", "configs/cartpole.toml", "--quiet"])
        .args(FAST)
        .args(["--set", "learner.ridge.alpha=0.001", "--out"])
        .arg(&alpha)
        .assert()
        .success();
    fails(&[&run, &alpha], "a different config");
    fails(&[&run, &run], "the same seed twice");
}

#[test]
fn report_pools_the_seeds_of_a_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    dad()
        .args([
            "sweep",
            "configs/cartpole.toml",
            "--seeds",
            "0..2",
            "--quiet",
        ])
        .args(FAST)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let text = report(&[&out], &dir.path().join("REPORT.md"));
    // 2 seeds × 2 trials: one experiment of 4 trials, 4 pairs in the 2a comparison.
    assert!(text.contains("4 trials (seeds 0, 1 pooled)"), "{text}");
    let row = claim(&text, "2a", "authors");
    let pairs: usize = row
        .split("dad/dagger ")
        .nth(1)
        .and_then(|r| r.split("], ").nth(1))
        .and_then(|r| r.split(',').next())
        .map(|wlt| wlt.split('/').map(|n| n.parse::<usize>().unwrap()).sum())
        .unwrap();
    assert_eq!(pairs, 4, "{row}");
}

#[test]
fn the_multistep_table_judges_dads_test_error_apart_from_its_cost() {
    let dir = tempfile::tempdir().unwrap();
    let template = dir.path().join("template");
    small_run(&template);
    let d = dir.path().join("pred");
    std::fs::create_dir_all(&d).unwrap();
    let config = std::fs::read_to_string(template.join("config.toml"))
        .unwrap()
        .replace("trials = 2\n", "trials = 30\n");
    std::fs::write(d.join("config.toml"), config).unwrap();
    // DaD's policy costs the same as DAgger's, its model's test error is 20 % lower than
    // both plain fits'.
    let mut csv = String::from("trial,method,iteration,cost,best_cost,fresh_cost,stable_fraction,validation_error,test_error,dataset_size,status,seconds\n");
    for t in 0..30 {
        let e = 1.0 + t as f64 / 10.0;
        for (m, err) in [("dagger", e), ("dagger_half", e), ("dagger+dad", 0.8 * e)] {
            csv.push_str(&format!("{t},{m},0,100,100,100,1,0.1,{err},40,ok,0.001\n"));
        }
    }
    std::fs::write(d.join("trials.csv"), csv).unwrap();
    std::fs::write(d.join("done"), "0\n").unwrap();
    let text = report(&[&d], &dir.path().join("pred.md"));
    let row = text
        .lines()
        .skip_while(|l| !l.starts_with("## Held-out multi-step error"))
        .find(|l| l.starts_with("| cartpole | authors | 30 |"))
        .unwrap_or_else(|| panic!("no row in\n{text}"));
    assert!(
        row.contains("| 0.8000 [0.8000, 0.8000], 30/0/0, p <0.001 (Holm <0.001): **better** |"),
        "{row}"
    );
    assert!(row.ends_with("(Holm <0.001): **better** |"), "{row}");
    // The cost claim of the same data: no practical difference.
    assert!(
        claim(&text, "2a", "authors").ends_with("**not reproduced (no practical difference)** |")
    );
}

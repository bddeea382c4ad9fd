//! The two robot platforms end to end: a small Erratic and a small Baxter run
//! complete with exit 0 and write every method's and reference's rows, the expert included.

use assert_cmd::Command;

/// Runs `config` with one trial and few iterations; returns curves.csv.
fn small_run(config: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    Command::cargo_bin("dad")
        .expect("binary built")
        .args(["run", config, "--quiet"])
        .args([
            "--set",
            "experiment.trials=1",
            "--set",
            "experiment.iterations=2",
            "--set",
            "experiment.eval_rollouts=2",
            "--set",
            "dad.iterations=3",
        ])
        .arg("--out")
        .arg(&out)
        .assert()
        .code(0);
    std::fs::read_to_string(out.join("curves.csv")).unwrap()
}

/// The `cost_mean` of `method`'s rows in curves.csv.
fn costs(curves: &str, method: &str) -> Vec<f64> {
    curves
        .lines()
        .skip(1)
        .filter(|l| l.split(',').next() == Some(method))
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .collect()
}

fn check_rows(curves: &str) {
    for m in ["dagger", "dagger+dad", "expert", "zero"] {
        let c = costs(curves, m);
        assert_eq!(c.len(), 2, "{m}: {c:?}");
        assert!(c.iter().all(|v| v.is_finite() && *v >= 0.0), "{m}: {c:?}");
    }
    // The references do something different from each other.
    assert!(costs(curves, "expert")[0] < costs(curves, "zero")[0]);
}

#[test]
fn small_erratic_run_exits_0_with_every_row_and_an_expert() {
    check_rows(&small_run("configs/erratic.toml"));
}

#[test]
fn small_baxter_run_exits_0_with_every_row_and_an_expert() {
    check_rows(&small_run("configs/baxter.toml"));
}

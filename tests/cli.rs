//! The command line: exit codes, one-line errors naming file:line and key, no output on bad
//! input, thread-count independence, every shipped config validates.

use std::path::Path;

use assert_cmd::Command;

fn dad() -> Command {
    Command::cargo_bin("dad").expect("binary built")
}

/// Small settings so a run takes a second or two.
const SMALL: [&str; 10] = [
    "--set",
    "experiment.trials=2",
    "--set",
    "experiment.iterations=3",
    "--set",
    "dad.iterations=5",
    "--set",
    "experiment.eval_rollouts=3",
    "--set",
    "experiment.initial_rollouts=3",
];

#[test]
fn every_shipped_config_validates() {
    for entry in std::fs::read_dir("configs").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let out = dad().arg("validate").arg(&path).output().unwrap();
            assert!(
                out.status.success(),
                "{}: {}",
                path.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            assert!(String::from_utf8_lossy(&out.stdout).contains("[experiment]"));
        }
    }
}

#[test]
fn list_names_every_component_kind() {
    let out = dad().arg("list").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for name in [
        "cartpole", "ridge", "rff", "ilqr", "random", "expert", "none",
    ] {
        assert!(text.contains(name), "missing {name}");
    }
}

fn bad_config_case(body: &str, expect_line: &str, expect_key: &str) {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, body).unwrap();
    let out_dir = dir.path().join("out");
    let out = dad()
        .arg("run")
        .arg(&cfg)
        .arg("--out")
        .arg(&out_dir)
        .arg("--quiet")
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(
        err.contains(&format!("bad.toml:{expect_line}")),
        "no file:line in {err}"
    );
    assert!(err.contains(expect_key), "no key {expect_key} in {err}");
    assert!(
        !Path::new(&out_dir).exists(),
        "output folder written on bad input"
    );
}

#[test]
fn syntax_error_exits_2_naming_the_line() {
    bad_config_case("[system.cartpole]\ndt = \n", "2:", "");
}

#[test]
fn unknown_key_exits_2_naming_the_key() {
    bad_config_case(
        "[system.cartpole]\n\n[learner.ridge]\nlamda = 1e-3\n",
        "4:1",
        "learner.ridge.lamda",
    );
}

#[test]
fn wrong_dimension_exits_2_naming_the_key() {
    bad_config_case(
        "[system.cartpole]\n[task]\nq = [1.0, 2.0]\n",
        "3:1",
        "task.q",
    );
}

#[test]
fn negative_noise_exits_2_naming_the_key() {
    bad_config_case(
        "[system.cartpole]\nactuation_noise_std = -1.0\n",
        "2:1",
        "system.cartpole.actuation_noise_std",
    );
}

#[test]
fn one_and_two_threads_give_identical_curves() {
    let dir = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("t{threads}"));
        dad()
            .args([
                "run",
                "configs/cartpole.toml",
                "--quiet",
                "--threads",
                threads,
            ])
            .args(SMALL)
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        outputs.push(std::fs::read(out.join("curves.csv")).unwrap());
    }
    assert_eq!(outputs[0], outputs[1]);
    let text = String::from_utf8_lossy(&outputs[0]);
    assert!(text.starts_with("method,iteration,trials,cost_mean,cost_std,cost_stderr,normalized_mean,normalized_stderr,iter_cost_mean,iter_cost_stderr"));
    for m in ["dagger,", "dagger+dad,", "expert,", "zero,"] {
        assert!(text.contains(m), "no {m} rows");
    }
}

#[test]
fn default_run_without_config_writes_all_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("default");
    dad()
        .args(["run", "--quiet"])
        .args(SMALL)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    for f in ["trials.csv", "curves.csv", "config.toml", "summary.txt"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    // The embedded default is the Baxter arm, and its summary ends with the verdict lines,
    // underpowered at 2 trials.
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("name = \"baxter\"") && config.contains("[system.baxter]"));
    let summary = std::fs::read_to_string(out.join("summary.txt")).unwrap();
    let tail: Vec<&str> = summary.lines().rev().take(4).collect();
    for (line, label) in tail.iter().rev().zip([
        "DaD vs DAgger",
        "DaD vs the null control",
        "DAgger vs the expert",
        "DAgger vs doing nothing",
    ]) {
        assert!(
            line.starts_with(&format!("  {label}: underpowered (2 trials")),
            "{line}"
        );
    }
    // A different config into the same folder is refused with exit 2.
    dad()
        .args(["run", "--quiet", "--set", "experiment.seed=9"])
        .args(SMALL)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2);
}

/// The files of a run folder that do not depend on the wall clock: every byte of them, and
/// trials.csv without its last column (`seconds`).
fn clockless_files(dir: &std::path::Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for f in ["curves.csv", "config.toml", "summary.txt", "trials.csv"] {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        let text = if f == "trials.csv" {
            text.lines()
                .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string() + "\n")
                .collect()
        } else {
            text
        };
        out.push((f.to_string(), text));
    }
    out
}

#[test]
fn several_configs_in_one_run_write_what_each_writes_alone() {
    let dir = tempfile::tempdir().unwrap();
    let configs = ["configs/cartpole.toml", "configs/erratic.toml"];
    for c in configs {
        let stem = std::path::Path::new(c).file_stem().unwrap();
        dad()
            .args(["run", c, "--quiet", "--threads", "2"])
            .args(SMALL)
            .arg("--out")
            .arg(dir.path().join("alone").join(stem))
            .assert()
            .success();
    }
    let together = dir.path().join("together");
    let out = dad()
        .args(["run", configs[0], configs[1], "--threads", "2"])
        .args(SMALL)
        .arg("--out")
        .arg(&together)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    // One summary per config, in the order given.
    let first = stdout.find("results in ").unwrap();
    assert!(stdout[first..].contains("cartpole") && stdout.matches("results in ").count() == 2);
    for stem in ["cartpole", "erratic"] {
        assert_eq!(
            clockless_files(&together.join(stem)),
            clockless_files(&dir.path().join("alone").join(stem)),
            "{stem}"
        );
    }
    // Two configs that would share a folder, or a bad second config: exit 2, nothing written.
    let fresh = dir.path().join("fresh");
    let twice = dad()
        .args(["run", configs[0], configs[0], "--quiet"])
        .args(SMALL)
        .arg("--out")
        .arg(&fresh)
        .output()
        .unwrap();
    assert_eq!(twice.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&twice.stderr);
    assert!(
        stderr.contains("two configs would write into this folder"),
        "{stderr}"
    );
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[experiment]\nno_such_key = 1\n").unwrap();
    dad()
        .args(["run", configs[0]])
        .arg(&bad)
        .args(SMALL)
        .arg("--out")
        .arg(&fresh)
        .assert()
        .code(2);
    assert!(
        !fresh.exists(),
        "nothing is written before every config is valid"
    );
}

#[test]
fn every_command_creates_its_outputs_parent_folders() {
    let dir = tempfile::tempdir().unwrap();
    let deep = |name: &str| dir.path().join("new").join(name).join("deeper");
    // A run and a sweep into folders whose parents do not exist.
    let run = deep("run");
    dad()
        .args([
            "run",
            "configs/cartpole.toml",
            "--quiet",
            "--save-trajectories",
        ])
        .args(SMALL)
        .arg("--out")
        .arg(&run)
        .assert()
        .success();
    dad()
        .args([
            "sweep",
            "configs/cartpole.toml",
            "--quiet",
            "--seeds",
            "0..1",
        ])
        .args(SMALL)
        .arg("--out")
        .arg(deep("sweep"))
        .assert()
        .success();
    // The report, the plots, a fit and what reads its model.
    dad()
        .arg("report")
        .arg(&run)
        .arg("--out")
        .arg(deep("report").join("REPORT.md"))
        .assert()
        .success();
    dad()
        .arg("report")
        .arg(&run)
        .arg("--out")
        .arg(deep("report2").join("REPORT.md"))
        .arg("--figures")
        .arg(deep("figures"))
        .assert()
        .success();
    let report = std::fs::read_to_string(deep("report2").join("REPORT.md")).unwrap();
    assert!(report.contains("](../../figures/deeper/cartpole_authors_best.svg)"));
    dad()
        .arg("plot")
        .arg(&run)
        .arg("--out")
        .arg(deep("plot"))
        .assert()
        .success();
    let data = run.join("trajectories.csv");
    let fit = deep("fit");
    dad()
        .args(["fit", "--quiet", "--set", "dad.iterations=1", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&fit)
        .assert()
        .success();
    let model = fit.join("dad.model.json");
    dad()
        .args(["eval", "--model"])
        .arg(&model)
        .arg("--data")
        .arg(&data)
        .arg("--out")
        .arg(deep("eval"))
        .assert()
        .success();
    for (cmd, file) in [("predict", "pred.csv"), ("simulate", "sim.csv")] {
        let mut c = dad();
        c.arg(cmd);
        if cmd == "predict" {
            c.arg("--model").arg(&model);
        } else {
            c.args(["--system", "cartpole"]);
        }
        c.arg("--data")
            .arg(&data)
            .arg("--out")
            .arg(deep(cmd).join(file))
            .assert()
            .success();
        assert!(deep(cmd).join(file).exists(), "{cmd}");
    }
    for name in ["run", "sweep", "report", "plot", "fit", "eval"] {
        assert!(deep(name).is_dir(), "{name}");
    }
}

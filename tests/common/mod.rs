//! Helpers shared by the sweep, resume and Slurm tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use assert_cmd::Command;

/// The `dad` binary, with any Slurm array variables of the caller removed (a test runs the
/// whole sweep unless it asks for a shard).
pub fn dad() -> Command {
    let mut c = Command::cargo_bin("dad").expect("binary built");
    for v in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
    ] {
        c.env_remove(v);
    }
    c
}

/// Cartpole settings that make one point take some milliseconds (2 trials, 2 DAgger
/// iterations, 20 steps, coarse RK4 sub-steps, few iLQR iterations).
pub const FAST: [&str; 16] = [
    "--set",
    "experiment.trials=2",
    "--set",
    "experiment.iterations=2",
    "--set",
    "experiment.eval_rollouts=2",
    "--set",
    "experiment.initial_rollouts=2",
    "--set",
    "task.horizon=20",
    "--set",
    "task.nominal.swing_steps=10",
    "--set",
    "controller.ilqr.max_iterations=5",
    "--set",
    "system.cartpole.max_substep=0.01",
];

/// The sweep every comparison uses: 4 seeds × dad.iterations 2, 3 (8 points).
pub const GRID: [&str; 5] = [
    "configs/cartpole.toml",
    "--seeds",
    "0..4",
    "--grid",
    "dad.iterations=2,3",
];

/// Runs the standard sweep in one process into `out`.
pub fn one_process_sweep(out: &Path) {
    dad()
        .arg("sweep")
        .args(GRID)
        .args(FAST)
        .args(["--quiet", "--threads", "2", "--out"])
        .arg(out)
        .assert()
        .success();
}

/// Every file under `dir` (recursively), relative.
pub fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// Point folders under `dir` that hold a `done` marker.
pub fn done_points(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok())
                .filter(|e| e.path().join("done").exists())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Runs the small cartpole config ([`FAST`], 2 trials) into `out`.
pub fn small_run(out: &Path) {
    dad()
        .args(["run", "configs/cartpole.toml", "--quiet"])
        .args(FAST)
        .arg("--out")
        .arg(out)
        .assert()
        .success();
}

//! `dad sweep` and `dad merge`: the files and their columns, shards merged byte for byte
//! equal to one process, resume after a finished, killed (kill -9) or interrupted (Ctrl-C)
//! sweep, a different sweep refused, and the folder lock.

mod common;

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use common::{dad, done_points, files, one_process_sweep, FAST, GRID};

fn read(p: impl AsRef<Path>) -> Vec<u8> {
    std::fs::read(p.as_ref()).unwrap_or_else(|e| panic!("{}: {e}", p.as_ref().display()))
}

#[test]
fn sweep_writes_point_folders_sweep_csv_and_summary_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    one_process_sweep(&out);
    for seed in 0..4 {
        for it in [2, 3] {
            let p = out.join(format!("seed={seed},dad.iterations={it}"));
            for f in [
                "trials.csv",
                "curves.csv",
                "summary.txt",
                "config.toml",
                "done",
            ] {
                assert!(p.join(f).exists(), "{}/{f} missing", p.display());
            }
        }
    }
    let sweep = String::from_utf8(read(out.join("sweep.csv"))).unwrap();
    let mut lines = sweep.lines();
    assert_eq!(
        lines.next().unwrap(),
        "seed,dad.iterations,method,iteration,trials,cost_mean,cost_std,cost_stderr,normalized_mean,normalized_stderr,iter_cost_mean,iter_cost_stderr,fresh_cost_mean,fresh_cost_stderr,stable_fraction_mean,stable_policies"
    );
    // 8 points × 5 methods (dagger, dagger_half, dagger+dad, expert, zero) × 2 iterations,
    // grid value slowest, seed fastest.
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 80);
    assert!(rows[0].starts_with("0,2,dagger,0,"), "{}", rows[0]);
    assert!(rows[2].starts_with("0,2,dagger_half,0,"), "{}", rows[2]);
    assert!(rows[10].starts_with("1,2,dagger,0,"), "{}", rows[10]);
    assert!(rows[79].starts_with("3,3,zero,1,"), "{}", rows[79]);
    let summary = String::from_utf8(read(out.join("summary.csv"))).unwrap();
    let rows: Vec<&str> = summary.lines().collect();
    assert_eq!(
        rows[0],
        "dad.iterations,method,seeds,n,final_cost_mean,final_cost_stderr,final_iter_cost_mean,final_iter_cost_stderr,final_fresh_cost_mean,final_fresh_cost_stderr,test_error_mean,dad_relative_change"
    );
    assert_eq!(rows.len(), 1 + 2 * 5);
    // 4 seeds × 2 trials per grid point and method; DaD's change only on its own row.
    assert!(rows[1].starts_with("2,dagger,4,8,") && rows[1].ends_with(",NaN"));
    assert!(rows[2].starts_with("2,dagger_half,4,8,") && rows[2].ends_with(",NaN"));
    assert!(rows[3].starts_with("2,dagger+dad,4,8,") && !rows[3].ends_with(",NaN"));
    assert!(rows[6].starts_with("3,dagger,4,8,"));
}

#[test]
fn shards_then_merge_equal_the_one_process_sweep_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let (one, sharded) = (dir.path().join("one"), dir.path().join("sharded"));
    one_process_sweep(&one);
    for k in ["2/2", "1/2"] {
        dad()
            .arg("sweep")
            .args(GRID)
            .args(FAST)
            .args(["--quiet", "--threads", "1", "--shard", k, "--out"])
            .arg(&sharded)
            .assert()
            .success();
        if k == "2/2" {
            assert!(!sharded.join("sweep.csv").exists(), "a shard merged alone");
            // Shard 2 of 2 holds the odd points of the sorted list: seeds 1 and 3.
            assert_eq!(
                done_points(&sharded),
                [
                    "seed=1,dad.iterations=2",
                    "seed=1,dad.iterations=3",
                    "seed=3,dad.iterations=2",
                    "seed=3,dad.iterations=3"
                ]
            );
        }
    }
    dad()
        .arg("merge")
        .arg(&sharded)
        .arg("--quiet")
        .assert()
        .success();
    assert_eq!(read(sharded.join("sweep.csv")), read(one.join("sweep.csv")));
    assert_eq!(
        read(sharded.join("summary.csv")),
        read(one.join("summary.csv"))
    );
}

#[test]
fn slurm_array_variables_pick_the_shard() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    dad()
        .arg("sweep")
        .args(GRID)
        .args(FAST)
        .args(["--quiet", "--out"])
        .arg(&out)
        .env("SLURM_ARRAY_TASK_ID", "3")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .assert()
        .success();
    // Task 3 of 0-3 is shard 4/4: points 3 and 7 of the sorted list.
    assert_eq!(
        done_points(&out),
        ["seed=3,dad.iterations=2", "seed=3,dad.iterations=3"]
    );
}

#[test]
fn merge_before_every_shard_is_done_exits_2_naming_a_missing_point() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    dad()
        .arg("sweep")
        .args(GRID)
        .args(FAST)
        .args(["--quiet", "--shard", "1/4", "--out"])
        .arg(&out)
        .assert()
        .success();
    let o = dad().arg("merge").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("6 of 8 points not done") && err.contains("seed=1"),
        "{err}"
    );
    assert!(!out.join("sweep.csv").exists());
}

#[test]
fn rerun_skips_finished_points_and_gives_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    one_process_sweep(&out);
    let before: Vec<(std::path::PathBuf, Vec<u8>)> = files(&out)
        .into_iter()
        .map(|f| (f.clone(), read(out.join(&f))))
        .collect();
    let o = dad()
        .arg("sweep")
        .args(GRID)
        .args(FAST)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("8 already done, 0 to run"), "{err}");
    // Every file, trials.csv with its timings included, is unchanged.
    let after: Vec<(std::path::PathBuf, Vec<u8>)> = files(&out)
        .into_iter()
        .map(|f| (f.clone(), read(out.join(&f))))
        .collect();
    assert_eq!(before, after);
}

#[test]
fn a_different_sweep_into_the_same_folder_exits_2_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let sweep = |extra: &[&str]| {
        dad()
            .args(["sweep", "configs/cartpole.toml", "--seeds", "0..2"])
            .args(FAST)
            .args(extra)
            .args(["--quiet", "--out"])
            .arg(&out)
            .output()
            .unwrap()
    };
    assert!(sweep(&[]).status.success());
    let o = sweep(&["--set", "experiment.eval_rollouts=3"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("holds a different sweep") && err.contains("--force"),
        "{err}"
    );
    let forced = sweep(&["--set", "experiment.eval_rollouts=3", "--force"]);
    assert!(forced.status.success());
    let cfg = String::from_utf8(read(out.join("seed=0/config.toml"))).unwrap();
    assert!(cfg.contains("eval_rollouts = 3"), "{cfg}");
}

#[test]
fn bad_sweep_arguments_exit_2_with_one_line_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    for (args, needle) in [
        (vec!["--seeds", "4..4"], "--seeds"),
        (vec!["--grid", "dad.iterations"], "--grid"),
        (vec!["--grid", "dad.iterations=5,x"], "dad.iterations"),
        (vec!["--grid", "dad.lamda=1,2"], "dad.lamda"),
        (vec!["--shard", "3/2"], "--shard"),
        (vec!["--threads", "0"], "--threads"),
    ] {
        let o = dad()
            .args(["sweep", "configs/cartpole.toml"])
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote the folder");
    }
}

#[test]
fn a_second_process_on_a_locked_folder_exits_2_naming_the_holder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    std::fs::create_dir_all(&out).unwrap();
    let held = dad::lock::Lock::try_acquire(&out.join(".lock")).unwrap();
    let o = dad()
        .arg("sweep")
        .args(GRID)
        .args(FAST)
        .args(["--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("in use by another dad process")
            && err.contains(&format!("pid {}", std::process::id())),
        "{err}"
    );
    assert!(done_points(&out).is_empty());
    // The same for `dad run`.
    let o = dad()
        .args(["run", "configs/cartpole.toml", "--quiet"])
        .args(FAST)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    drop(held);
    // A lock file left by a dead process (no flock held) is taken over.
    std::fs::write(out.join(".lock"), "pid 4194999 on gone\n").unwrap();
    let o = dad()
        .arg("sweep")
        .args(GRID)
        .args(FAST)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("took over a stale lock (pid 4194999 on gone)"),
        "{err}"
    );
    assert!(
        !out.join(".lock").exists(),
        "lock file left after the sweep"
    );
}

/// Settings slow enough (about 0.1–0.3 s a point on one thread) to stop a sweep mid-way.
const SLOW: [&str; 14] = [
    "--set",
    "experiment.trials=2",
    "--set",
    "experiment.iterations=3",
    "--set",
    "experiment.eval_rollouts=2",
    "--set",
    "experiment.initial_rollouts=2",
    "--set",
    "task.horizon=30",
    "--set",
    "controller.ilqr.max_iterations=5",
    "--set",
    "system.cartpole.max_substep=0.0005",
];

/// The slow sweep; progress goes to stderr (not a terminal here, so no bar) and the
/// summary table to stdout.
fn slow_sweep(out: &Path, threads: &str) -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_dad"));
    c.args(["sweep", "configs/cartpole.toml", "--seeds", "0..10"])
        .args(SLOW)
        .args(["--threads", threads, "--out"])
        .arg(out)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT");
    c
}

/// Starts the slow sweep and waits until at least one point is done.
fn start_and_wait_for_a_point(out: &Path) -> std::process::Child {
    let mut child = slow_sweep(out, "1")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while done_points(out).is_empty() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before a point was done"
        );
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no point done in 120 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    child
}

/// Resumes the stopped sweep and checks it skipped the finished points (unchanged bytes,
/// timings included) and ends byte-identical to an uninterrupted run.
fn resume_and_compare(out: &Path, reference: &Path) {
    let done = done_points(out);
    assert!(
        !done.is_empty() && done.len() < 10,
        "stopped with {} done",
        done.len()
    );
    assert!(!out.join("sweep.csv").exists());
    let kept: Vec<Vec<u8>> = done
        .iter()
        .map(|p| read(out.join(p).join("trials.csv")))
        .collect();
    let o = slow_sweep(out, "2").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    let msg = format!("{} already done, {} to run", done.len(), 10 - done.len());
    assert!(err.contains(&msg), "expected {msg:?} in {err}");
    for (p, bytes) in done.iter().zip(&kept) {
        assert_eq!(
            &read(out.join(p).join("trials.csv")),
            bytes,
            "{p} recomputed"
        );
    }
    let o = slow_sweep(reference, "2").output().unwrap();
    assert!(o.status.success());
    assert_eq!(
        read(out.join("sweep.csv")),
        read(reference.join("sweep.csv"))
    );
    assert_eq!(
        read(out.join("summary.csv")),
        read(reference.join("summary.csv"))
    );
    let left: Vec<_> = files(out)
        .into_iter()
        .filter(|f| {
            let n = f.file_name().unwrap().to_string_lossy();
            n.ends_with(".tmp") || n.starts_with(".lock")
        })
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn kill_9_mid_sweep_then_rerun_skips_finished_points_and_matches_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("killed");
    let mut child = start_and_wait_for_a_point(&out);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    resume_and_compare(&out, &dir.path().join("reference"));
}

#[test]
fn ctrl_c_stops_with_130_keeping_finished_points_and_no_partial_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("interrupted");
    let mut child = start_and_wait_for_a_point(&out);
    let pid = child.id().to_string();
    let sent = std::process::Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap();
    assert!(sent.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    // Nothing half-written and no lock left: every point folder is either done or absent.
    for f in files(&out) {
        let n = f.file_name().unwrap().to_string_lossy().into_owned();
        assert!(!n.ends_with(".tmp") && !n.starts_with(".lock"), "{n} left");
    }
    resume_and_compare(&out, &dir.path().join("reference"));
}

#[test]
fn dad_run_resumes_a_finished_folder_without_rewriting_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let run = || {
        dad()
            .args(["run", "configs/cartpole.toml", "--quiet"])
            .args(FAST)
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
    };
    run();
    // The config hash (16 hex digits), then the files the marker vouches for.
    let done = String::from_utf8(read(out.join("done"))).unwrap();
    let lines: Vec<&str> = done.lines().collect();
    assert_eq!(lines[0].len(), 16, "{done}");
    assert_eq!(
        lines[1..],
        ["config.toml", "trials.csv", "curves.csv", "summary.txt"],
        "{done}"
    );
    let trials = read(out.join("trials.csv"));
    run();
    assert_eq!(
        read(out.join("trials.csv")),
        trials,
        "a finished run was redone"
    );
    // Without `done` (a run killed while writing), the run is redone and completed.
    std::fs::remove_file(out.join("done")).unwrap();
    std::fs::write(out.join(".curves.csv.1.0.tmp"), "half").unwrap();
    run();
    assert!(out.join("done").exists());
    assert!(!out.join(".curves.csv.1.0.tmp").exists());
    let fresh = dir.path().join("fresh");
    dad()
        .args(["run", "configs/cartpole.toml", "--quiet"])
        .args(FAST)
        .arg("--out")
        .arg(&fresh)
        .assert()
        .success();
    for f in ["curves.csv", "config.toml", "done"] {
        assert_eq!(read(out.join(f)), read(fresh.join(f)), "{f}");
    }
}

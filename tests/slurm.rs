//! A real Slurm job array: `scripts/slurm/sweep.sbatch` submitted as `--array=0-3` on the
//! single-node cluster that `.ci/run` brings up (`.ci/slurm.sh`), then `dad merge`; the
//! merged sweep.csv and summary.csv must equal, byte for byte, the same sweep run in one
//! process. Skipped, with a message, where `sbatch` is not on PATH (or, outside CI, where
//! no Slurm controller answers).

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::{dad, one_process_sweep, FAST, GRID};

fn on_path(tool: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(tool).is_file()))
}

fn output(cmd: &mut Command) -> (bool, String) {
    match cmd.output() {
        Ok(o) => (
            o.status.success(),
            format!(
                "{}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            ),
        ),
        Err(e) => (false, e.to_string()),
    }
}

/// Whether a Slurm cluster is there to use; prints why not.
fn slurm_available() -> bool {
    if !on_path("sbatch") {
        eprintln!("skipping the Slurm test: sbatch is not on PATH (.ci/run installs and starts Slurm with .ci/slurm.sh)");
        return false;
    }
    let (ok, text) = output(Command::new("sinfo").args(["-h", "-o", "%T"]));
    if !ok || text.trim().is_empty() {
        // In CI the cluster must be up: fail rather than skip.
        assert!(
            std::env::var_os("CI").is_none(),
            "sbatch is installed but no Slurm controller answers: {text}"
        );
        eprintln!(
            "skipping the Slurm test: no Slurm controller answers (run `.ci/slurm.sh up`): {text}"
        );
        return false;
    }
    true
}

#[test]
fn slurm_array_of_four_shards_merges_to_the_one_process_sweep() {
    if !slurm_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (one, array) = (dir.path().join("one"), dir.path().join("array"));
    one_process_sweep(&one);

    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (ok, text) = output(
        Command::new("sbatch")
            .current_dir(root)
            .env("DAD", env!("CARGO_BIN_EXE_dad"))
            .arg("--parsable")
            .arg("--array=0-3")
            .arg(format!("--output={}/slurm-%A_%a.out", dir.path().display()))
            .arg("scripts/slurm/sweep.sbatch")
            .args(GRID)
            .args(FAST)
            .arg("--out")
            .arg(&array),
    );
    assert!(ok, "sbatch failed: {text}");
    let job = text.trim().split(';').next().unwrap_or("").to_string();
    assert!(job.parse::<u64>().is_ok(), "no job id in {text:?}");

    let start = Instant::now();
    loop {
        let (ok, queued) = output(Command::new("squeue").args(["-h", "-j", &job]));
        if ok && queued.trim().is_empty() {
            break;
        }
        if start.elapsed() > Duration::from_secs(180) {
            let _ = Command::new("scancel").arg(&job).status();
            panic!("job {job} still queued after 180 s: {queued}");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    // Every task finished with exit code 0.
    let (_, jobs) = output(Command::new("scontrol").args(["show", "job", "-o", &job]));
    let tasks: Vec<&str> = jobs.lines().filter(|l| l.contains("JobId=")).collect();
    assert_eq!(tasks.len(), 4, "{jobs}");
    for t in &tasks {
        assert!(
            t.contains("JobState=COMPLETED") && t.contains("ExitCode=0:0"),
            "task failed: {t}"
        );
    }
    for k in 0..4 {
        let log = dir.path().join(format!("slurm-{job}_{k}.out"));
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        assert!(
            text.contains(&format!("array task {k} of 4")),
            "{}: {text}",
            log.display()
        );
    }
    assert!(!array.join("sweep.csv").exists(), "a shard merged alone");

    dad()
        .arg("merge")
        .arg(&array)
        .arg("--quiet")
        .assert()
        .success();
    for f in ["sweep.csv", "summary.csv"] {
        assert_eq!(
            std::fs::read(array.join(f)).unwrap(),
            std::fs::read(one.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

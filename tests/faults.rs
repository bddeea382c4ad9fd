//! Faults lose no data: a results folder reads as complete (holds `done`) exactly when every
//! file it promises is on disk. For a small `dad run --save-trajectories`, a sweep, a merge,
//! a `dad fit` and a `dad eval --out` (and `dad report`, whose report is written after its
//! figures), the k-th file write fails with a full disk for every k
//! (`DAD_TEST_FAIL_WRITE`, the store's test hook, `src/store/fsio.rs`): the command exits
//! non-zero with one line naming the file and the OS error, no folder reads as complete
//! without being so, and the same command again gives files byte-identical to an
//! uninterrupted run. The same after kill -9 at a random moment while files are written
//! (`DAD_TEST_WRITE_DELAY_MS` widens that moment). Two faults of the issue that found this,
//! reproduced without the hook: trajectories.csv that cannot be written, and a fit that
//! cannot write its last model.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

use common::{files, FAST};
use rand::{Rng, SeedableRng};

const DISK_FULL: &str = "No space left on device";

/// The bytes to compare: trials.csv without its last column (`seconds`, a wall-clock
/// timing, the one part of a run that is not reproducible), every other file as it is.
fn comparable(path: &Path) -> Vec<u8> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if path.file_name().is_some_and(|n| n == "trials.csv") {
        let text = String::from_utf8(bytes).unwrap();
        let lines: Vec<&str> = text
            .lines()
            .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head))
            .collect();
        return lines.join("\n").into_bytes();
    }
    bytes
}

/// Every file under `dir` (relative) with its comparable bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    files(dir)
        .into_iter()
        .map(|f| {
            let bytes = comparable(&dir.join(&f));
            (f, bytes)
        })
        .collect()
}

/// Asserts that `dir` holds the same files as `reference`, byte for byte (trials.csv but
/// its timings), and nothing else: no temporary, lock or `.partial` file.
fn same_as(dir: &Path, reference: &Path, what: &str) {
    let (got, want) = (snapshot(dir), snapshot(reference));
    let names = |s: &[(PathBuf, Vec<u8>)]| s.iter().map(|(p, _)| p.clone()).collect::<Vec<_>>();
    assert_eq!(names(&got), names(&want), "{what}: other files");
    for ((f, a), (_, b)) in got.iter().zip(&want) {
        assert!(a == b, "{what}: {} differs from the reference", f.display());
    }
}

/// Folders at or below `dir` holding a `done` marker, relative.
fn marked(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = files(dir)
        .into_iter()
        .filter(|f| f.file_name().is_some_and(|n| n == "done"))
        .map(|f| f.parent().unwrap().to_path_buf())
        .collect();
    v.sort();
    v
}

/// Asserts that every folder under `dir` that reads as complete is: its `done` equals the
/// reference's and lists files that are all there, equal to the reference's.
fn complete_folders_are_complete(dir: &Path, reference: &Path, what: &str) {
    for rel in marked(dir) {
        let (d, r) = (dir.join(&rel), reference.join(&rel));
        let done = std::fs::read_to_string(d.join("done")).unwrap();
        assert_eq!(
            done,
            std::fs::read_to_string(r.join("done")).unwrap(),
            "{what}: {}/done",
            rel.display()
        );
        let listed: Vec<&str> = done.lines().skip(1).collect();
        assert!(
            !listed.is_empty(),
            "{what}: {}/done lists no file",
            rel.display()
        );
        for f in listed {
            assert!(
                d.join(f).is_file() && comparable(&d.join(f)) == comparable(&r.join(f)),
                "{what}: {}/done vouches for {f}, which is missing or differs",
                rel.display()
            );
        }
    }
}

/// Asserts a failed command: exit 1 or 2, one line on stderr naming `file` and the OS error.
fn failed_naming(o: &Output, file: &str, what: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        matches!(o.status.code(), Some(1 | 2)),
        "{what}: exit {:?}: {err}",
        o.status.code()
    );
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{what}: not one line: {err}"
    );
    assert!(err.starts_with("error: "), "{what}: {err}");
    assert!(err.contains(DISK_FULL), "{what}: no OS error in {err}");
    assert!(err.contains("cannot write"), "{what}: {err}");
    assert!(
        err.contains(&format!("{file}:")),
        "{what}: {file} not named in {err}"
    );
}

fn succeeded(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what}: exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// For k = 1 … writes.len(): the k-th write of `command` fails (the file `writes[k - 1]`);
/// then the same command without the fault completes. `command(out, fail_at)` runs into
/// `out`, which `setup` prepares; `top` is the folder (under `out`) the command completes.
fn every_write_fails_once(
    label: &str,
    writes: &[&str],
    setup: impl Fn(&Path),
    command: impl Fn(&Path, Option<usize>) -> Output,
    top: impl Fn(&Path) -> PathBuf,
) {
    let dir = tempfile::tempdir().unwrap();
    let reference = dir.path().join("reference");
    setup(&reference);
    succeeded(&command(&reference, None), label);
    for (i, file) in writes.iter().enumerate() {
        let k = i + 1;
        let what = format!("{label}, write {k} ({file}) fails");
        let out = dir.path().join(format!("k{k}"));
        setup(&out);
        failed_naming(&command(&out, Some(k)), file, &what);
        assert!(
            !top(&out).join("done").exists(),
            "{what}: {} reads as complete",
            top(&out).display()
        );
        complete_folders_are_complete(&out, &reference, &what);
        succeeded(&command(&out, None), &format!("{what}, then again"));
        same_as(&out, &reference, &format!("{what}, then again"));
    }
    // One more than the writes there are: nothing fails, so the count above was exact.
    let out = dir.path().join("beyond");
    setup(&out);
    succeeded(&command(&out, Some(writes.len() + 1)), label);
    same_as(&out, &reference, &format!("{label}, no write fails"));
}

fn with_fault(mut c: std::process::Command, fail_at: Option<usize>) -> Output {
    if let Some(k) = fail_at {
        c.env("DAD_TEST_FAIL_WRITE", k.to_string());
    }
    c.output().unwrap()
}

fn bin() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_dad"));
    for v in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "DAD_TEST_FAIL_WRITE",
        "DAD_TEST_WRITE_DELAY_MS",
    ] {
        c.env_remove(v);
    }
    c
}

/// The small cartpole run with trajectories into `out`.
fn run_command(out: &Path) -> std::process::Command {
    let mut c = bin();
    c.args([
        "run",
        "configs/cartpole.toml",
        "--quiet",
        "--save-trajectories",
    ])
    .args(FAST)
    .arg("--out")
    .arg(out);
    c
}

/// A two-seed sweep of the small cartpole run, on one thread (so writes come in order).
fn sweep_command(out: &Path) -> std::process::Command {
    let mut c = bin();
    c.args([
        "sweep",
        "configs/cartpole.toml",
        "--seeds",
        "0..2",
        "--quiet",
    ])
    .args(FAST)
    .args(["--threads", "1", "--out"])
    .arg(out);
    c
}

/// Writes a small data set of a linear system (six trajectories of 15 steps) to `path`.
fn write_data(path: &Path) {
    let mut s = String::from("traj,t,x0,x1,u0\n");
    for traj in 0..6 {
        let (mut a, mut b) = (0.3 * traj as f64 - 0.5, 0.1 * traj as f64);
        for t in 0..=15 {
            let u = (0.7 * t as f64 + traj as f64).sin();
            let cell = if t < 15 {
                format!("{u}")
            } else {
                String::new()
            };
            s.push_str(&format!("{traj},{t},{a},{b},{cell}\n"));
            let wobble = 0.01 * (1.3 * t as f64 * (traj + 1) as f64).cos();
            (a, b) = (a + 0.1 * b + wobble, 0.95 * b + 0.2 * u);
        }
    }
    std::fs::write(path, s).unwrap();
}

/// `dad fit` of `data` into `out`.
fn fit_command(data: &Path, out: &Path) -> std::process::Command {
    let mut c = bin();
    c.args(["fit", "--quiet", "--set", "dad.iterations=3", "--data"])
        .arg(data)
        .arg("--out")
        .arg(out);
    c
}

const RUN_WRITES: [&str; 6] = [
    "config.toml",
    "trials.csv",
    "curves.csv",
    "summary.txt",
    "trajectories.csv",
    "done",
];

const FIT_WRITES: [&str; 7] = [
    ".partial",
    "fit.csv",
    "summary.csv",
    "config.toml",
    "initial.model.json",
    "dad.model.json",
    "done",
];

#[test]
fn run_with_trajectories_failing_at_each_write_is_never_complete_and_a_rerun_completes_it() {
    every_write_fails_once(
        "dad run --save-trajectories",
        &RUN_WRITES,
        |_| {},
        |out, k| with_fault(run_command(out), k),
        Path::to_path_buf,
    );
}

#[test]
fn sweep_failing_at_each_write_keeps_finished_points_and_a_rerun_completes_it() {
    let point = &RUN_WRITES[..4];
    let mut writes = vec!["sweep.toml"];
    for _ in 0..2 {
        writes.extend(point);
        writes.push("done");
    }
    writes.extend(["sweep.csv", "summary.csv", "done"]);
    every_write_fails_once(
        "dad sweep",
        &writes,
        |_| {},
        |out, k| with_fault(sweep_command(out), k),
        Path::to_path_buf,
    );
}

#[test]
fn merge_failing_at_each_write_is_never_complete_and_a_rerun_completes_it() {
    let dir = tempfile::tempdir().unwrap();
    let swept = dir.path().join("swept");
    succeeded(&with_fault(sweep_command(&swept), None), "dad sweep");
    // The sweep's points without its merged files: what shards leave for `dad merge`.
    let setup = |out: &Path| {
        std::fs::create_dir_all(out).unwrap();
        for f in files(&swept) {
            let depth = f.components().count();
            let merged = ["sweep.csv", "summary.csv", "done"]
                .iter()
                .any(|m| f == Path::new(m));
            if depth == 1 && merged {
                continue;
            }
            std::fs::create_dir_all(out.join(&f).parent().unwrap()).unwrap();
            std::fs::copy(swept.join(&f), out.join(&f)).unwrap();
        }
    };
    every_write_fails_once(
        "dad merge",
        &["sweep.csv", "summary.csv", "done"],
        setup,
        |out, k| {
            let mut c = bin();
            c.args(["merge", "--quiet"]).arg(out);
            with_fault(c, k)
        },
        Path::to_path_buf,
    );
}

#[test]
fn fit_failing_at_each_write_is_never_complete_and_a_rerun_completes_it() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data.csv");
    write_data(&data);
    every_write_fails_once(
        "dad fit",
        &FIT_WRITES,
        |_| {},
        |out, k| with_fault(fit_command(&data, &out.join("fit")), k),
        |out| out.join("fit"),
    );
}

const EVAL_WRITES: [&str; 5] = [
    ".partial",
    "summary.csv",
    "trajectories.csv",
    "horizon.csv",
    "done",
];

#[test]
fn eval_out_failing_at_each_write_is_never_complete_and_a_rerun_completes_it() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data.csv");
    write_data(&data);
    let fitted = dir.path().join("fitted");
    succeeded(&fit_command(&data, &fitted).output().unwrap(), "dad fit");
    let model = fitted.join("dad.model.json");
    every_write_fails_once(
        "dad eval --out",
        &EVAL_WRITES,
        |_| {},
        |out, k| {
            let mut c = bin();
            c.args(["eval", "--model"])
                .arg(&model)
                .arg("--data")
                .arg(&data)
                .arg("--out")
                .arg(out.join("eval"));
            with_fault(c, k)
        },
        |out| out.join("eval"),
    );
}

#[test]
fn report_failing_at_each_write_leaves_no_report_and_a_rerun_writes_it() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    common::small_run(&run);
    let report = |out: &Path, k: Option<usize>| {
        std::fs::create_dir_all(out).unwrap();
        let mut c = bin();
        c.arg("report")
            .arg(&run)
            .arg("--out")
            .arg(out.join("REPORT.md"));
        with_fault(c, k)
    };
    let reference = dir.path().join("reference");
    succeeded(&report(&reference, None), "dad report");
    // The figures, then the report that links them.
    let writes = files(&reference).len();
    assert!(writes >= 2, "no figures");
    for k in 1..=writes {
        let what = format!("dad report, write {k} of {writes} fails");
        let out = dir.path().join(format!("k{k}"));
        let o = report(&out, Some(k));
        let file = if k == writes { "REPORT.md" } else { ".svg" };
        failed_naming(&o, file, &what);
        assert!(
            !out.join("REPORT.md").exists(),
            "{what}: a report without its figures"
        );
        succeeded(&report(&out, None), &format!("{what}, then again"));
        same_as(&out, &reference, &format!("{what}, then again"));
    }
    // A report over an old one: the old one goes first, so a failure leaves none.
    let o = report(&reference, Some(1));
    failed_naming(&o, ".svg", "dad report over an old report");
    assert!(
        !reference.join("REPORT.md").exists(),
        "the old report was kept"
    );
}

/// A directory in the way of `name` in `out`: renaming a file onto it fails.
fn block(out: &Path, name: &str) {
    std::fs::create_dir_all(out.join(name)).unwrap();
    std::fs::write(out.join(name).join("x"), "x").unwrap();
}

#[test]
fn a_run_that_cannot_write_trajectories_is_not_done_and_a_rerun_writes_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("e");
    block(&out, "trajectories.csv");
    let o = run_command(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("cannot write trajectories.csv: "), "{err}");
    assert!(
        !out.join("done").exists(),
        "done written without trajectories.csv"
    );
    std::fs::remove_dir_all(out.join("trajectories.csv")).unwrap();
    succeeded(&run_command(&out).output().unwrap(), "the same run again");
    let reference = dir.path().join("reference");
    succeeded(&run_command(&reference).output().unwrap(), "reference");
    same_as(&out, &reference, "after the re-run");
}

#[test]
fn a_run_finished_without_trajectories_computes_them_when_they_are_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let mut plain = bin();
    plain
        .args(["run", "configs/cartpole.toml", "--quiet"])
        .args(FAST)
        .arg("--out")
        .arg(&out);
    succeeded(&plain.output().unwrap(), "without trajectories");
    assert!(!out.join("trajectories.csv").exists());
    let o = run_command(&out).output().unwrap();
    succeeded(&o, "with trajectories");
    let reference = dir.path().join("reference");
    succeeded(&run_command(&reference).output().unwrap(), "reference");
    same_as(&out, &reference, "after asking for trajectories");
    // And a folder that has them is complete for a request without them.
    let before = std::fs::read(out.join("trials.csv")).unwrap();
    let mut plain = bin();
    plain
        .args(["run", "configs/cartpole.toml"])
        .args(FAST)
        .arg("--out")
        .arg(&out);
    let o = plain.output().unwrap();
    succeeded(&o, "without trajectories again");
    assert!(String::from_utf8_lossy(&o.stdout).contains("(already complete)"));
    assert_eq!(std::fs::read(out.join("trials.csv")).unwrap(), before);
}

#[test]
fn a_fit_that_cannot_write_its_dad_model_is_not_complete_and_a_rerun_completes_it() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data.csv");
    write_data(&data);
    let out = dir.path().join("f");
    block(&out, "dad.model.json");
    let o = fit_command(&data, &out).arg("--force").output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("cannot write dad.model.json: "), "{err}");
    assert!(out.join("fit.csv").exists() && !out.join("done").exists());
    std::fs::remove_dir_all(out.join("dad.model.json")).unwrap();
    // The same command (no --force): the unfinished fit is redone, not refused.
    succeeded(
        &fit_command(&data, &out).output().unwrap(),
        "the same fit again",
    );
    let reference = dir.path().join("reference");
    succeeded(
        &fit_command(&data, &reference).output().unwrap(),
        "reference",
    );
    same_as(&out, &reference, "after the re-run");
    let done = std::fs::read_to_string(out.join("done")).unwrap();
    assert_eq!(done.lines().skip(1).collect::<Vec<_>>(), FIT_WRITES[1..6]);
}

/// Kills `command` (SIGKILL) at seeded random moments while it writes its files (each write
/// paused half-way), then checks that no folder reads as complete without being so and that
/// running it again, when it was stopped before its `done`, gives the reference's files.
fn kill_9_while_writing(
    label: &str,
    writes: usize,
    command: impl Fn(&Path) -> std::process::Command,
) {
    const DELAY_MS: u64 = 25;
    let dir = tempfile::tempdir().unwrap();
    let reference = dir.path().join("reference");
    succeeded(&command(&reference).output().unwrap(), label);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
    let mut interrupted = 0;
    for i in 0..4 {
        let out = dir.path().join(format!("killed{i}"));
        let mut child = command(&out)
            .env("DAD_TEST_WRITE_DELAY_MS", DELAY_MS.to_string())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Until the first temporary file shows: the writes have begun.
        let start = Instant::now();
        let writing = |out: &Path| {
            out.is_dir()
                && files(out)
                    .iter()
                    .any(|f| f.to_string_lossy().ends_with(".tmp"))
        };
        while !writing(&out) {
            assert!(
                child.try_wait().unwrap().is_none(),
                "{label}: ended before writing"
            );
            assert!(
                start.elapsed() < Duration::from_secs(120),
                "{label}: no write in 120 s"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
        // Before the last write's pause ends: the kill comes before `done` is in place.
        let at = rng.random_range(0..(writes as u64 - 1) * DELAY_MS);
        std::thread::sleep(Duration::from_millis(at));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let what = format!("{label}, killed {at} ms into its writes");
        complete_folders_are_complete(&out, &reference, &what);
        if out.join("done").exists() {
            continue;
        }
        interrupted += 1;
        succeeded(
            &command(&out).output().unwrap(),
            &format!("{what}, then again"),
        );
        same_as(&out, &reference, &format!("{what}, then again"));
    }
    assert!(interrupted > 0, "{label}: no kill landed before done");
}

#[test]
fn kill_9_while_a_run_writes_its_trajectories_then_a_rerun_matches_an_uninterrupted_run() {
    kill_9_while_writing("dad run --save-trajectories", RUN_WRITES.len(), run_command);
}

#[test]
fn kill_9_while_a_fit_writes_then_a_rerun_matches_an_uninterrupted_fit() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data.csv");
    write_data(&data);
    kill_9_while_writing("dad fit", FIT_WRITES.len(), |out| fit_command(&data, out));
}

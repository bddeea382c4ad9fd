//! Smoke tests of the pre-registered study scripts at tiny sizes: they run end to end with
//! the binary under test and write the report their reading uses. The studies themselves
//! (30 trials and more) are not part of CI; docs/results.md shows their outputs.

use std::path::Path;
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_positive_control_script_runs_every_case_and_reports_the_multistep_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("positive");
    let status = Command::new("bash")
        .arg(root().join("scripts/positive_control.sh"))
        .arg(&out)
        .env("TRIALS", "1")
        .env(
            "SETS",
            "task.horizon=20 experiment.eval_rollouts=2 dad.iterations=2",
        )
        .env("DAD", env!("CARGO_BIN_EXE_dad"))
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let report = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    let table: Vec<&str> = report
        .lines()
        .skip_while(|l| !l.starts_with("## Held-out multi-step error"))
        .filter(|l| l.starts_with("| positive_"))
        .collect();
    // Six cases under two presets, each underpowered at one trial.
    assert_eq!(table.len(), 12, "{report}");
    assert!(
        table.iter().all(|l| l.contains("**underpowered**")),
        "{table:?}"
    );
    assert_eq!(
        table.iter().filter(|l| l.contains("| authors |")).count(),
        6
    );
}

#[test]
fn the_helicopter_tuning_script_runs_its_first_cells_and_prints_a_pick() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new("bash")
        .arg(root().join("scripts/tune_helicopter_rff.sh"))
        .arg(dir.path().join("tune"))
        .env("TRIALS", "2")
        .env("CELLS", "2")
        .env("DAD", env!("CARGO_BIN_EXE_dad"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert!(lines[0].starts_with("f500_b1.0_a1e-6: DAgger final fresh cost, geometric mean "));
    assert!(
        lines[0].ends_with("log ratio to the current cell +0.000 ± 0.000"),
        "{text}"
    );
    assert!(
        lines[2].starts_with("lowest: ") && lines[2].contains("; picked: "),
        "{text}"
    );
}

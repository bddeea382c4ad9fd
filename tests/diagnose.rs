//! `dad diagnose`: the 2 × 3 table (each method's data set fitted plain, with DaD, and with
//! DaD on exploration roll-outs only) for every trial plus the means, on a small helicopter
//! run; a config whose controller is not LQR exits 2 with one line naming the file.

mod common;

use common::dad;

#[test]
fn diagnose_prints_every_data_source_and_fit_with_the_true_spectral_radius() {
    let out = dad()
        .args(["diagnose", "configs/helicopter.toml", "--iteration", "1"])
        .args([
            "--set",
            "experiment.trials=1",
            "--set",
            "experiment.iterations=2",
        ])
        .args([
            "--set",
            "experiment.eval_rollouts=1",
            "--set",
            "task.horizon=30",
        ])
        .args([
            "--set",
            "learner.rff.features=50",
            "--set",
            "dad.iterations=2",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("helicopter: expert"), "{text}");
    assert!(text.contains("true A[p,p] = 1.0000"), "{text}");
    for data in ["dagger", "dagger+dad"] {
        for fit in ["plain", "dad", "dad_exploration"] {
            let rows = text
                .lines()
                .map(|l| l.split_whitespace().collect::<Vec<_>>())
                .filter(|c| c.len() > 2 && c[1] == data && c[2] == fit)
                .count();
            // One trial row and one mean row.
            assert_eq!(rows, 2, "{data} {fit} in\n{text}");
        }
    }
    // Every row's true radius is a number: the LQR of each fit was built and checked.
    for line in text.lines().filter(|l| l.trim_start().starts_with("0 ")) {
        let cells: Vec<&str> = line.split_whitespace().collect();
        let rho_true: f64 = cells[4].parse().unwrap();
        assert!(rho_true.is_finite() && rho_true > 0.0, "{line}");
    }
}

#[test]
fn diagnose_refuses_a_config_without_lqr() {
    let out = dad()
        .args(["diagnose", "configs/cartpole.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("configs/cartpole.toml: the controller is ilqr"),
        "{err}"
    );
}

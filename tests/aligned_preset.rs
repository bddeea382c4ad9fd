//! `dad.preset = "aligned"` is the algorithm `dad` ran before the presets existed, bit for
//! bit. The files in `tests/fixtures/before_presets/` were written by the binary of commit
//! 811af07 (the last one before the presets), with the commands below minus the
//! `dad.preset` and `experiment.methods` overrides (that binary knew neither; its methods
//! were `dagger` and `dagger+dad`). Every column of trials.csv but the timings must be
//! equal as text, i.e. every float to the last bit (the CSV writes the shortest round-trip
//! form), and `dad fit` with `dad.validation = "holdout"` (that binary's fit default) must
//! give the same fit.csv columns and summary.csv.
//!
//! Since the lane kernels (sin and cos by a polynomial, RFF predictions and features on
//! lanes) the cartpole and helicopter cases match to a relative tolerance, stated at
//! [`CARTPOLE_TOL`]; the Erratic and `dad fit` cases still match to the bit.
//!
//! The cartpole cases leave out the `expert` rows: the expert (iLQR on the true dynamics) now
//! runs to convergence under its own `expert_max_iterations`/`expert_tolerance` on exact
//! dual-number Jacobians, so its cost is lower than that binary's capped one by design.
//! Nothing else uses the expert in these runs (random exploration, exploration-driven test
//! trajectories, no expert roll-outs in the data), so every learned method's row, and the
//! `zero` rows, must still match bit for bit.

mod common;

use std::path::Path;

use common::{dad, FAST};

const FIXTURES: &str = "tests/fixtures/before_presets";

/// The cartpole's sin and cos are the lane polynomial now (within ~1 ulp of libm's), and
/// the RFF model's predictions and features run on lanes (fused multiply-adds, the same
/// polynomial cos, the Gram in full blocks): those runs match the old binary to round-off
/// carried through their few iterations, not to the bit. Measured: 1.6e-14 (cartpole),
/// 1.7e-14 (cartpole, holdout), 4.8e-5 (helicopter: multi-step errors of a 21-state RFF
/// model and an LQR on it amplify round-off).
const CARTPOLE_TOL: f64 = 1e-12;
/// See [`CARTPOLE_TOL`].
const RFF_TOL: f64 = 2e-4;

/// `--set` arguments for `key=value` overrides.
fn sets(overrides: &[&str]) -> Vec<String> {
    overrides
        .iter()
        .flat_map(|kv| ["--set".to_string(), kv.to_string()])
        .collect()
}

/// The small cartpole runs: the sweep tests' settings with 3 DAgger and 3 DaD iterations.
fn cartpole(extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = FAST.iter().map(|s| s.to_string()).collect();
    args.extend(sets(&["experiment.iterations=3", "dad.iterations=3"]));
    args.extend(sets(extra));
    args
}

/// One trial, two DAgger iterations with two evaluation roll-outs, and `extra`.
fn small(extra: &[&str]) -> Vec<String> {
    let mut args = sets(&[
        "experiment.trials=1",
        "experiment.iterations=2",
        "experiment.eval_rollouts=2",
        "dad.iterations=2",
    ]);
    args.extend(sets(extra));
    args
}

/// The preset and the methods of the old binary.
const ALIGNED: [&str; 2] = [
    "dad.preset=\"aligned\"",
    "experiment.methods=[\"dagger\", \"dagger+dad\"]",
];

/// trials.csv without its `seconds` column, and with only the columns the old binary wrote.
fn comparable(text: &str) -> Vec<Vec<String>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let keep = [
        "trial",
        "method",
        "iteration",
        "cost",
        "best_cost",
        "validation_error",
        "test_error",
        "dataset_size",
        "status",
    ];
    let idx: Vec<usize> = keep
        .iter()
        .map(|k| header.iter().position(|h| h == k).expect(k))
        .collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            idx.iter().map(|&i| cells[i].to_string()).collect()
        })
        .collect()
}

/// Runs `case` and compares its trials.csv with the fixture, leaving out the rows of the
/// methods in `skip`.
fn run_matches(case: &str, config: &str, args: &[String], skip: &[&str]) {
    run_close(case, config, args, skip, 0.0);
}

/// The relative difference of two cells that both parse as numbers (0 when they are equal,
/// NaN and infinities included), or `None` when they are text and differ.
fn cell_difference(g: &str, w: &str) -> Option<f64> {
    if g == w {
        return Some(0.0);
    }
    let (a, b) = (g.parse::<f64>().ok()?, w.parse::<f64>().ok()?);
    if a == b || (a.is_nan() && b.is_nan()) {
        return Some(0.0);
    }
    Some((a - b).abs() / a.abs().max(b.abs()))
}

/// [`run_matches`] with floats equal to a relative `tol` (0: to the last bit) and text equal.
fn run_close(case: &str, config: &str, args: &[String], skip: &[&str], tol: f64) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join(case);
    dad()
        .args(["run", config, "--quiet"])
        .args(args)
        .args(sets(&ALIGNED))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let got = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let want =
        std::fs::read_to_string(Path::new(FIXTURES).join(format!("{case}.trials.csv"))).unwrap();
    let kept = |rows: Vec<Vec<String>>| -> Vec<Vec<String>> {
        rows.into_iter()
            .filter(|r| !skip.contains(&r[1].as_str()))
            .collect()
    };
    let (got, want) = (kept(comparable(&got)), kept(comparable(&want)));
    assert_eq!(got.len(), want.len(), "{case}: row count");
    assert!(
        got.iter().any(|r| r[1] == "dagger+dad"),
        "{case}: no learned rows"
    );
    let mut worst = 0.0f64;
    for (g, w) in got.iter().zip(&want) {
        for (a, b) in g.iter().zip(w) {
            let d = cell_difference(a, b);
            assert!(d.is_some(), "{case}: {g:?} vs {w:?}");
            worst = worst.max(d.unwrap_or(0.0));
        }
    }
    eprintln!("{case}: largest relative difference {worst:e}");
    assert!(
        worst <= tol,
        "{case}: largest relative difference {worst:e} > {tol:e}"
    );
}

#[test]
fn aligned_preset_reproduces_the_cartpole_run_to_round_off() {
    run_close(
        "cartpole",
        "configs/cartpole.toml",
        &cartpole(&[]),
        &["expert"],
        CARTPOLE_TOL,
    );
}

#[test]
fn aligned_preset_with_holdout_reproduces_the_split_to_round_off() {
    let args = cartpole(&["dad.validation=\"holdout\""]);
    run_close(
        "cartpole_holdout",
        "configs/cartpole.toml",
        &args,
        &["expert"],
        CARTPOLE_TOL,
    );
}

#[test]
fn aligned_preset_reproduces_the_rff_helicopter_to_round_off() {
    // The fixture's learner: 50 features at the bandwidth configs/helicopter.toml had then
    // (1.0; the config's is now the tuned 4.0).
    let args = small(&[
        "task.horizon=30",
        "learner.rff.features=50",
        "learner.rff.bandwidth=1.0",
    ]);
    run_close("helicopter", "configs/helicopter.toml", &args, &[], RFF_TOL);
}

#[test]
fn aligned_preset_reproduces_the_erratic_bit_for_bit() {
    let args = small(&["experiment.initial_rollouts=2"]);
    run_matches("erratic", "configs/erratic.toml", &args, &[]);
}

#[test]
fn aligned_preset_with_holdout_reproduces_dad_fit_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit");
    dad()
        .args(["fit", "--quiet", "--data"])
        .arg(Path::new(FIXTURES).join("trajectories.csv"))
        .args(sets(&[
            "dad.iterations=5",
            "dad.preset=\"aligned\"",
            "dad.validation=\"holdout\"",
        ]))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let read = |p: &Path| std::fs::read_to_string(p).unwrap();
    // fit.csv gained a last column (the aligned error, here the same as the selection one).
    let got: Vec<String> = read(&out.join("fit.csv"))
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string())
        .collect();
    let want: Vec<String> = read(&Path::new(FIXTURES).join("fit.csv"))
        .lines()
        .map(str::to_string)
        .collect();
    assert_eq!(got, want);
    assert_eq!(
        read(&out.join("summary.csv")),
        read(&Path::new(FIXTURES).join("fit_summary.csv"))
    );
}

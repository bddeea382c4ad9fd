//! The cartpole expert (iLQR on the true dynamics) converges, says so in summary.txt, and is
//! built once for all the points of a sweep that share its system, task and controller.

mod common;

use std::path::Path;

use common::{dad, FAST};
use dad::config::{load, load_str, validate::validate, ExperimentSpec, Reference};
use dad::runner::RunResult;
use dad::trial::{ExpertCache, Shared, TrialData};

/// `configs/cartpole.toml` with `overrides`.
fn cartpole(overrides: &[&str]) -> ExperimentSpec {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let (config, source) = load(Path::new("configs/cartpole.toml"), &overrides).unwrap();
    validate(config, &source).unwrap()
}

/// The numbers of the note `iLQR converged: yes, N of M iterations (A accepted), last
/// relative decrease X (tolerance T), plan cost C`: (X, T).
fn decrease_and_tolerance(note: &str) -> (f64, f64) {
    let after = |key: &str| -> f64 {
        let rest = &note[note.find(key).unwrap_or_else(|| panic!("{key}: {note}")) + key.len()..];
        let end = rest.find([')', ',', ' ']).unwrap_or(rest.len());
        rest[..end]
            .parse()
            .unwrap_or_else(|e| panic!("{key}: {e}: {note}"))
    };
    (after("last relative decrease "), after("(tolerance "))
}

#[test]
fn converged_cartpole_expert_costs_below_the_capped_one() {
    // The 100-iteration expert cost 273.30 ± 0.05 (30 trials) on this config; measured
    // converged: 369 iterations, plan cost 78.57, evaluation cost 77.89 on trial 0.
    let spec = cartpole(&["experiment.trials=1"]);
    let shared = Shared::build(&spec);
    let note = shared.expert_note.clone().expect("iLQR reports");
    assert!(note.starts_with("iLQR converged: yes"), "{note}");
    let (rel, tol) = decrease_and_tolerance(&note);
    assert!(rel < tol && tol == 1e-9, "{note}");
    let data = TrialData::build(&spec, &shared, 0);
    let expert = data
        .references
        .iter()
        .find(|r| r.reference == Reference::Expert)
        .unwrap();
    assert_eq!(expert.failed, 0);
    assert!(expert.cost < 273.0, "expert cost {}", expert.cost);
}

#[test]
fn summary_carries_the_expert_convergence_line_below_its_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    dad()
        .args(["run", "configs/cartpole.toml", "--quiet"])
        .args(FAST)
        .args(["--set", "dad.iterations=2", "--out"])
        .arg(&out)
        .assert()
        .success();
    let summary = std::fs::read_to_string(out.join("summary.txt")).unwrap();
    let line = summary
        .lines()
        .find(|l| l.starts_with("expert: "))
        .unwrap_or_else(|| panic!("no expert line:\n{summary}"));
    assert!(line.contains("converged: yes"), "{line}");
    let (rel, tol) = decrease_and_tolerance(line);
    assert!(rel < tol, "{line}");
    // Printed under the cost-cap line.
    let lines: Vec<&str> = summary.lines().collect();
    let at = |p: &str| lines.iter().position(|l| l.starts_with(p)).unwrap();
    assert_eq!(at("expert: "), at("cost cap ") + 1);
}

/// The FAST cartpole point with `extra` overrides.
fn fast_spec(extra: &[&str]) -> ExperimentSpec {
    let text = std::fs::read_to_string("configs/cartpole.toml").unwrap();
    let mut overrides: Vec<String> = FAST
        .iter()
        .filter(|s| **s != "--set")
        .map(|s| s.to_string())
        .collect();
    overrides.extend(extra.iter().map(|s| s.to_string()));
    let (config, source) = load_str("configs/cartpole.toml", &text, &overrides).unwrap();
    validate(config, &source).unwrap()
}

fn run(specs: &[&ExperimentSpec], cache: &ExpertCache) -> Vec<RunResult> {
    let written = std::sync::Mutex::new(Vec::new());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let failed = pool
        .install(|| {
            dad::runner::run_points_cached(
                specs,
                &indicatif::ProgressBar::hidden(),
                cache,
                |i, result| -> Result<(), ()> {
                    written.lock().unwrap().push((i, result));
                    Ok(())
                },
            )
        })
        .unwrap();
    assert!(failed.is_empty(), "{failed:?}");
    let mut written = written.into_inner().unwrap();
    written.sort_by_key(|w| w.0);
    written.into_iter().map(|w| w.1).collect()
}

/// The `expert` rows of a result as text (every float to the last bit).
fn expert_rows(r: &RunResult) -> Vec<String> {
    r.records
        .iter()
        .filter(|x| x.method == "expert")
        .map(|x| {
            format!(
                "{} {} {} {} {} {}",
                x.trial, x.iteration, x.cost, x.best_cost, x.fresh_cost, x.status
            )
        })
        .collect()
}

#[test]
fn sweep_points_that_differ_in_dad_iterations_build_the_expert_once() {
    let (a, b) = (
        fast_spec(&["dad.iterations=2"]),
        fast_spec(&["dad.iterations=3"]),
    );
    assert_ne!(a.hash, b.hash);
    let cache = ExpertCache::new();
    let results = run(&[&a, &b], &cache);
    assert_eq!(cache.builds(), 1);
    assert_eq!(results.len(), 2);
    assert!(!expert_rows(&results[0]).is_empty());
    assert_eq!(expert_rows(&results[0]), expert_rows(&results[1]));
    assert_eq!(results[0].expert_note, results[1].expert_note);
    // The same rows as an expert built on its own, and a different controller is a new key.
    let alone = run(&[&a], &ExpertCache::new());
    assert_eq!(expert_rows(&alone[0]), expert_rows(&results[0]));
    let c = fast_spec(&["dad.iterations=2", "controller.ilqr.expert_tolerance=1e-3"]);
    run(&[&c], &cache);
    assert_eq!(cache.builds(), 2);
}

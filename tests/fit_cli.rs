//! `dad fit`, `dad eval`, `dad predict`, `dad simulate` and `dad run --save-trajectories` on
//! trajectory files: saved models reproduce the reported errors, a noise-free replay
//! reproduces a run's trajectories bit for bit, bad data exits 2 with one line naming the
//! row and writes nothing, a linear system is recovered, and DaD lowers the cartpole test
//! error (with the transition noise off, the authors' demo setting).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use assert_cmd::Command;
use dad::data::Trajectory;
use dad::model_file::ModelFile;
use dad::rng::{stream, Purpose};
use dad::trajio::{Split, TrajectoryFile};
use faer::{Col, Mat};
use rand::Rng;

fn dad() -> Command {
    Command::cargo_bin("dad").expect("binary built")
}

/// A fresh folder under cargo's per-target scratch space.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("fit_cli")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small cartpole `dad run` with the transition noise off and `--save-trajectories`,
/// made once for every test that needs it.
fn saved_run() -> &'static Path {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    RUN.get_or_init(|| {
        let out = scratch("run").join("out");
        dad()
            .args([
                "run",
                "configs/cartpole.toml",
                "--quiet",
                "--save-trajectories",
            ])
            .args(["--set", "experiment.trials=2"])
            .args(["--set", "experiment.iterations=3"])
            .args(["--set", "dad.iterations=3"])
            .args(["--set", "experiment.eval_rollouts=2"])
            .args(["--set", "experiment.initial_rollouts=3"])
            .args([
                "--set",
                "system.cartpole.transition_noise_std=[0.0, 0.0, 0.0, 0.0]",
            ])
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        out.join("trajectories.csv")
    })
}

/// `model,set,trajectories,error` rows as (model, set) → error.
fn summary(path: &Path) -> Vec<(String, String, f64)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].to_string(), f[1].to_string(), f[3].parse().unwrap())
        })
        .collect()
}

fn error_of(rows: &[(String, String, f64)], model: &str, set: &str) -> f64 {
    rows.iter()
        .find(|r| r.0 == model && r.1 == set)
        .unwrap_or_else(|| panic!("no {model}/{set} row"))
        .2
}

#[test]
fn saved_run_file_has_every_collected_trajectory() {
    let f = TrajectoryFile::read(saved_run(), &Default::default()).unwrap();
    assert_eq!(f.extra_columns, ["trial", "method", "iteration"]);
    let count = |method: &str| {
        f.trajectories
            .iter()
            .filter(|l| l.extras[0][1] == method)
            .count()
    };
    // Per trial: 3 initial, 5 test; per method and later iteration: 1 policy + 1 explore.
    assert_eq!(count("initial"), 2 * 3);
    assert_eq!(count("test"), 2 * 5);
    assert_eq!(count("dagger"), 2 * 2 * 2);
    assert_eq!(count("dagger+dad"), 2 * 2 * 2);
    assert!(f
        .trajectories
        .iter()
        .all(|l| (l.split == Split::Test) == (l.extras[0][1] == "test")));
}

#[test]
fn eval_of_the_saved_models_reproduces_the_errors_fit_reported() {
    let dir = scratch("reproduce");
    let data = saved_run();
    for learner in ["ridge", "rff"] {
        let fit = dir.join(learner);
        let mut args = vec!["fit", "--quiet", "--learner", learner];
        if learner == "rff" {
            args.extend(["--set", "learner.rff.features=60"]);
        }
        dad()
            .args(&args)
            .arg("--data")
            .arg(data)
            .arg("--out")
            .arg(&fit)
            .assert()
            .success();
        let reported = summary(&fit.join("summary.csv"));
        for (model, file) in [("initial", "initial.model.json"), ("dad", "dad.model.json")] {
            let out = dir.join(format!("{learner}-{model}-eval"));
            dad()
                .args(["eval", "--split", "test"])
                .arg("--model")
                .arg(fit.join(file))
                .arg("--data")
                .arg(data)
                .arg("--out")
                .arg(&out)
                .assert()
                .success();
            let got = error_of(&summary(&out.join("summary.csv")), model, "test");
            let want = error_of(&reported, model, "test");
            assert!(
                (got - want).abs() <= 1e-12,
                "{learner} {model}: eval {got}, fit {want}"
            );
        }
    }
}

#[test]
fn a_dad_model_that_is_the_initial_one_reports_its_own_errors_on_every_set() {
    // With no DaD iteration, DaD's model is its initial one, whose summary rows `dad fit`
    // takes over instead of recomputing them: each must still be what `dad eval` measures
    // of dad.model.json on that set (train, validation and test all differ).
    let file = demo_split_file([8, 6, 6], 20);
    let dir = scratch("initial-is-dad");
    let data = write(&dir, "data.csv", &file);
    let (fit, eval) = (dir.join("fit"), dir.join("eval"));
    dad()
        .args(["fit", "--quiet", "--set", "dad.iterations=0", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&fit)
        .assert()
        .success();
    dad()
        .args(["eval", "--model"])
        .arg(fit.join("dad.model.json"))
        .arg("--data")
        .arg(&data)
        .arg("--out")
        .arg(&eval)
        .assert()
        .success();
    let (reported, measured) = (
        summary(&fit.join("summary.csv")),
        summary(&eval.join("summary.csv")),
    );
    let errors: Vec<f64> = ["train", "validation", "test"]
        .iter()
        .map(|set| {
            let (got, want) = (
                error_of(&reported, "dad", set),
                error_of(&measured, "dad", set),
            );
            assert!((got - want).abs() <= 1e-12, "{set}: fit {got}, eval {want}");
            assert_eq!(got, error_of(&reported, "initial", set), "{set}");
            got
        })
        .collect();
    assert!(
        errors[0] != errors[1] && errors[1] != errors[2],
        "{errors:?}"
    );
}

#[test]
fn simulate_without_noise_reproduces_the_run_bit_for_bit() {
    let dir = scratch("simulate");
    let out = dir.join("sim.csv");
    dad()
        .args(["simulate", "--system", "cartpole"])
        .arg("--data")
        .arg(saved_run())
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let recorded = std::fs::read(saved_run()).unwrap();
    let simulated = std::fs::read(&out).unwrap();
    assert!(
        recorded == simulated,
        "simulated trajectories differ from the recorded ones"
    );
    // A different simulator gives different trajectories.
    let other = dir.join("heavy.csv");
    dad()
        .args([
            "simulate",
            "--system",
            "cartpole",
            "--set",
            "system.pole_mass=0.2",
        ])
        .arg("--data")
        .arg(saved_run())
        .arg("--out")
        .arg(&other)
        .assert()
        .success();
    assert!(std::fs::read(&other).unwrap() != recorded);
}

/// Writes `file` into `dir/name` and returns the path.
/// Noise-free demo cartpole trajectories of `steps` steps, labelled train, validation and
/// test (`counts` of each, from their own seeded streams).
fn demo_split_file(counts: [usize; 3], steps: usize) -> TrajectoryFile {
    let sys = dad::demo::system();
    let mut file = TrajectoryFile::from_trajectories(4, 1, Vec::new());
    file.has_split = true;
    let roles = [
        (Purpose::InitialData, Split::Train),
        (Purpose::Eval, Split::Validation),
        (Purpose::Test, Split::Test),
    ];
    for ((purpose, split), n) in roles.into_iter().zip(counts) {
        let trajectories = dad::demo::trajectories(&sys, n, steps, 0, purpose);
        for mut l in TrajectoryFile::from_trajectories(4, 1, trajectories).trajectories {
            l.id = file.trajectories.len().to_string();
            l.split = split;
            file.trajectories.push(l);
        }
    }
    file
}

fn write(dir: &Path, name: &str, file: &TrajectoryFile) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, file.to_csv()).unwrap();
    p
}

/// `count` trajectories of `steps` steps: x_0 = `start(rng)`, then `step(x_t, rng)` gives
/// (x_{t+1}, u_t).
fn roll_out(
    rng: &mut dad::rng::TrialRng,
    count: usize,
    steps: usize,
    start: impl Fn(&mut dad::rng::TrialRng) -> Col<f64>,
    step: impl Fn(&Col<f64>, &mut dad::rng::TrialRng) -> (Col<f64>, Col<f64>),
) -> Vec<Trajectory> {
    (0..count)
        .map(|_| {
            let mut states = vec![start(rng)];
            let mut controls = vec![];
            for _ in 0..steps {
                let (next, u) = step(&states[states.len() - 1], rng);
                states.push(next);
                controls.push(u);
            }
            Trajectory {
                states: states.into(),
                controls: controls.into(),
            }
        })
        .collect()
}

#[test]
fn both_models_recover_a_known_linear_system() {
    let a = faer::mat![[0.98, 0.05, 0.0], [-0.05, 0.97, 0.02], [0.0, 0.0, 0.9]];
    let b = faer::mat![[0.0], [0.1], [0.05]];
    let mut rng = stream(3, 0, Purpose::Test, 0);
    let trajs = roll_out(
        &mut rng,
        12,
        30,
        |rng| Col::from_fn(3, |_| rng.random_range(-1.0..1.0)),
        |x, rng| {
            let u = Col::from_fn(1, |_| rng.random_range(-1.0..1.0));
            (&a * x + &b * &u, u)
        },
    );
    let dir = scratch("linear");
    let data = write(
        &dir,
        "linear.csv",
        &TrajectoryFile::from_trajectories(3, 1, trajs),
    );
    let out = dir.join("fit");
    dad()
        .args(["fit", "--quiet", "--set", "learner.ridge.alpha=1e-10"])
        .args(["--set", "dad.iterations=5"])
        .arg("--data")
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    for file in ["initial.model.json", "dad.model.json"] {
        let m = ModelFile::read(&out.join(file)).unwrap().build().unwrap();
        let x = Col::from_fn(3, |i| 0.3 * i as f64 - 0.2);
        let (ah, bh) = m.jacobians(x.as_ref(), Col::zeros(1).as_ref());
        let err = |p: &Mat<f64>, q: &Mat<f64>| (p - q).norm_max();
        assert!(err(&ah, &a) < 1e-6, "{file}: A error {}", err(&ah, &a));
        assert!(err(&bh, &b) < 1e-6, "{file}: B error {}", err(&bh, &b));
    }
    let rows = summary(&out.join("summary.csv"));
    for model in ["initial", "dad"] {
        assert!(error_of(&rows, model, "validation") < 1e-6);
    }
}

#[test]
fn with_transition_noise_off_aligned_dad_lowers_the_cartpole_test_error_and_the_authors_raises_it()
{
    // The authors' demo setting (`dad::demo`): the state evolves without transition noise.
    // Measured here: initial 0.0691; the aligned variant's DaD 0.0626; the authors' DaD
    // (the default) selects a model that runs a step ahead, 5× worse on the aligned error
    // (tests/dad_learning.rs has the same on other data).
    let file = demo_split_file([25, 25, 50], dad::demo::STEPS);
    let dir = scratch("cartpole");
    let data = write(&dir, "cartpole.csv", &file);
    for preset in ["aligned", "authors"] {
        let out = dir.join(format!("fit-{preset}"));
        let printed = dad()
            .arg("fit")
            .arg("--data")
            .arg(&data)
            .arg("--out")
            .arg(&out)
            .args(["--set", &format!("dad.preset=\"{preset}\"")])
            .output()
            .unwrap();
        assert!(printed.status.success());
        let text = String::from_utf8_lossy(&printed.stdout);
        assert!(text.contains("25 train, 25 validation, 50 test"), "{text}");
        let rows = summary(&out.join("summary.csv"));
        let (initial, with_dad) = (
            error_of(&rows, "initial", "test"),
            error_of(&rows, "dad", "test"),
        );
        if preset == "aligned" {
            assert!(
                with_dad < 0.95 * initial,
                "initial {initial}, dad {with_dad}"
            );
        } else {
            assert!(
                with_dad > 2.0 * initial,
                "initial {initial}, dad {with_dad}"
            );
        }
        let fit_csv = std::fs::read_to_string(out.join("fit.csv")).unwrap();
        assert!(
            fit_csv.starts_with(
                "iteration,generated,kept,dataset_size,validation_error,validation_aligned_error\n0,0,0,1250,"
            ),
            "{fit_csv}"
        );
        assert_eq!(fit_csv.lines().count(), 1 + 26);
        // The authors' last refit is never evaluated.
        let last = fit_csv.lines().last().unwrap_or_default();
        assert_eq!(last.ends_with(",NaN,NaN"), preset == "authors", "{last}");
    }
}

#[test]
fn the_default_fit_never_returns_a_dad_model_much_worse_than_the_plain_one_on_the_demo() {
    // `dad fit`'s default is the aligned preset: the initial model is a candidate and the
    // selection reads the aligned multi-step error, so on the demo data (50 train, 50 test)
    // DaD's test error stays within 5 % of the plain model's for ridge and RFF (measured:
    // 0.914× and 1.000×). The authors' preset on the same data selects a model 2.5× worse,
    // and the summary says so.
    let dir = scratch("default_preset");
    let data = write(&dir, "demo.csv", &dad::demo::file_with_test(0, 50));
    let fit = |out: &Path, extra: &[&str]| {
        let printed = dad()
            .arg("fit")
            .arg("--data")
            .arg(&data)
            .arg("--out")
            .arg(out)
            .args(extra)
            .output()
            .unwrap();
        assert!(printed.status.success());
        let rows = summary(&out.join("summary.csv"));
        let ratio = error_of(&rows, "dad", "test") / error_of(&rows, "initial", "test");
        (String::from_utf8_lossy(&printed.stdout).into_owned(), ratio)
    };
    for learner in ["ridge", "rff"] {
        let (text, ratio) = fit(&dir.join(learner), &["--learner", learner]);
        assert!(ratio <= 1.05, "{learner}: dad / initial = {ratio}");
        assert!(text.contains("DaD preset: aligned ("), "{text}");
        assert!(text.contains("--set dad.preset='\"authors\"'"), "{text}");
        assert!(!text.contains("warning:"), "{text}");
        // 50 distinct trajectories: the validation set is the training set, counted once.
        assert!(
            text.contains(": 100 trajectories (50 train, 50 validation, 50 test)"),
            "{text}"
        );
    }
    let (text, ratio) = fit(&dir.join("authors"), &["--set", "dad.preset=\"authors\""]);
    assert!(ratio > 2.0, "authors: {ratio}");
    assert!(text.contains("DaD preset: authors ("), "{text}");
    assert!(
        text.contains(&format!(
            "warning: the DaD model's test error is {ratio:.6}x the initial model's"
        )),
        "{text}"
    );
}

#[test]
fn predict_writes_the_roll_out_next_to_the_truth() {
    let dir = scratch("predict");
    let fit = dir.join("fit");
    dad()
        .args(["fit", "--quiet", "--set", "dad.iterations=2"])
        .arg("--data")
        .arg(saved_run())
        .arg("--out")
        .arg(&fit)
        .assert()
        .success();
    let out = dir.join("pred.csv");
    dad()
        .args(["predict", "--split", "test"])
        .arg("--model")
        .arg(fit.join("dad.model.json"))
        .arg("--data")
        .arg(saved_run())
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(
        header,
        "traj,t,x0,x1,x2,x3,u0,split,trial,method,iteration,pred_x0,pred_x1,pred_x2,pred_x3,error"
    );
    // The file reads back as the truth, and with the pred_ columns as the roll-out.
    let truth = TrajectoryFile::read(&out, &Default::default()).unwrap();
    assert!(truth.trajectories.iter().all(|l| l.split == Split::Test));
    let cols = dad::trajio::Columns::from_lists(Some("pred_x0,pred_x1,pred_x2,pred_x3"), None);
    let pred = TrajectoryFile::read(&out, &cols).unwrap();
    let (t0, p0) = (
        &truth.trajectories[0].trajectory,
        &pred.trajectories[0].trajectory,
    );
    assert_eq!(t0.states[0], p0.states[0]);
    assert_ne!(t0.states[5], p0.states[5]);
}

#[test]
fn fit_projection_is_saved_with_the_model_and_applied_by_predict() {
    // Helicopter trajectories (21-D, quaternion in x17..x20) under small random commands
    // about its hold, from the noise-free simulator.
    let heli = dad::commands::simulate::build_system("helicopter", &[]).unwrap();
    let mut rng = stream(5, 0, Purpose::Test, 0);
    let trajs = roll_out(
        &mut rng,
        8,
        40,
        |_| heli.nominal_initial_state(),
        |x, rng| {
            let hold = heli.zero_control(x.as_ref());
            let u = Col::from_fn(4, |i| hold[i] + rng.random_range(-0.02..0.02));
            (heli.step(x.as_ref(), u.as_ref(), None), u)
        },
    );
    let dir = scratch("projection");
    let data = write(
        &dir,
        "heli.csv",
        &TrajectoryFile::from_trajectories(21, 4, trajs),
    );
    // The largest |‖q̂‖ − 1| over the predicted states of `dad predict` after a fit with `set`.
    let quaternion_drift = |name: &str, set: &[&str]| -> f64 {
        let fit = dir.join(name);
        dad()
            .args(["fit", "--quiet", "--set", "dad.iterations=3"])
            .args(set)
            .arg("--data")
            .arg(&data)
            .arg("--out")
            .arg(&fit)
            .assert()
            .success();
        let out = dir.join(format!("{name}.csv"));
        dad()
            .arg("predict")
            .arg("--model")
            .arg(fit.join("dad.model.json"))
            .arg("--data")
            .arg(&data)
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        let cols: Vec<String> = (0..21).map(|i| format!("pred_x{i}")).collect();
        let cols = dad::trajio::Columns::from_lists(Some(&cols.join(",")), None);
        let pred = TrajectoryFile::read(&out, &cols).unwrap();
        pred.trajectories
            .iter()
            .flat_map(|l| l.trajectory.states.iter())
            .map(|x| ((17..21).map(|i| x[i] * x[i]).sum::<f64>().sqrt() - 1.0).abs())
            .fold(0.0, f64::max)
    };
    let projected = quaternion_drift("projected", &["--set", "fit.projection=\"helicopter\""]);
    let free = quaternion_drift("free", &[]);
    // Measured: 2.2e-16 with the projection, 0.077 without.
    assert!(projected < 1e-12, "with the projection: {projected:e}");
    assert!(free > 1e-9, "without it: {free:e}");
}

/// Runs `args`, expecting exit 2, one line on stderr containing `want`, and no `out`.
fn rejects(args: &[&str], data: &Path, out: &Path, want: &str) {
    let o = dad()
        .args(args)
        .arg("--data")
        .arg(data)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(want), "{args:?}: {err:?} lacks {want:?}");
    assert!(!out.exists(), "{args:?}: output written on bad input");
}

#[test]
fn every_bad_data_case_exits_2_naming_the_row_and_writes_nothing() {
    let dir = scratch("bad");
    let good =
        "traj,t,x0,x1,u0\n0,0,1,2,0.5\n0,1,1.1,2.1,0.4\n0,2,1.2,2.2,\n1,0,0,0,1\n1,1,0.1,0.2,\n";
    let cases = [
        (
            "missing_traj",
            "t,x0,x1,u0\n0,1,2,0.5\n1,1,2,\n",
            "bad.csv:1: missing column `traj`",
        ),
        (
            "missing_state",
            "traj,t,x1,u0\n0,0,2,0.5\n0,1,2,\n",
            "bad.csv:1: missing column `x0`",
        ),
        (
            "nan_state",
            "traj,t,x0,x1,u0\n0,0,1,2,0.5\n0,1,nan,2,\n",
            "bad.csv:3: x0 = \"nan\" is not finite",
        ),
        (
            "inf_control",
            "traj,t,x0,x1,u0\n0,0,1,2,inf\n0,1,1,2,\n",
            "bad.csv:2: u0 = \"inf\" is not finite",
        ),
        (
            "gap",
            "traj,t,x0,x1,u0\n0,0,1,2,0.5\n0,2,1,2,\n",
            "bad.csv:3: traj 0: t = 2 follows t = 0 (a gap in t)",
        ),
        (
            "duplicate",
            "traj,t,x0,x1,u0\n0,0,1,2,0.5\n0,1,1,2,1\n0,1,1,2,\n",
            "bad.csv:4: traj 0: duplicate t = 1",
        ),
        (
            "short",
            "traj,t,x0,x1,u0\n0,0,1,2,0.5\n0,1,1,2,\n1,0,1,2,\n",
            "bad.csv:4: traj 1 has 1 row",
        ),
        (
            "missing_control",
            "traj,t,x0,x1,u0\n0,0,1,2,\n0,1,1,2,\n",
            "bad.csv:2: traj 0: controls are empty or nan before its last row",
        ),
    ];
    for (name, text, want) in cases {
        let data = dir.join("bad.csv");
        std::fs::write(&data, text).unwrap();
        let out = dir.join(format!("out-{name}"));
        rejects(&["fit"], &data, &out, want);
        rejects(&["simulate", "--system", "cartpole"], &data, &out, want);
    }
    // The same data is fine; eval and predict reject bad data the same way.
    let data = dir.join("good.csv");
    std::fs::write(&data, good).unwrap();
    let fit = dir.join("fit");
    dad()
        .args(["fit", "--quiet", "--set", "dad.iterations=1"])
        .arg("--data")
        .arg(&data)
        .arg("--out")
        .arg(&fit)
        .assert()
        .success();
    let model = fit.join("dad.model.json");
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "traj,t,x0,x1,u0\n0,0,1,2,0.5\n0,2,1,2,\n").unwrap();
    let m = model.to_str().unwrap();
    rejects(
        &["eval", "--model", m],
        &bad,
        &dir.join("eval-out"),
        "bad.csv:3:",
    );
    rejects(
        &["predict", "--model", m],
        &bad,
        &dir.join("pred.csv"),
        "bad.csv:3:",
    );
    // Column mapping: other names work when given, and a missing one is named.
    let named = dir.join("named.csv");
    std::fs::write(&named, good.replacen("x0,x1,u0", "pos,vel,force", 1)).unwrap();
    rejects(
        &["fit", "--state-columns", "pos,speed"],
        &named,
        &dir.join("o1"),
        "missing column `speed`",
    );
    dad()
        .args([
            "fit",
            "--quiet",
            "--state-columns",
            "pos,vel",
            "--control-columns",
            "force",
        ])
        .args(["--set", "dad.iterations=1"])
        .arg("--data")
        .arg(&named)
        .arg("--out")
        .arg(dir.join("named-fit"))
        .assert()
        .success();
    // Wrong dimensions for the model or the simulator.
    rejects(
        &["simulate", "--system", "cartpole"],
        &data,
        &dir.join("sim.csv"),
        "2 states and 1 controls, but cartpole has 4 and 1",
    );
}

#[test]
fn bad_settings_and_an_occupied_folder_exit_2() {
    let dir = scratch("settings");
    let data = saved_run();
    let out = dir.join("fit");
    rejects(
        &["fit", "--learner", "gp"],
        data,
        &out,
        "--learner gp: unknown learner; expected one of ridge, rff",
    );
    rejects(
        &["fit", "--set", "learner.ridge.alpha=-1"],
        data,
        &out,
        "learner.ridge.alpha: must be >= 0",
    );
    rejects(&["fit", "--set", "fit.sed=3"], data, &out, "fit.sed");
    rejects(
        &["fit", "--set", "fit.projection=\"glider\""],
        data,
        &out,
        "fit.projection: unknown system \"glider\"",
    );
    rejects(
        &["fit", "--set", "fit.projection=\"helicopter\""],
        data,
        &out,
        "projects states of 21 entries, but the data has 4",
    );
    rejects(
        &["simulate", "--system", "glider"],
        data,
        &dir.join("s.csv"),
        "unknown variant `glider`",
    );
    rejects(
        &["simulate", "--system", "cartpole", "--set", "system.dt=-1"],
        data,
        &dir.join("s.csv"),
        "system.cartpole.dt: must be > 0",
    );
    let args = ["fit", "--quiet", "--set", "dad.iterations=1"];
    dad()
        .args(args)
        .arg("--data")
        .arg(data)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let o = dad()
        .args(args)
        .arg("--data")
        .arg(data)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("already exists; use --force"));
    dad()
        .args(args)
        .arg("--force")
        .arg("--data")
        .arg(data)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
}

#[test]
fn the_initial_model_is_the_plain_fit_whether_or_not_dad_sub_samples() {
    // `dad fit` takes DaD's first fit as the initial model when DaD fitted every pair, and
    // fits it plainly when DaD sub-sampled (`max_train_pairs`): either way its errors are
    // those of the learner on all training pairs, rolled out afresh.
    use dad::commands::fit::{fit, FitConfig};
    use dad::dad::{multistep_error, Fitter};
    let file = dad::demo::file_with_test(0, 10);
    for (cap, subsampled) in [("200000", false), ("300", true)] {
        let set = [
            format!("dad.max_train_pairs={cap}"),
            "dad.iterations=3".to_string(),
        ];
        let (cfg, _) = FitConfig::load(None, &set).unwrap();
        let out = fit(&file, &cfg, "demo").unwrap();
        assert_eq!(out.dad.plain_initial.is_none(), subsampled);
        let learner = cfg.learner.build();
        let fitter = Fitter {
            learner: learner.as_ref(),
            dad: &cfg.dad,
            project: None,
        };
        let pick = |idx: &[usize]| -> Vec<Trajectory> {
            idx.iter()
                .map(|&i| file.trajectories[i].trajectory.clone())
                .collect()
        };
        let plain = fitter.plain(&pick(&out.train), cfg.fit.seed).unwrap();
        for (set, idx) in [
            ("train", &out.train),
            ("validation", &out.validation),
            ("test", &out.test),
        ] {
            let want = multistep_error(plain.as_ref(), &pick(idx), None);
            let row = out
                .summary
                .iter()
                .find(|r| r.model == "initial" && r.set == set);
            assert_eq!(
                row.map(|r| r.error.to_bits()),
                Some(want.to_bits()),
                "{cap} {set}"
            );
        }
        // Sub-sampled, DaD's own first model is another fit (its error differs).
        let first = out.dad.iterations[0].validation_aligned_error;
        let initial = out.summary[1].error;
        assert_eq!(first.to_bits() != initial.to_bits(), subsampled, "{cap}");
    }
}

//! Bad data files never crash, beside the config fuzz (`tests/config_fuzz.rs`): seeded
//! mutations of trajectory CSVs (bad cells, non-finite and huge numbers, rows and columns
//! deleted, repeated or swapped, broken quoting, truncation, renamed headers) and of saved
//! model JSON files (values of the wrong type or size, arrays grown and cut, keys removed
//! and added, bad dimensions, a broken or foreign config, truncation) go through what
//! `dad fit`, `dad eval` and `dad predict` do. In process, every case either passes or fails
//! with one line naming the file, and never panics; a CSV that parses is written back
//! unchanged and a model `dad fit` makes reads back. A few cases of each go through the
//! binary: exit 0 or 2, and one line on stderr.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use dad::commands::eval::{self, horizon_curve, EvalArgs};
use dad::commands::fit::{fit, FitConfig};
use dad::commands::predict::{self, PredictArgs};
use dad::commands::DataArgs;
use dad::dad::multistep_error;
use dad::data::Trajectory;
use dad::model_file::{ModelFile, SavedModel, FORMAT, VERSION};
use dad::trajio::{Columns, TrajectoryFile};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

/// Cases per run of each fuzz (bounded so the file takes seconds); `DAD_FUZZ_CASES` and
/// `DAD_FUZZ_SEED` run a longer or different search by hand, as for the config fuzz.
const CASES: usize = 1500;
const CSV_LABEL: &str = "fuzz.csv";
const MODEL_LABEL: &str = "fuzz.model.json";

fn env(k: &str, d: u64) -> u64 {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

fn pick<'a, T>(rng: &mut ChaCha8Rng, v: &'a [T]) -> &'a T {
    &v[rng.random_range(0..v.len())]
}

/// Runs `f`, turning a panic into its message.
fn no_panic<T>(f: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        Err(format!("panicked: {msg}"))
    })
}

/// An error message users see: one line, not too long, starting with `start`.
fn one_line(msg: &str, start: &str) -> Result<(), String> {
    if msg.contains(['\n', '\r']) {
        return Err(format!("message is not one line: {msg:?}"));
    }
    if msg.chars().count() > 500 {
        return Err(format!("message longer than 500 characters: {msg}"));
    }
    if !msg.starts_with(start) {
        return Err(format!("message does not start with {start:?}: {msg}"));
    }
    Ok(())
}

/// A valid trajectory file: `trajs` trajectories of `steps` steps of a stable linear system
/// with n states and m controls, optionally a `split` column and an extra column.
fn base_csv(n: usize, m: usize, trajs: usize, steps: usize, split: bool, extra: bool) -> String {
    let mut head = vec!["traj".to_string(), "t".to_string()];
    head.extend((0..n).map(|i| format!("x{i}")));
    head.extend((0..m).map(|i| format!("u{i}")));
    if split {
        head.push("split".into());
    }
    if extra {
        head.push("note".into());
    }
    let mut s = head.join(",") + "\n";
    for k in 0..trajs {
        let mut x: Vec<f64> = (0..n).map(|i| 0.3 * (k + i) as f64 - 0.4).collect();
        let which = ["train", "train", "validation", "test", ""][k % 5];
        for t in 0..=steps {
            let u: Vec<f64> = (0..m)
                .map(|j| (0.9 * t as f64 + k as f64 + j as f64).sin())
                .collect();
            let mut row = vec![k.to_string(), t.to_string()];
            row.extend(x.iter().map(|v| v.to_string()));
            row.extend(u.iter().map(|v| {
                if t < steps {
                    v.to_string()
                } else {
                    String::new()
                }
            }));
            if split {
                row.push(which.into());
            }
            if extra {
                row.push(format!("r{t}"));
            }
            s.push_str(&(row.join(",") + "\n"));
            let drive: f64 = u.iter().sum::<f64>() * 0.1;
            x = (0..n)
                .map(|i| 0.9 * x[i] + 0.05 * x[(i + 1) % n] + drive + 0.001 * (t * (i + 1)) as f64)
                .collect();
        }
    }
    s
}

/// Cells that are out of place in a trajectory file.
const BAD_CELLS: &[&str] = &[
    "",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "abc",
    "0x10",
    "\"1,5\"",
    "\"",
    "-0",
    "18446744073709551616",
    "-1",
    "3.5",
    "train",
    "validation",
    "test",
    "bogus",
    " 7 ",
    "é",
    "traj",
    "t",
    "x0",
    "u0",
    "split",
    "1e400",
    "0",
    "99",
];

/// One random mutation of a CSV text.
fn mutate_csv(rng: &mut ChaCha8Rng, text: &str) -> String {
    let mut rows: Vec<Vec<String>> = text
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    let cols = rows.first().map_or(0, Vec::len);
    let n_rows = rows.len();
    if n_rows == 0 {
        return format!("{text}traj,t,x0\n");
    }
    match rng.random_range(0..15) {
        // A cell (header included) replaced by a bad one.
        0..=3 => {
            let r = rng.random_range(0..n_rows);
            let c = rng.random_range(0..rows[r].len().max(1));
            if let Some(cell) = rows[r].get_mut(c) {
                *cell = pick(rng, BAD_CELLS).to_string();
            }
        }
        // A row deleted, repeated, or two swapped.
        4 => {
            rows.remove(rng.random_range(0..n_rows));
        }
        5 => {
            let r = rng.random_range(0..n_rows);
            let row = rows[r].clone();
            rows.insert(rng.random_range(0..=n_rows), row);
        }
        6 => {
            let (a, b) = (rng.random_range(0..n_rows), rng.random_range(0..n_rows));
            rows.swap(a, b);
        }
        // A column deleted or repeated.
        7 if cols > 0 => {
            let c = rng.random_range(0..cols);
            for r in &mut rows {
                if c < r.len() {
                    r.remove(c);
                }
            }
        }
        8 if cols > 0 => {
            let c = rng.random_range(0..cols);
            for r in &mut rows {
                if let Some(v) = r.get(c).cloned() {
                    r.insert(c, v);
                }
            }
        }
        // A t shifted, or a row moved to another trajectory.
        9 if n_rows > 1 => {
            let r = rng.random_range(1..n_rows);
            let c = if rng.random_bool(0.5) { 1 } else { 0 };
            if let Some(cell) = rows[r].get_mut(c) {
                let v: i64 = cell.parse().unwrap_or(0);
                *cell = (v + *pick(rng, &[-2i64, -1, 1, 2, 1000])).to_string();
            }
        }
        // A field too many or too few.
        10 => {
            let r = rng.random_range(0..n_rows);
            if rng.random_bool(0.5) {
                rows[r].push("1".into());
            } else {
                rows[r].pop();
            }
        }
        // A header renamed to a state or control of another index.
        11 if cols > 2 => {
            let c = rng.random_range(2..cols);
            rows[0][c] = pick(rng, &["x7", "u3", "x01", "u", "X0", "traj", "split"]).to_string();
        }
        // Line endings, a byte-order mark, blank lines.
        12 => {
            let joined = rows
                .iter()
                .map(|r| r.join(","))
                .collect::<Vec<_>>()
                .join("\n");
            return match rng.random_range(0..3) {
                0 => joined.replace('\n', "\r\n") + "\r\n",
                1 => format!("\u{feff}{joined}\n"),
                _ => joined.replace('\n', "\n\n") + "\n",
            };
        }
        // Truncated, or a character inserted.
        13 => {
            let cut = rng.random_range(0..=text.len());
            let cut = (0..=cut)
                .rev()
                .find(|&c| text.is_char_boundary(c))
                .unwrap_or(0);
            return text[..cut].to_string();
        }
        _ => {
            const NOISE: &[char] = &['"', ',', '\n', '\r', '-', '.', 'e', ' ', '\0', 'é', '#'];
            let mut chars: Vec<char> = text.chars().collect();
            let at = rng.random_range(0..=chars.len());
            chars.insert(at, *pick(rng, NOISE));
            return chars.into_iter().collect();
        }
    }
    rows.iter().map(|r| r.join(",") + "\n").collect()
}

/// What a case did.
#[derive(Debug, PartialEq)]
enum Outcome {
    Rejected,
    Accepted,
}

/// The trajectories of a file.
fn all(file: &TrajectoryFile) -> Vec<Trajectory> {
    file.trajectories
        .iter()
        .map(|l| l.trajectory.clone())
        .collect()
}

/// The saved form of `model` (fitted on `file`) as `dad fit` writes it.
fn saved(
    model: &dyn dad::learn::Model,
    file: &TrajectoryFile,
    config: &str,
) -> Result<String, String> {
    let f = ModelFile {
        format: FORMAT.into(),
        version: VERSION,
        method: "dad".into(),
        dad_iteration: 0,
        validation_error: 0.5,
        state_columns: file.state_columns.clone(),
        control_columns: file.control_columns.clone(),
        data: CSV_LABEL.into(),
        config: config.into(),
        model: SavedModel::of(model).map_err(|e| e.to_string())?,
    };
    Ok(f.to_json())
}

/// What `dad fit` does with a CSV text, then `dad eval`'s computations on its models.
fn csv_case(text: &str, cfg: &FitConfig, resolved: &str) -> Result<Outcome, String> {
    let file = match TrajectoryFile::parse(CSV_LABEL, text, &Columns::default()) {
        Err(e) => {
            one_line(&e.to_string(), &format!("{CSV_LABEL}:"))?;
            return Ok(Outcome::Rejected);
        }
        Ok(f) => f,
    };
    // Written back (as `dad predict` and `dad simulate` do), it reads the same.
    let again = TrajectoryFile::parse("again.csv", &file.to_csv(), &Columns::default())
        .map_err(|e| format!("its own CSV does not read back: {e}"))?;
    if again.to_csv() != file.to_csv() {
        return Err("its CSV changes when read back".into());
    }
    let outcome = match fit(&file, cfg, CSV_LABEL) {
        Err(e) => {
            one_line(&e.to_string(), "")?;
            return Ok(Outcome::Rejected);
        }
        Ok(o) => o,
    };
    let trajs = all(&file);
    for model in [outcome.initial.as_ref(), outcome.dad.model.as_ref()] {
        let json = saved(model, &file, resolved)?;
        let back = ModelFile::parse("fit.model.json", &json)
            .map_err(|e| format!("a model dad fit made does not read back: {e}"))?;
        let m = back.build().map_err(|e| e.to_string())?;
        let _ = multistep_error(m.as_ref(), &trajs, None);
        let curve = horizon_curve(m.as_ref(), &trajs, None);
        if curve.is_empty() {
            return Err("empty horizon curve".into());
        }
    }
    Ok(Outcome::Accepted)
}

#[test]
fn thousands_of_mutated_trajectory_csvs_never_panic_through_fit_and_eval() {
    let bases = [
        base_csv(2, 1, 5, 8, false, false),
        base_csv(3, 2, 6, 6, true, true),
        base_csv(1, 0, 4, 5, false, false),
    ];
    let (cfg, resolved) = FitConfig::load(None, &["dad.iterations=2".into()]).unwrap();
    for b in &bases {
        assert_eq!(
            csv_case(b, &cfg, &resolved),
            Ok(Outcome::Accepted),
            "a base file"
        );
    }
    let cases = env("DAD_FUZZ_CASES", CASES as u64) as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(env("DAD_FUZZ_SEED", 11));
    let (mut accepted, mut rejected) = (0, 0);
    let mut failures = Vec::new();
    for case in 0..cases {
        let mut text = bases[case % bases.len()].clone();
        for _ in 0..rng.random_range(1..=3) {
            text = mutate_csv(&mut rng, &text);
        }
        match no_panic(|| csv_case(&text, &cfg, &resolved)) {
            Ok(Outcome::Accepted) => accepted += 1,
            Ok(Outcome::Rejected) => rejected += 1,
            Err(why) => failures.push(format!("case {case}: {why}\n{text}")),
        }
    }
    if std::env::var_os("DAD_FUZZ_SHOW").is_some() {
        for f in &failures {
            eprintln!("FAIL {}", f.lines().next().unwrap_or(""));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {cases} cases failed; the first:\n{}",
        failures.len(),
        failures[0]
    );
    // The mutator must produce bad input, and not only bad input.
    assert!(
        rejected > cases / 3 && accepted > cases / 20,
        "{accepted} accepted, {rejected} rejected"
    );
}

/// JSON values out of place in a model file.
fn bad_values() -> Vec<Value> {
    serde_json::from_str(
        r#"[null, true, false, "", "x", 0, -1, 1, 2, 3, 0.5, -0.0, 1e308, -1e308, 5e-324,
            18446744073709551615, 4294967296, 1099511627776, [], [0.0], [1.0, 2.0], {},
            {"rows": 1, "cols": 1, "data": [1.0]}, {"rows": 4294967296, "cols": 4294967296, "data": []},
            "ridge", "rff", "dad-model", 2]"#,
    )
    .unwrap()
}

/// Configs a model file may carry.
const CONFIGS: &[&str] = &[
    "",
    "not toml [",
    "[fit]\nprojection = \"helicopter\"\n",
    "[fit]\nprojection = \"glider\"\n",
    "[fit]\nseed = \"x\"\n",
    "[learner.gp]\n",
    "[fit]\nseed = 0\nzz = 1\n",
];

/// A path in a JSON value: object keys and array indices.
#[derive(Clone)]
enum Seg {
    Key(String),
    Index(usize),
}

fn paths(v: &Value, at: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
    out.push(at.clone());
    match v {
        Value::Object(map) => {
            for (k, child) in map {
                at.push(Seg::Key(k.clone()));
                paths(child, at, out);
                at.pop();
            }
        }
        Value::Array(items) => {
            // A few entries of long arrays, not all.
            for i in [0, items.len() / 2, items.len().saturating_sub(1)] {
                if let Some(child) = items.get(i) {
                    at.push(Seg::Index(i));
                    paths(child, at, out);
                    at.pop();
                }
            }
        }
        _ => {}
    }
}

fn node<'a>(v: &'a mut Value, path: &[Seg]) -> Option<&'a mut Value> {
    path.iter().try_fold(v, |v, s| match s {
        Seg::Key(k) => v.get_mut(k.as_str()),
        Seg::Index(i) => v.get_mut(*i),
    })
}

/// One random mutation of a model file's text.
fn mutate_model(rng: &mut ChaCha8Rng, text: &str, bad: &[Value]) -> String {
    let op = rng.random_range(0..10);
    if op >= 8 {
        // Truncated, or one character changed.
        let chars: Vec<char> = text.chars().collect();
        if chars.is_empty() {
            return "{".into();
        }
        let at = rng.random_range(0..chars.len());
        return if op == 8 {
            chars[..at].iter().collect()
        } else {
            let mut c = chars;
            c[at] = *pick(rng, &['"', '{', ']', ',', '9', '-', 'e', ' ']);
            c.into_iter().collect()
        };
    }
    let Ok(mut v) = serde_json::from_str::<Value>(text) else {
        return text.to_string();
    };
    let mut all = Vec::new();
    paths(&v, &mut Vec::new(), &mut all);
    let path = pick(rng, &all).clone();
    if let Some(n) = node(&mut v, &path) {
        match (op, n) {
            (0..=3, n) => *n = pick(rng, bad).clone(),
            (4, Value::Array(items)) => match rng.random_range(0..3) {
                0 => items.push(items.first().cloned().unwrap_or(Value::from(1.0))),
                1 => {
                    items.pop();
                }
                _ => items.truncate(items.len() / 2),
            },
            (5, Value::Object(map)) => {
                let keys: Vec<String> = map.keys().cloned().collect();
                if rng.random_bool(0.5) && !keys.is_empty() {
                    map.remove(pick(rng, &keys).as_str());
                } else {
                    map.insert("zz_unknown".into(), Value::from(1));
                }
            }
            (6, _) => {
                if let Some(c) = v.get_mut("config") {
                    *c = Value::from(*pick(rng, CONFIGS));
                }
            }
            // A dimension changed.
            (_, _) => {
                let key = *pick(rng, &["n_x", "n_u", "rows", "cols"]);
                let model = v.get_mut("model");
                let target = match rng.random_range(0..3) {
                    0 => model.and_then(|m| m.get_mut(key)),
                    1 => model
                        .and_then(|m| m.get_mut("weights"))
                        .and_then(|w| w.get_mut(key)),
                    _ => model
                        .and_then(|m| m.get_mut("omega"))
                        .and_then(|w| w.get_mut(key)),
                };
                if let Some(t) = target {
                    let d = *pick(rng, &[0u64, 1, 2, 3, 5, 1 << 32, u64::MAX]);
                    *t = Value::from(d);
                }
            }
        }
    }
    serde_json::to_string_pretty(&v).unwrap_or_default()
}

/// What `dad eval` and `dad predict` do with the model file at `model` on `data`.
fn model_case(model: &Path, data: &Path, pred: Option<PathBuf>) -> Result<Outcome, String> {
    let text = std::fs::read_to_string(model).map_err(|e| e.to_string())?;
    let label = model.display().to_string();
    if let Err(e) = ModelFile::parse(&label, &text) {
        one_line(&e.to_string(), &format!("{label}:"))?;
    } else if ModelFile::parse(&label, &text)
        .and_then(|m| m.build())
        .is_err()
    {
        return Err("a model that parses does not build".into());
    }
    let data_args = DataArgs {
        data: data.to_path_buf(),
        state_columns: None,
        control_columns: None,
    };
    let checked = |r: Result<String, dad::Error>| -> Result<Outcome, String> {
        match r {
            Ok(_) => Ok(Outcome::Accepted),
            Err(e) if e.is_input() => {
                one_line(&e.to_string(), "")?;
                Ok(Outcome::Rejected)
            }
            Err(e) => Err(format!("a failure while running (exit 1): {e}")),
        }
    };
    let evaluated = checked(eval::run(EvalArgs {
        model: model.to_path_buf(),
        data: data_args.clone(),
        split: None,
        out: None,
        force: false,
    }))?;
    // `dad predict` is eval's loading, then roll-outs; its file write only now and then.
    let predicted = match pred {
        Some(out) => checked(predict::run(PredictArgs {
            model: model.to_path_buf(),
            data: data_args.clone(),
            split: None,
            out: Some(out),
        }))?,
        None => match eval::load(model, &data_args, None) {
            Ok((_, m, file, projection)) => {
                let project = |x: &mut [f64]| projection.apply(x);
                for l in &file.trajectories {
                    let tr = &l.trajectory;
                    let _ =
                        dad::dad::rollout(m.as_ref(), &tr.states[0], &tr.controls, Some(&project));
                }
                Outcome::Accepted
            }
            Err(e) => checked(Err(e))?,
        },
    };
    if evaluated != predicted {
        return Err(format!("eval {evaluated:?} but predict {predicted:?}"));
    }
    Ok(evaluated)
}

/// Ridge and RFF models fitted on `data` (in process, as `dad fit` does), as JSON.
fn base_models(data: &Path) -> Vec<String> {
    let file = TrajectoryFile::read(data, &Columns::default()).unwrap();
    [None, Some("rff")]
        .into_iter()
        .map(|learner| {
            let sets = [
                "dad.iterations=2".to_string(),
                "learner.rff.features=12".to_string(),
            ];
            let sets = if learner.is_some() {
                &sets[..]
            } else {
                &sets[..1]
            };
            let (cfg, resolved) = FitConfig::load(learner, sets).unwrap();
            let o = fit(&file, &cfg, CSV_LABEL).unwrap();
            saved(o.dad.model.as_ref(), &file, &resolved).unwrap()
        })
        .collect()
}

#[test]
fn thousands_of_mutated_model_files_never_panic_through_eval_and_predict() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data.csv");
    std::fs::write(&data, base_csv(2, 1, 5, 8, true, false)).unwrap();
    let bases = base_models(&data);
    let model = dir.path().join(MODEL_LABEL);
    for b in &bases {
        std::fs::write(&model, b).unwrap();
        assert_eq!(model_case(&model, &data, None), Ok(Outcome::Accepted));
    }
    let bad = bad_values();
    let cases = env("DAD_FUZZ_CASES", CASES as u64) as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(env("DAD_FUZZ_SEED", 13));
    let (mut accepted, mut rejected) = (0, 0);
    let mut failures = Vec::new();
    for case in 0..cases {
        let mut text = bases[case % bases.len()].clone();
        for _ in 0..rng.random_range(1..=2) {
            text = mutate_model(&mut rng, &text, &bad);
        }
        std::fs::write(&model, &text).unwrap();
        let pred = (case % 50 == 0).then(|| dir.path().join("pred.csv"));
        match no_panic(|| model_case(&model, &data, pred)) {
            Ok(Outcome::Accepted) => accepted += 1,
            Ok(Outcome::Rejected) => rejected += 1,
            Err(why) => failures.push(format!("case {case}: {why}\n{text}")),
        }
    }
    if std::env::var_os("DAD_FUZZ_SHOW").is_some() {
        for f in &failures {
            eprintln!("FAIL {}", f.lines().next().unwrap_or(""));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {cases} cases failed; the first:\n{}",
        failures.len(),
        failures[0]
    );
    assert!(
        rejected > cases / 3 && accepted > cases / 20,
        "{accepted} accepted, {rejected} rejected"
    );
}

/// Runs the binary; exit 0, or 2 with one line on stderr.
fn exits_0_or_2(args: &[&str], what: &str) -> i32 {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_dad"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    match o.status.code() {
        Some(0) => {}
        Some(2) => {
            assert_eq!(err.trim_end().lines().count(), 1, "{what}: {err}");
            assert!(err.starts_with("error: "), "{what}: {err}");
        }
        other => panic!("{what}: exit {other:?}: {err}"),
    }
    o.status.code().unwrap_or(-1)
}

#[test]
fn mutated_csvs_and_models_through_the_binary_exit_0_or_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let data = path("data.csv");
    let base = base_csv(2, 1, 5, 8, false, false);
    std::fs::write(&data, &base).unwrap();
    let models = base_models(Path::new(&data));
    let good = path("good.model.json");
    std::fs::write(&good, &models[0]).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let mut codes = Vec::new();
    for case in 0..8 {
        let bad = path(&format!("case{case}.csv"));
        std::fs::write(&bad, mutate_csv(&mut rng, &base)).unwrap();
        let out = path(&format!("fit{case}"));
        let fit = [
            "fit",
            "--quiet",
            "--set",
            "dad.iterations=1",
            "--data",
            &bad,
            "--out",
            &out,
        ];
        codes.push(exits_0_or_2(&fit, &format!("fit of csv case {case}")));
        let eval = ["eval", "--model", &good, "--data", &bad];
        codes.push(exits_0_or_2(&eval, &format!("eval of csv case {case}")));
    }
    let bad_values = bad_values();
    for case in 0..8 {
        let model = path(&format!("case{case}.model.json"));
        std::fs::write(
            &model,
            mutate_model(&mut rng, &models[case % 2], &bad_values),
        )
        .unwrap();
        let pred = path(&format!("pred{case}.csv"));
        let eval = ["eval", "--model", &model, "--data", &data];
        codes.push(exits_0_or_2(&eval, &format!("eval of model case {case}")));
        let predict = [
            "predict", "--model", &model, "--data", &data, "--out", &pred,
        ];
        let code = exits_0_or_2(&predict, &format!("predict of model case {case}"));
        // Nothing is written on bad input.
        assert_eq!(code == 0, Path::new(&pred).exists(), "predict case {case}");
        codes.push(code);
    }
    assert!(codes.contains(&2), "no case was rejected: {codes:?}");
}

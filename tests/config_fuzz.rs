//! Bad input never crashes: a seeded mutator over the shipped configs (truncations, wrong
//! types, huge, tiny and non-finite numbers, unknown keys and kinds, arrays of the wrong
//! length, deleted, repeated and garbled lines, bad `--set` overrides) feeds the config
//! parser and validator thousands of times. Every case must return, without a panic, either
//! a spec whose resolved TOML validates again to the same hash, or a one-line error that
//! starts with where it is (`file:line:col` or `--set ...`) and names the key. A few cases
//! also go through the binary (`dad validate`): exit 2 and one line on stderr.

use std::panic::{catch_unwind, AssertUnwindSafe};

use dad::config::{load_str, validate::validate, ConfigError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Cases per run (bounded so the test takes seconds); `DAD_FUZZ_CASES` and `DAD_FUZZ_SEED`
/// run a longer or different search by hand.
const CASES: usize = 6000;
const LABEL: &str = "fuzz.toml";

/// Values of the wrong type, out of range, huge, tiny, non-finite or malformed.
const BAD_VALUES: &[&str] = &[
    "\"text\"",
    "\"\"",
    "true",
    "[]",
    "[[]]",
    "{}",
    "{ x = 1 }",
    "0",
    "-1",
    "1",
    "3.5",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "1000001",
    "[nan]",
    "[inf, 1.0]",
    "[1.0, 2.0]",
    "[1e308, 1e308, 1e308, 1e308]",
    "[-1.0, 0.0, 0.0, 0.0]",
    "[\"a\", 1]",
    "1979-05-27T07:32:00Z",
    "\"dagger\"",
    "[\"dagger\", \"dagger\"]",
    "[\"dagger+dad\", \"unknown\"]",
    "\"holdout\"",
    "{ shape = \"smoothstep\", swing_steps = 0 }",
    "{ shape = \"wave\" }",
    "=",
    "",
];

/// A `key = value` line: its index, dotted key, and the value text.
struct Kv {
    line: usize,
    key: String,
    value: String,
}

fn key_values(lines: &[String]) -> Vec<Kv> {
    let mut table = String::new();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            table = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
        } else if let Some((k, v)) = t.split_once('=') {
            if !t.starts_with('#') {
                let k = k.trim();
                let key = if table.is_empty() {
                    k.to_string()
                } else {
                    format!("{table}.{k}")
                };
                let v = v.split(" #").next().unwrap_or("").trim().to_string();
                out.push(Kv {
                    line: i,
                    key,
                    value: v,
                });
            }
        }
    }
    out
}

fn pick<'a, T>(rng: &mut ChaCha8Rng, v: &'a [T]) -> Option<&'a T> {
    (!v.is_empty()).then(|| &v[rng.random_range(0..v.len())])
}

/// One random mutation of `lines` (and maybe of the overrides).
fn mutate(rng: &mut ChaCha8Rng, lines: &mut Vec<String>, sets: &mut Vec<String>) {
    let kvs = key_values(lines);
    match rng.random_range(0..11) {
        // A value replaced by a bad one.
        0..=2 => {
            if let Some(kv) = pick(rng, &kvs) {
                let bad = pick(rng, BAD_VALUES).copied().unwrap_or("0");
                let k = kv.key.rsplit('.').next().unwrap_or("");
                lines[kv.line] = format!("{k} = {bad}");
            }
        }
        // An unknown key in some table.
        3 => {
            let at = rng.random_range(0..=lines.len());
            lines.insert(at, "zz_unknown = 1".into());
        }
        // An unknown component kind or section.
        4 => {
            let headers: Vec<usize> = (0..lines.len())
                .filter(|&i| lines[i].trim_start().starts_with('['))
                .collect();
            if let Some(&i) = pick(rng, &headers) {
                let h = lines[i]
                    .trim()
                    .trim_matches(|c| c == '[' || c == ']')
                    .to_string();
                let parent = h.split('.').next().unwrap_or("x");
                lines[i] = match rng.random_range(0..3) {
                    0 => format!("[{parent}.bogus]"),
                    1 => "[bogus_section]".into(),
                    _ => format!("[{parent}]"),
                };
            }
        }
        // An array one entry short or long (mismatched dimensions).
        5 => {
            let arrays: Vec<&Kv> = kvs.iter().filter(|kv| kv.value.starts_with('[')).collect();
            if let Some(kv) = pick(rng, &arrays) {
                let inner = kv.value.trim_start_matches('[').trim_end_matches(']');
                let mut items: Vec<&str> = inner.split(',').map(str::trim).collect();
                if rng.random_bool(0.5) || items.len() < 2 {
                    let first = items.first().copied().unwrap_or("1.0");
                    items.push(first);
                } else {
                    items.pop();
                }
                let k = kv.key.rsplit('.').next().unwrap_or("");
                lines[kv.line] = format!("{k} = [{}]", items.join(", "));
            }
        }
        // A line deleted or repeated (a repeated key or table is a TOML error).
        6 => {
            if !lines.is_empty() {
                let i = rng.random_range(0..lines.len());
                if rng.random_bool(0.5) {
                    lines.remove(i);
                } else {
                    let l = lines[i].clone();
                    lines.insert(i, l);
                }
            }
        }
        // Garbled characters.
        7 => {
            const NOISE: &[char] = &[
                '[', ']', '{', '}', '=', ',', '.', '"', '\'', '#', '\n', '\\', '1', 'e', '-', ' ',
                'é',
            ];
            if let Some(i) = (!lines.is_empty()).then(|| rng.random_range(0..lines.len())) {
                let mut chars: Vec<char> = lines[i].chars().collect();
                let at = rng.random_range(0..=chars.len());
                chars.insert(at, *pick(rng, NOISE).unwrap_or(&'x'));
                lines[i] = chars.into_iter().collect();
            }
        }
        // Two values swapped (types that do not match their keys).
        8 => {
            if let (Some(a), Some(b)) = (pick(rng, &kvs), pick(rng, &kvs)) {
                let ka = a.key.rsplit('.').next().unwrap_or("");
                let kb = b.key.rsplit('.').next().unwrap_or("");
                let (la, lb) = (format!("{ka} = {}", b.value), format!("{kb} = {}", a.value));
                lines[a.line] = la;
                lines[b.line] = lb;
            }
        }
        // A bad override.
        9 => {
            let key = match rng.random_range(0..4) {
                0 => "experiment.trials.deeper".to_string(),
                1 => "no_such.section".to_string(),
                _ => pick(rng, &kvs).map(|kv| kv.key.clone()).unwrap_or_default(),
            };
            let value = pick(rng, BAD_VALUES).copied().unwrap_or("0");
            sets.push(match rng.random_range(0..6) {
                0 => key,
                1 => format!("={value}"),
                2 => format!("{key}..x={value}"),
                _ => format!("{key}={value}"),
            });
        }
        // A truncated file.
        _ => {
            let text = lines.join("\n");
            let cut = rng.random_range(0..=text.len());
            let cut = (0..=cut)
                .rev()
                .find(|&c| text.is_char_boundary(c))
                .unwrap_or(0);
            *lines = text[..cut].lines().map(String::from).collect();
        }
    }
}

/// Checks one case; returns a description of what is wrong, if anything.
fn check(text: &str, sets: &[String]) -> Result<(), String> {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        load_str(LABEL, text, sets).and_then(|(cfg, src)| validate(cfg, &src))
    }))
    .map_err(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        format!("panicked: {msg}")
    })?;
    match outcome {
        Ok(spec) => {
            // The resolved config is itself a valid config of the same experiment.
            let again = load_str("resolved.toml", &spec.resolved_toml, &[])
                .and_then(|(c, s)| validate(c, &s))
                .map_err(|e| format!("resolved config does not validate: {e}"))?;
            if again.hash != spec.hash {
                return Err("resolved config validates to another hash".into());
            }
            Ok(())
        }
        Err(e) => {
            let msg = e.to_string();
            if msg.contains('\n') || msg.contains('\r') {
                return Err(format!("message is not one line: {msg:?}"));
            }
            if msg.chars().count() > 500 {
                return Err(format!("message longer than 500 characters: {msg}"));
            }
            if !(msg.starts_with(LABEL) || msg.starts_with("--set ")) {
                return Err(format!("message does not say where: {msg}"));
            }
            if let ConfigError::Invalid { key, .. } = &e {
                let named = !key.is_empty() && key != "." || msg.contains('`');
                if !named {
                    return Err(format!("message names no key: {msg}"));
                }
            }
            Ok(())
        }
    }
}

fn corpus() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir("configs")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            (
                p.display().to_string(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    assert!(v.len() >= 2, "no shipped configs found");
    v
}

#[test]
fn thousands_of_mutated_configs_never_panic_and_fail_on_one_located_line() {
    let configs = corpus();
    let env = |k: &str, d: u64| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let cases = env("DAD_FUZZ_CASES", CASES as u64) as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(env("DAD_FUZZ_SEED", 5));
    let (mut accepted, mut rejected) = (0, 0);
    let mut failures = Vec::new();
    for case in 0..cases {
        let (name, text) = &configs[case % configs.len()];
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let mut sets = Vec::new();
        for _ in 0..rng.random_range(1..=3) {
            mutate(&mut rng, &mut lines, &mut sets);
        }
        let text = lines.join("\n") + "\n";
        match check(&text, &sets) {
            Ok(()) => {}
            Err(why) => failures.push(format!(
                "case {case} ({name}, --set {sets:?}): {why}\n{text}"
            )),
        }
        match load_str(LABEL, &text, &sets).and_then(|(c, s)| validate(c, &s)) {
            Ok(_) => accepted += 1,
            Err(e) => {
                rejected += 1;
                // DAD_FUZZ_SHOW=1 prints every message, to read what users would see.
                if std::env::var_os("DAD_FUZZ_SHOW").is_some() {
                    eprintln!("{e}");
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {cases} cases failed; the first:\n{}",
        failures.len(),
        failures[0]
    );
    // The mutator must mostly produce bad input, and not only bad input.
    assert!(
        rejected > cases / 2 && accepted > 0,
        "{accepted} accepted, {rejected} rejected"
    );
}

#[test]
fn mutated_configs_through_the_binary_exit_0_or_2_with_one_line() {
    let configs = corpus();
    let dir = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut exit_2 = 0;
    for case in 0..12 {
        let (_, text) = &configs[case % configs.len()];
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let mut sets = Vec::new();
        mutate(&mut rng, &mut lines, &mut sets);
        let path = dir.path().join(format!("case{case}.toml"));
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_dad"));
        cmd.arg("validate").arg(&path);
        for s in &sets {
            cmd.arg("--set").arg(s);
        }
        let out = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        match out.status.code() {
            Some(0) => assert!(err.is_empty(), "case {case}: {err}"),
            Some(2) => {
                exit_2 += 1;
                assert_eq!(err.trim_end().lines().count(), 1, "case {case}: {err}");
                assert!(err.starts_with("error: "), "case {case}: {err}");
            }
            other => panic!("case {case}: exit {other:?}: {err}"),
        }
    }
    assert!(
        exit_2 >= 6,
        "only {exit_2} of 12 mutated configs were rejected"
    );
}

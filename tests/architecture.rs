//! The layer rules of ARCHITECTURE.md, checked on the source: every `crate::` path in
//! `src/` (outside `#[cfg(test)]` modules, `tests.rs` files and comments) is an arrow from its file to the file
//! that defines the module it names. Then:
//!
//! - the arrows form no cycle (file by file);
//! - clap and the `cli` module appear only in the binary (`src/main.rs`, `src/cli/`);
//! - every top-level module is in [`LAYERS`], and imports only its own layer or lower ones;
//! - the components (`system`, `learn`, `control`, `task`) import no `config` or `registry`;
//! - no function, closure, type alias or static of `src/` has a `Result` whose error type
//!   is `String` (errors are `thiserror` types, ARCHITECTURE.md "Errors").

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each top-level module of the library and its layer; a module may import only modules of
/// its own layer or a lower one (no cycle either way). ARCHITECTURE.md draws this table.
const LAYERS: &[(&str, &[&str])] = &[
    (
        "foundation",
        &[
            "check",
            "kind",
            "rng",
            "profile",
            "pool",
            "interrupt",
            "lock",
            "stats",
            "planar",
            "data",
            "table",
            "trajio",
        ],
    ),
    ("numerics", &["simd"]),
    // Plants, learners and DaD know nothing of each other's layer above: a check that needs
    // a plant and a controller (the expert, the true dynamics as a model) is a controller's.
    ("models", &["system", "task", "learn", "dad"]),
    ("controllers", &["control"]),
    ("schema", &["registry", "config"]),
    (
        "engine",
        &[
            "rollout", "trial", "dagger", "verdict", "runner", "output", "store", "sweep",
        ],
    ),
    (
        "commands",
        &[
            "error",
            "experiment",
            "model_file",
            "commands",
            "diagnose",
            "report",
            "plot",
            "demo",
        ],
    ),
];

/// The components: they know nothing of the TOML schema or the registry above them.
const COMPONENTS: &[&str] = &["system", "learn", "control", "task"];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The code of a file without comments and without its `#[cfg(test)] mod` (tests sit at
/// the bottom of each file; a `#[cfg(test)]` on anything else, such as the toy system's
/// registry line, does not end the code).
fn code(text: &str) -> String {
    let mut end = text.len();
    let mut at = 0;
    while let Some(i) = text[at..].find("#[cfg(test)]") {
        let start = at + i;
        let rest = text[start + "#[cfg(test)]".len()..].trim_start();
        if rest.starts_with("mod ") {
            end = start;
            break;
        }
        at = start + 1;
    }
    without_comments(&text[..end])
}

/// `text` with every `//` comment cut from its line.
fn without_comments(text: &str) -> String {
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every `crate::a::b…` path in `code` as its segments; `crate::{x, y::z}` gives two.
fn crate_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let mut at = 0;
    while let Some(i) = code[at..].find("crate::") {
        let start = at + i;
        at = start + "crate::".len();
        let before = start.checked_sub(1).map(|j| bytes[j]);
        if before.is_some_and(|b| b == b'$' || b.is_ascii_alphanumeric() || b == b'_') {
            continue; // `$crate::` in a macro, or a longer identifier
        }
        let mut prefix = Vec::new();
        let mut rest = &code[at..];
        loop {
            let ident: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if ident.is_empty() {
                break;
            }
            rest = &rest[ident.len()..];
            prefix.push(ident);
            match rest.strip_prefix("::") {
                Some(r) => rest = r,
                None => break,
            }
        }
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for item in group[..end].split(',') {
                let segs: Vec<String> = item
                    .trim()
                    .split("::")
                    .map(|s| s.trim().to_string())
                    .filter(|s| {
                        !s.is_empty()
                            && s != "self"
                            && s.chars().all(|c| c.is_alphanumeric() || c == '_')
                    })
                    .collect();
                let mut p = prefix.clone();
                p.extend(segs);
                out.push(p);
            }
        } else {
            out.push(prefix);
        }
    }
    out
}

/// The file defining the longest module prefix of `segs`.
fn module_file(src: &Path, segs: &[String]) -> Option<PathBuf> {
    (1..=segs.len()).rev().find_map(|k| {
        let base = segs[..k].iter().fold(src.to_path_buf(), |p, s| p.join(s));
        let file = base.with_extension("rs");
        let modrs = base.join("mod.rs");
        if file.is_file() {
            Some(file)
        } else if modrs.is_file() {
            Some(modrs)
        } else {
            None
        }
    })
}

fn top(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap();
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_string_lossy();
    first.trim_end_matches(".rs").to_string()
}

struct Graph {
    src: PathBuf,
    files: Vec<PathBuf>,
    arrows: BTreeMap<PathBuf, BTreeSet<PathBuf>>,
}

fn is_binary(src: &Path, f: &Path) -> bool {
    f == src.join("main.rs") || f.starts_with(src.join("cli"))
}

fn graph() -> Graph {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut arrows = BTreeMap::new();
    for f in &files {
        // `tests.rs` files are `#[cfg(test)] mod tests;` of their folder's module.
        if is_binary(&src, f) || f.file_name().is_some_and(|n| n == "tests.rs") {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        let to: BTreeSet<PathBuf> = crate_paths(&code(&text))
            .iter()
            .filter_map(|p| module_file(&src, p))
            .filter(|g| g != f)
            .collect();
        arrows.insert(f.clone(), to);
    }
    Graph { src, files, arrows }
}

fn rel(g: &Graph, f: &Path) -> String {
    f.strip_prefix(&g.src).unwrap().display().to_string()
}

#[test]
fn library_files_import_each_other_without_a_cycle() {
    let g = graph();
    // Depth-first search; a grey node met again closes a cycle.
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        White,
        Grey,
        Black,
    }
    let mut mark: BTreeMap<&PathBuf, Mark> = g.arrows.keys().map(|f| (f, Mark::White)).collect();
    let mut cycles = Vec::new();
    fn visit<'a>(
        g: &'a Graph,
        f: &'a PathBuf,
        mark: &mut BTreeMap<&'a PathBuf, Mark>,
        path: &mut Vec<&'a PathBuf>,
        cycles: &mut Vec<String>,
    ) {
        mark.insert(f, Mark::Grey);
        path.push(f);
        for t in &g.arrows[f] {
            match mark.get(t).copied().unwrap_or(Mark::Black) {
                Mark::White => visit(g, t, mark, path, cycles),
                Mark::Grey => {
                    let i = path.iter().position(|p| *p == t).unwrap();
                    let names: Vec<String> = path[i..].iter().map(|p| rel(g, p)).collect();
                    cycles.push(format!("{} -> {}", names.join(" -> "), rel(g, t)));
                }
                Mark::Black => {}
            }
        }
        path.pop();
        mark.insert(f, Mark::Black);
    }
    for f in g.arrows.keys() {
        if mark[f] == Mark::White {
            visit(&g, f, &mut mark, &mut Vec::new(), &mut cycles);
        }
    }
    let n: usize = g.arrows.values().map(BTreeSet::len).sum();
    eprintln!("{n} arrows among {} library files", g.arrows.len());
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
}

#[test]
fn clap_and_cli_appear_only_in_the_binary() {
    let g = graph();
    let mut bad = Vec::new();
    for f in g.files.iter().filter(|f| !is_binary(&g.src, f)) {
        let c = code(&std::fs::read_to_string(f).unwrap());
        if c.contains("clap") || c.contains("crate::cli") || c.contains("anyhow") {
            bad.push(rel(&g, f));
        }
    }
    assert!(
        bad.is_empty(),
        "clap, anyhow or cli below the binary: {bad:?}"
    );
}

#[test]
fn every_module_imports_only_its_own_layer_or_lower_ones() {
    let g = graph();
    let layer_of = |m: &str| LAYERS.iter().position(|(_, ms)| ms.contains(&m));
    let mut bad = Vec::new();
    for (f, to) in &g.arrows {
        let from = top(&g.src, f);
        if from == "lib" {
            continue;
        }
        let Some(lf) = layer_of(&from) else {
            bad.push(format!(
                "{from}: in no layer of LAYERS (and ARCHITECTURE.md)"
            ));
            continue;
        };
        for t in to {
            let m = top(&g.src, t);
            match layer_of(&m) {
                Some(lt) if lt <= lf => {}
                _ => bad.push(format!(
                    "{} ({}) imports {} ({})",
                    rel(&g, f),
                    LAYERS[lf].0,
                    rel(&g, t),
                    layer_of(&m).map_or("no layer", |l| LAYERS[l].0)
                )),
            }
        }
    }
    bad.sort();
    bad.dedup();
    assert!(bad.is_empty(), "arrows up the layers:\n{}", bad.join("\n"));
}

#[test]
fn components_import_neither_config_nor_registry() {
    let g = graph();
    let mut bad = Vec::new();
    for (f, to) in &g.arrows {
        if !COMPONENTS.contains(&top(&g.src, f).as_str()) {
            continue;
        }
        for t in to {
            if ["config", "registry"].contains(&top(&g.src, t).as_str()) {
                bad.push(format!("{} imports {}", rel(&g, f), rel(&g, t)));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "components importing the schema:\n{}",
        bad.join("\n")
    );
}

#[test]
fn crate_paths_are_read_from_use_groups_and_inline_paths() {
    let c = "use crate::a::{b, c::D};\nlet x = crate::e::f(1); $crate::g::h; mycrate::i;";
    let got = crate_paths(c);
    assert_eq!(
        got,
        vec![
            vec!["a".to_string(), "b".into()],
            vec!["a".into(), "c".into(), "D".into()],
            vec!["e".into(), "f".into()],
        ]
    );
}

/// The error type `E` of each `Result<T, E>` on `line` whose `<…>` closes on that line,
/// trimmed (`io::Result<T>` and other one-argument `Result`s give none).
fn result_error_types(line: &str) -> Vec<&str> {
    let bytes = line.as_bytes();
    let mut out = Vec::new();
    let mut at = 0;
    while let Some(i) = line[at..].find("Result<") {
        let open = at + i + "Result".len();
        at = open + 1;
        let (mut depth, mut comma) = (0usize, None);
        for (j, &b) in bytes.iter().enumerate().skip(open) {
            match b {
                b'<' | b'(' | b'[' => depth += 1,
                b'>' if j > 0 && bytes[j - 1] == b'-' => {} // `->` inside the type
                b'>' | b')' | b']' => {
                    depth -= 1;
                    if depth == 0 {
                        if let Some(c) = comma {
                            out.push(line[c + 1..j].trim());
                        }
                        break;
                    }
                }
                b',' if depth == 1 => comma = Some(j),
                _ => {}
            }
        }
    }
    out
}

/// The lines of `code` (as [`code`] gives it) that declare a function, closure, type alias
/// or static with a `Result<…, String>`, as `line: text` (1-based).
fn string_results(code: &str) -> Vec<String> {
    code.lines()
        .enumerate()
        .filter(|(_, l)| {
            ["fn ", "->", "type ", "static "]
                .iter()
                .any(|k| l.contains(k))
        })
        .filter(|(_, l)| {
            result_error_types(l)
                .iter()
                .any(|e| *e == "String" || *e == "std::string::String")
        })
        .map(|(i, l)| format!("{}: {}", i + 1, l.trim()))
        .collect()
}

#[test]
fn no_function_returns_a_string_error() {
    let g = graph();
    let mut bad = Vec::new();
    for f in &g.files {
        if f.file_name().is_some_and(|n| n == "tests.rs") {
            continue; // a `#[cfg(test)] mod tests;` file
        }
        let c = code(&std::fs::read_to_string(f).unwrap());
        bad.extend(
            string_results(&c)
                .into_iter()
                .map(|l| format!("{}:{l}", rel(&g, f))),
        );
    }
    assert!(
        bad.is_empty(),
        "Result<_, String> outside tests (use a thiserror type):\n{}",
        bad.join("\n")
    );
}

#[test]
fn string_errors_are_found_in_signatures_closures_and_statics_only() {
    let sample = "fn a() -> Result<u8, String> {\n\
        ) -> Result<(String, Vec<u8>), String> {\n\
        static S: OnceLock<Result<(), String>> = OnceLock::new();\n\
        fn ok() -> Result<HashMap<u8, String>, MyError> {\n\
        \x20   field: Result<u8, String>,\n\
        let f = |x: &str| -> Result<(), std::string::String> {\n\
        fn g(h: Box<dyn Fn() -> u8>) -> Result<Vec<u8>, String> {\n\
        fn io() -> std::io::Result<String> {\n\
        // fn commented() -> Result<(), String>\n\
        type R = Result<u8, String>;\n\
        #[cfg(test)]\n\
        fn test_only_but_not_in_the_test_module() -> Result<(), String> {}\n\
        #[cfg(test)]\n\
        mod tests {\n\
        fn in_tests() -> Result<(), String> {}\n";
    let lines: Vec<String> = string_results(&code(sample))
        .iter()
        .map(|l| l.split(':').next().unwrap_or("").to_string())
        .collect();
    assert_eq!(lines, ["1", "2", "3", "6", "7", "10", "12"]);
    assert_eq!(
        result_error_types("fn f() -> Result<Vec<(u8, String)>, io::Error>"),
        ["io::Error"]
    );
}

/// The longest a file of `src/` may be (small files, one component each: ARCHITECTURE.md).
const MAX_LINES: usize = 600;

#[test]
fn no_file_of_src_is_longer_than_600_lines() {
    let g = graph();
    let long: Vec<String> = g
        .files
        .iter()
        .filter_map(|f| {
            let n = std::fs::read_to_string(f).unwrap().lines().count();
            (n > MAX_LINES).then(|| format!("{}: {n} lines", rel(&g, f)))
        })
        .collect();
    assert!(
        !g.files.is_empty() && long.is_empty(),
        "files over {MAX_LINES} lines:\n{}",
        long.join("\n")
    );
}

/// ARCHITECTURE.md's checklist: a system is one new file and one registry line. The toy
/// system (`src/system/toy.rs`, tests only) is named by exactly one line of code outside its
/// own file, tests included: its line in the systems' block of `src/system/mod.rs`, which
/// also declares its module.
#[test]
fn the_toy_system_is_one_file_and_one_registry_line() {
    let g = graph();
    let toy = g.src.join("system").join("toy.rs");
    assert!(g.files.contains(&toy), "src/system/toy.rs is missing");
    let mut naming = Vec::new();
    for f in g.files.iter().filter(|f| **f != toy) {
        let text = without_comments(&std::fs::read_to_string(f).unwrap());
        for line in text.lines() {
            let words = line.split(|c: char| !(c.is_alphanumeric() || c == '_'));
            if words.into_iter().any(|w| w == "toy" || w == "Toy") {
                naming.push(format!("{}: {}", rel(&g, f), line.trim()));
            }
        }
    }
    assert_eq!(
        naming,
        [r#"system/mod.rs: Toy(toy::Toy) = "toy", "a toy linear system (tests only)";"#],
        "the lines of src/ that name the toy system, outside its file"
    );
}

//! The docs stay true: README.md is a short guide (at most 250 lines, no commit hashes,
//! issue numbers or dated sittings); docs/configuration.md is what `dad list --markdown`
//! prints; every `dad …` command line in a code block of README.md and docs/ parses with the
//! real command line (and the quick ones, `dad list` and `dad validate`, run and exit 0);
//! every repository path those pages name exists; every config key they name is a key of
//! the configuration reference; and no file of the repository names a path outside it.

#[allow(dead_code)]
#[path = "../src/cli/mod.rs"]
mod cli;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use clap::{CommandFactory, Parser};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// README.md and every page of docs/, with their text.
fn pages() -> Vec<(PathBuf, String)> {
    let mut out = vec![PathBuf::from("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .map(|p| p.strip_prefix(root()).unwrap().to_path_buf())
        .collect();
    docs.sort();
    out.extend(docs);
    out.into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(root().join(&p)).unwrap();
            (p, text)
        })
        .collect()
}

/// The fenced code blocks of a Markdown text that hold commands, each as its lines: blocks
/// marked `sh`, `bash`, `shell`, `console` or nothing (a `text` block is output or a
/// synopsis, a `toml` or `python` block is not the command line).
fn code_blocks(text: &str) -> Vec<Vec<&str>> {
    let mut blocks = Vec::new();
    let mut current: Option<(bool, Vec<&str>)> = None;
    for line in text.lines() {
        if let Some(fence) = line.trim_start().strip_prefix("```") {
            match current.take() {
                Some((true, b)) => blocks.push(b),
                Some((false, _)) => {}
                None => {
                    let shell = ["", "sh", "bash", "shell", "console"].contains(&fence.trim());
                    current = Some((shell, Vec::new()));
                }
            }
        } else if let Some((_, b)) = current.as_mut() {
            b.push(line);
        }
    }
    blocks
}

/// The `dad …` command lines of a code block: where some line starts with `$ `, those
/// lines only (the rest is output); else every line that starts with `dad `.
fn commands<'a>(block: &[&'a str]) -> Vec<&'a str> {
    let prompted = block.iter().any(|l| l.trim_start().starts_with("$ "));
    block
        .iter()
        .map(|l| l.trim_start())
        .filter_map(|l| {
            if prompted {
                l.strip_prefix("$ ")
            } else {
                Some(l)
            }
        })
        .filter(|l| l.starts_with("dad "))
        .collect()
}

/// A shell line's words up to a comment, pipe, redirection or `&&`, quotes removed.
fn words(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut quote: Option<char> = None;
    for c in line.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => word.push(c),
            (None, '\'' | '"') => {
                quote = Some(c);
                in_word = true;
            }
            (None, c) if c.is_whitespace() => {
                if in_word {
                    out.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            (None, '#' | '|' | '>' | '&') if !in_word => break,
            (None, c) => {
                word.push(c);
                in_word = true;
            }
        }
    }
    if in_word {
        out.push(word);
    }
    out
}

/// Every (page, command line) of the docs.
fn all_commands() -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    for (page, text) in pages() {
        for block in code_blocks(&text) {
            for c in commands(&block) {
                out.push((page.clone(), c.to_string()));
            }
        }
    }
    out
}

#[test]
fn the_readme_is_a_short_guide_without_hashes_issue_numbers_or_dated_sittings() {
    let text = std::fs::read_to_string(root().join("README.md")).unwrap();
    let lines = text.lines().count();
    assert!(lines <= 250, "README.md has {lines} lines (at most 250)");
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        // A commit hash: 7 to 40 hex digits with a letter and a digit, as a word.
        for w in line.split(|c: char| !c.is_ascii_alphanumeric()) {
            let hexy = (7..=40).contains(&w.len())
                && w.chars()
                    .all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase())
                && w.chars().any(|c| c.is_ascii_digit())
                && w.chars().any(|c| c.is_ascii_alphabetic());
            assert!(!hexy, "README.md:{n}: a commit hash? {w:?}");
        }
        let lower = line.to_lowercase();
        assert!(
            !lower.contains("issue #")
                && !lower.contains("issue 1")
                && !lower.contains("issue 2")
                && !lower.contains("issue 3"),
            "README.md:{n}: an issue number: {line}"
        );
        // A dated sitting: 2026-12-16 and the like.
        let b = line.as_bytes();
        let dated = (0..b.len().saturating_sub(9)).any(|k| {
            b[k..k + 4].iter().all(u8::is_ascii_digit)
                && b[k + 4] == b'-'
                && b[k + 5..k + 7].iter().all(u8::is_ascii_digit)
                && b[k + 7] == b'-'
                && b[k + 8..k + 10].iter().all(u8::is_ascii_digit)
        });
        assert!(!dated, "README.md:{n}: a dated sitting: {line}");
    }
}

#[test]
fn the_configuration_page_is_what_dad_list_markdown_prints() {
    let committed = std::fs::read_to_string(root().join("docs/configuration.md")).unwrap();
    let printed = dad::commands::configuration::markdown();
    assert!(
        committed == printed,
        "docs/configuration.md differs from `dad list --markdown`: regenerate it with \
         `target/release/dad list --markdown > docs/configuration.md`"
    );
}

#[test]
fn a_changed_default_changes_the_configuration_page() {
    // The page's defaults are the code's: the cartpole's pole mass as the code has it, and
    // a page made with another value would not be the committed one.
    let page = dad::commands::configuration::markdown();
    assert!(
        page.contains("| `pole_mass` | `0.1` |"),
        "the cartpole row moved"
    );
    let changed = page.replace("| `pole_mass` | `0.1` |", "| `pole_mass` | `0.2` |");
    let committed = std::fs::read_to_string(root().join("docs/configuration.md")).unwrap();
    assert_ne!(changed, committed);
}

#[test]
fn every_command_line_in_the_docs_parses_and_the_quick_ones_run() {
    let all = all_commands();
    assert!(all.len() >= 20, "only {} command lines found", all.len());
    let mut bad = Vec::new();
    for (page, line) in &all {
        let args = words(line);
        match cli::Cli::try_parse_from(&args) {
            Ok(parsed) => {
                let quick = matches!(
                    parsed.command,
                    cli::Command::List { .. } | cli::Command::Validate { .. }
                );
                let placeholder = args
                    .iter()
                    .any(|a| a.chars().any(|c| c.is_ascii_uppercase()) && !a.contains('.'));
                if quick && !placeholder {
                    let status = std::process::Command::new(env!("CARGO_BIN_EXE_dad"))
                        .args(&args[1..])
                        .current_dir(root())
                        .output()
                        .unwrap();
                    if !status.status.success() {
                        bad.push(format!(
                            "{}: `{line}` exits {:?}: {}",
                            page.display(),
                            status.status.code(),
                            String::from_utf8_lossy(&status.stderr).trim()
                        ));
                    }
                }
            }
            Err(e) => bad.push(format!(
                "{}: `{line}` does not parse: {}",
                page.display(),
                e.to_string().lines().next().unwrap_or_default()
            )),
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The repository paths a text names: words starting with a top folder of the repository.
fn named_paths(text: &str) -> BTreeSet<String> {
    const TOP: [&str; 9] = [
        "src/",
        "tests/",
        "scripts/",
        "configs/",
        "docs/",
        "python/",
        "benches/",
        "examples/",
        ".ci/",
    ];
    let mut out = BTreeSet::new();
    for raw in text.split(|c: char| c.is_whitespace() || "`'\"()[]<>,;:*".contains(c)) {
        let w = raw.trim_end_matches(['.', '…']);
        let starts = TOP.iter().any(|t| w.starts_with(t));
        // Placeholders (configs/NAME.toml, src/keys/system.NAME.md, OUT/…) and globs name no
        // one file: a run of three capitals that is not a file of the repository.
        let capitals = w
            .split(|c: char| !c.is_ascii_uppercase())
            .any(|run| run.len() >= 3);
        let placeholder = (capitals && !root().join(w).exists())
            || w.contains('*')
            || w.contains('{')
            || w.contains('<');
        if starts && !placeholder && w.len() > 4 {
            out.insert(w.trim_end_matches('/').to_string());
        }
    }
    out
}

#[test]
fn every_repository_path_the_docs_name_exists() {
    let mut missing = Vec::new();
    let mut texts = pages();
    for extra in [
        "CONTRIBUTING.md",
        "CHANGELOG.md",
        "ARCHITECTURE.md",
        "python/README.md",
    ] {
        texts.push((
            PathBuf::from(extra),
            std::fs::read_to_string(root().join(extra)).unwrap(),
        ));
    }
    // Paths git ignores (`.ci/venv`, results/) are made by commands, not committed.
    let ignored: Vec<String> = std::fs::read_to_string(root().join(".gitignore"))
        .unwrap_or_default()
        .lines()
        .filter_map(|l| l.strip_prefix('/'))
        .map(|l| l.trim_end_matches("/*").to_string())
        .collect();
    for (page, text) in texts {
        // Relative links of pages under docs/ and python/ name paths from their folder.
        for p in named_paths(&text) {
            let from_root = root().join(&p);
            let from_page = root().join(page.parent().unwrap_or(Path::new(""))).join(&p);
            let made = ignored
                .iter()
                .any(|i| p == *i || p.starts_with(&format!("{i}/")));
            if !from_root.exists() && !from_page.exists() && !made {
                missing.push(format!("{}: {p}", page.display()));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "named but missing:\n{}",
        missing.join("\n")
    );
}

/// Every `section.key` of the configuration reference, and every section.
fn known_keys() -> BTreeSet<String> {
    let page = dad::commands::configuration::markdown();
    let mut keys = BTreeSet::new();
    let mut section = String::new();
    for line in page.lines() {
        if let Some(s) = line
            .strip_prefix("## `[")
            .and_then(|s| s.strip_suffix("]`"))
        {
            section = s.to_string();
            keys.insert(section.clone());
        } else if let Some(rest) = line.strip_prefix("| `") {
            if let Some((key, _)) = rest.split_once('`') {
                keys.insert(format!("{section}.{key}"));
            }
        }
    }
    keys
}

/// The config keys a text names: `--set KEY=…` arguments in its command lines and inline
/// code spans of the form `section.key` outside code blocks.
fn named_keys(page: &Path, text: &str) -> Vec<(String, String)> {
    const SECTIONS: [&str; 8] = [
        "experiment.",
        "task.",
        "dad.",
        "fit.",
        "system.",
        "learner.",
        "controller.",
        "exploration.",
    ];
    let mut out = Vec::new();
    let who = page.display().to_string();
    for block in code_blocks(text) {
        for c in commands(&block) {
            let w = words(c);
            for pair in w.windows(2) {
                if pair[0] == "--set" || pair[0] == "--grid" {
                    let key = pair[1].split('=').next().unwrap_or_default();
                    if !key.chars().any(|c| c.is_ascii_uppercase()) {
                        out.push((who.clone(), key.to_string()));
                    }
                }
            }
        }
    }
    let mut in_block = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_block = !in_block;
            continue;
        }
        if in_block {
            continue;
        }
        for (i, span) in line.split('`').enumerate() {
            let key = span.split(['=', ' ']).next().unwrap_or_default();
            // File names (`fit.csv`) and the Python API (`dad.fit`) are not keys.
            let file = [
                ".csv", ".json", ".toml", ".rs", ".md", ".py", ".svg", ".txt",
            ]
            .iter()
            .any(|e| key.ends_with(e));
            let python = [
                "dad.fit",
                "dad.load",
                "dad.defaults",
                "dad.demo_data",
                "dad.gym",
            ]
            .iter()
            .any(|p| key == *p || key.starts_with(&format!("{p}.")));
            let looks = i % 2 == 1
                && !file
                && !python
                && SECTIONS.iter().any(|s| key.starts_with(s))
                && key
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c == '_' || c == '.')
                && !key.ends_with(".md")
                && !key.ends_with('.');
            if looks {
                out.push((who.clone(), key.to_string()));
            }
        }
    }
    out
}

#[test]
fn every_config_key_the_docs_name_is_a_key_of_the_reference() {
    let known = known_keys();
    assert!(known.contains("dad.power_filter") && known.contains("learner.rff.bandwidth"));
    let mut unknown = Vec::new();
    for (page, text) in pages() {
        for (who, key) in named_keys(&page, &text) {
            // A section named without its component (`system.`) or a component itself.
            if !known.contains(&key) && !known.iter().any(|k| k.starts_with(&format!("{key}."))) {
                unknown.push(format!("{who}: {key}"));
            }
        }
    }
    assert!(
        unknown.is_empty(),
        "not keys of docs/configuration.md:\n{}",
        unknown.join("\n")
    );
}

#[test]
fn no_file_of_the_repository_names_a_path_outside_it() {
    // Spelt in pieces so that this file does not name them either.
    let outside = [
        ["..", "/shared"].concat(),
        ["shared", "/design"].concat(),
        ["/work", "/"].concat(),
        ["REFERENCES", ".md"].concat(),
        ["HELICOPTER", ".md"].concat(),
        ["NUMERICS", ".md"].concat(),
    ];
    let mut hits = Vec::new();
    let mut stack = vec![root().to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let p = entry.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                let skip = ["target", ".git", "results", ".venv", "venv", "__pycache__"];
                if !skip.contains(&name.as_str()) && !name.ends_with(".egg-info") {
                    stack.push(p);
                }
                continue;
            }
            let Ok(text) = std::fs::read_to_string(&p) else {
                continue; // not text
            };
            for (i, line) in text.lines().enumerate() {
                if outside.iter().any(|o| line.contains(o.as_str())) {
                    hits.push(format!(
                        "{}:{}: {}",
                        p.strip_prefix(root()).unwrap().display(),
                        i + 1,
                        line.trim()
                    ));
                }
            }
        }
    }
    hits.sort();
    assert!(
        hits.is_empty(),
        "paths outside the repository:\n{}",
        hits.join("\n")
    );
}

#[test]
fn every_flag_of_every_command_is_in_the_cli_page() {
    let page = std::fs::read_to_string(root().join("docs/cli.md")).unwrap();
    let mut missing = Vec::new();
    for sub in cli::Cli::command().get_subcommands() {
        let name = sub.get_name();
        if !page.contains(&format!("dad {name}")) {
            missing.push(format!("dad {name}"));
        }
        for arg in sub.get_arguments() {
            if let Some(long) = arg.get_long() {
                if long != "help" && !page.contains(&format!("--{long}")) {
                    missing.push(format!("dad {name} --{long}"));
                }
            }
        }
    }
    assert!(missing.is_empty(), "not in docs/cli.md: {missing:?}");
}

#[test]
fn the_word_splitter_keeps_quoted_values_and_stops_at_comments() {
    assert_eq!(
        words("dad run CONFIG --set 'dad.preset=\"aligned\"'   # a comment"),
        ["dad", "run", "CONFIG", "--set", "dad.preset=\"aligned\""]
    );
    assert_eq!(
        words("dad list --markdown > docs/configuration.md"),
        ["dad", "list", "--markdown"]
    );
    assert!(cli::Cli::try_parse_from(words("dad run --no-such-flag")).is_err());
}

//! `dad list --markdown`: the configuration reference (docs/configuration.md), generated
//! from the code. Each section's table of keys — meaning and valid range — is the one its
//! parameter struct's documentation shows (the files of `src/keys/`, included by both and
//! named beside the struct by `kind::keys!`);
//! each default is the code's own, the struct's `Default` serialised as `dad validate`
//! prints it, or, for a key with no fixed default (the system's, the preset's), the table's
//! words. `tests/docs.rs` fails when the committed page differs from what this prints, and
//! its unit tests when a table and its struct disagree on a key or a default.

use std::fmt::Write as _;

use serde::Serialize;

use super::projection::FitSection;
use crate::config::{Experiment, TaskConfig};
use crate::dad::Dad;
use crate::kind::Keys;
use crate::system::cartpole::Nominal;

/// One row of a key table.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyRow {
    /// The key (without its backticks).
    pub name: String,
    /// The table's default cell.
    pub default: String,
    /// What it means.
    pub meaning: String,
    /// Its valid range.
    pub range: String,
}

/// The rows of a key table (the header and the rule line skipped).
pub fn rows(table: &str) -> Vec<KeyRow> {
    table
        .lines()
        .skip(2)
        .filter_map(|line| {
            let cells: Vec<&str> = line.trim().trim_matches('|').split(" | ").collect();
            let [name, default, meaning, range] = cells[..] else {
                return None;
            };
            Some(KeyRow {
                name: name.trim().trim_matches('`').to_string(),
                default: default.trim().to_string(),
                meaning: meaning.trim().to_string(),
                range: range.trim().to_string(),
            })
        })
        .collect()
}

/// The serialised defaults of a section: key → TOML value (the keys with a fixed default).
pub fn defaults_of<T: Serialize>(value: &T) -> toml::Table {
    match toml::Value::try_from(value) {
        Ok(toml::Value::Table(t)) => t,
        _ => toml::Table::new(),
    }
}

/// A TOML value as a config writes it.
fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::Table(t) => {
            let inner: Vec<String> = t
                .iter()
                .map(|(k, v)| format!("{k} = {}", show(v)))
                .collect();
            format!("{{ {} }}", inner.join(", "))
        }
        other => other.to_string(),
    }
}

/// Rustdoc links (`` [`Preset`] ``) as plain code in the page.
fn plain(text: &str) -> String {
    text.replace("[`", "`").replace("`]", "`")
}

/// One section of the page.
struct Section {
    /// `experiment`, `system.cartpole`, …
    name: String,
    /// What it is.
    about: String,
    /// The code's defaults.
    defaults: toml::Table,
    /// Its key table ([`Keys`]).
    keys: &'static str,
}

impl Section {
    fn of<T: Serialize + Keys + Default>(name: &str, about: &str) -> Self {
        Section {
            name: name.to_string(),
            about: about.to_string(),
            defaults: defaults_of(&T::default()),
            keys: T::KEYS,
        }
    }
}

/// Every section of the page, in its order.
fn sections() -> Vec<Section> {
    let mut out = vec![
        Section::of::<Experiment>(
            "experiment",
            "the experiment: trials, seeds, the DAgger loop's sizes, methods",
        ),
        Section::of::<TaskConfig>(
            "task",
            "the cost (Eq. 6) and its horizon; unset keys take the system's",
        ),
        Section::of::<Nominal>(
            "task.nominal",
            "the cartpole's nominal swing-up, the reference of its iLQR cost",
        ),
    ];
    for e in crate::registry::entries() {
        let table: toml::Table = toml::from_str(&e.defaults).unwrap_or_default();
        let defaults = table
            .get(e.kind)
            .and_then(|k| k.get(e.name))
            .and_then(|v| v.as_table())
            .cloned()
            .unwrap_or_default();
        out.push(Section {
            name: format!("{}.{}", e.kind, e.name),
            about: e.about.to_string(),
            defaults,
            keys: e.keys,
        });
    }
    out.push(Section::of::<Dad>(
        "dad",
        "Data as Demonstrator (Alg. 1); the preset fills every key left out",
    ));
    out.push(Section::of::<FitSection>(
        "fit",
        "`dad fit` and `dad.fit` only",
    ));
    out
}

/// The page: an introduction, then one table per section, every key with its default,
/// meaning and valid range.
pub fn markdown() -> String {
    let mut s = String::from(
        "# Configuration reference\n\n\
         Every key of every section, with its default, meaning and valid range. This page is \
         generated from the code by `dad list --markdown` (the defaults are the code's own; the \
         meanings and ranges are the tables of `src/keys/`, which the code's documentation \
         shows too); do not edit it by hand: `tests/docs.rs` fails when it differs from what \
         the command prints.\n\n\
         A config is TOML: `[experiment]`, `[system.NAME]`, `[task]`, `[learner.NAME]`, \
         `[controller.NAME]`, `[exploration.NAME]` and `[dad]`; the name in a component's \
         section picks the component (`dad list` names them). `dad fit` reads `[fit]`, \
         `[learner.NAME]` and `[dad]`. Unknown keys are errors. Any key can be overridden on \
         the command line: `--set section.key=value`, the value in TOML (`--set \
         'dad.preset=\"aligned\"'`). `dad validate CONFIG` prints a config with every default \
         filled in.\n\n\
         Two defaults differ between commands: `dad.preset` is `authors` in experiment \
         configs (the reproduction) and `aligned` in `dad fit` and `dad.fit` (see \
         [method](method.md)).\n",
    );
    for section in sections() {
        let _ = writeln!(
            s,
            "\n## `[{}]`\n\n{}\n",
            section.name,
            plain(&section.about)
        );
        let rows = rows(section.keys);
        if rows.is_empty() {
            let _ = writeln!(s, "No keys.");
            continue;
        }
        let _ = writeln!(
            s,
            "| key | default | meaning | valid range |\n|---|---|---|---|"
        );
        for r in rows {
            let default = section
                .defaults
                .get(&r.name)
                .map_or_else(|| plain(&r.default), |v| format!("`{}`", show(v)));
            let _ = writeln!(
                s,
                "| `{}` | {default} | {} | {} |",
                r.name,
                plain(&r.meaning),
                plain(&r.range)
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table's default cell as a TOML value, when it is one.
    fn parse(cell: &str) -> Option<toml::Value> {
        let cell = cell.trim_matches('`');
        toml::from_str::<toml::Table>(&format!("v = {cell}"))
            .ok()
            .and_then(|t| t.get("v").cloned())
    }

    /// Equal as TOML values, an integer equal to the same float (`50` for `50.0`).
    fn same_value(a: &toml::Value, b: &toml::Value) -> bool {
        use toml::Value::{Array, Float, Integer};
        match (a, b) {
            (Integer(x), Float(y)) | (Float(y), Integer(x)) => *x as f64 == *y,
            (Array(x), Array(y)) => {
                x.len() == y.len() && x.iter().zip(y).all(|(x, y)| same_value(x, y))
            }
            _ => a == b,
        }
    }

    #[test]
    fn every_section_has_a_table_naming_exactly_its_keys_with_the_codes_defaults() {
        let mut bad = Vec::new();
        for Section {
            name: section,
            defaults,
            keys: table,
            ..
        } in sections()
        {
            let rows = rows(table);
            assert_eq!(
                rows.len() + 2,
                table.lines().count(),
                "{section}: a row without 4 cells"
            );
            let named: Vec<&str> = rows.iter().map(|r| r.name.as_str()).collect();
            // Every key with a fixed default is in the table, and the table's default agrees.
            for (key, value) in &defaults {
                let Some(row) = rows.iter().find(|r| &r.name == key) else {
                    bad.push(format!("[{section}] {key}: not in the table {named:?}"));
                    continue;
                };
                if value.is_table() {
                    continue;
                }
                let cell = parse(&row.default);
                let same = cell.is_some_and(|c| same_value(&c, value));
                if !same {
                    bad.push(format!(
                        "[{section}] {key}: the table says {}, the code {value}",
                        row.default
                    ));
                }
            }
            // A key without a fixed default must still be one the section accepts: its
            // table cell says what it takes instead.
            for r in &rows {
                if !defaults.contains_key(&r.name) && parse(&r.default).is_some() {
                    bad.push(format!(
                        "[{section}] {}: the table gives the default {} but the code has none",
                        r.name, r.default
                    ));
                }
            }
        }
        assert!(bad.is_empty(), "{}", bad.join("\n"));
    }

    #[test]
    fn a_table_row_is_split_into_its_four_cells() {
        let t = "| name | default | meaning | valid range |\n|---|---|---|---|\n| `alpha` | 1e-4 | ridge penalty α | ≥ 0 |\n";
        assert_eq!(
            rows(t),
            vec![KeyRow {
                name: "alpha".into(),
                default: "1e-4".into(),
                meaning: "ridge penalty α".into(),
                range: "≥ 0".into(),
            }]
        );
    }
}

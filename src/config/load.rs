//! Reading a config: TOML syntax, `--set key.path=value` overrides, deserialisation with
//! the failing key's path, and every error located as `file:line:col: key: reason`.

use std::path::Path;

use super::Config;

/// A bad config. Every message is one line naming the file, line, column and key.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path}: cannot read: {msg}")]
    Io {
        /// File name as given.
        path: String,
        /// The OS error.
        msg: String,
    },
    /// A TOML syntax error.
    #[error("{loc}: {msg}")]
    Syntax {
        /// `file:line:col`.
        loc: String,
        /// The parser's message.
        msg: String,
    },
    /// A key with a wrong type, an unknown key, or a value out of range.
    #[error("{loc}: {key}: {msg}")]
    Invalid {
        /// `file:line:col`, or `--set key=value` for an override.
        loc: String,
        /// Dotted key path, e.g. `learner.ridge.alpha`.
        key: String,
        /// What was expected.
        msg: String,
    },
    /// A malformed `--set` argument.
    #[error("--set {arg}: {msg}")]
    Override {
        /// The argument as given.
        arg: String,
        /// Why it was rejected.
        msg: String,
    },
}

/// The source text of a config with its label, kept to locate keys for error messages.
#[derive(Debug, Clone)]
pub struct Source {
    /// File name (or `<embedded cartpole.toml>`).
    pub label: String,
    /// The original text.
    pub text: String,
    /// `--set` overrides as (dotted key, raw value).
    pub overrides: Vec<(String, String)>,
}

impl Source {
    /// `file:line:col` of `key` (dotted), or of its closest existing parent; `--set ...`
    /// when the key was overridden on the command line.
    pub fn locate(&self, key: &str) -> String {
        if let Some((k, v)) = self.overrides.iter().rev().find(|(k, _)| {
            key == k || key.starts_with(&format!("{k}.")) || k.starts_with(&format!("{key}."))
        }) {
            return format!("--set {k}={v}");
        }
        let Ok(doc) = toml_edit::Document::parse(self.text.clone()) else {
            return self.label.clone();
        };
        let mut offset = None;
        let mut item = doc.as_item();
        for part in key.split('.') {
            let Some(table) = item.as_table_like() else {
                break;
            };
            let Some((k, v)) = table.get_key_value(part) else {
                break;
            };
            offset = k.span().map(|s| s.start).or(offset);
            item = v;
        }
        match offset {
            Some(o) => format!("{}:{}", self.label, line_col(&self.text, o)),
            None => format!("{}:1:1", self.label),
        }
    }

    /// An [`ConfigError::Invalid`] for a component's failure in `section`: its field under
    /// the section (`section.field: reason`), located in the file.
    pub fn reject(&self, section: &str, e: crate::check::Invalid) -> ConfigError {
        self.invalid(&format!("{section}.{}", e.field), e.reason.to_string())
    }

    /// An [`ConfigError::Invalid`] for `key`.
    pub fn invalid(&self, key: &str, msg: impl Into<String>) -> ConfigError {
        ConfigError::Invalid {
            loc: one_line(&self.locate(key)),
            key: one_line(key),
            msg: one_line(&msg.into()),
        }
    }
}

/// `s` with control characters escaped (`\r`, `\u{1b}`), so a message quoting the input
/// stays one line however the input is written.
fn one_line(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// serde writes a mistyped float in full (`1e308` as 309 digits): put it in short form.
fn shorten_float(msg: &str) -> String {
    const AT: &str = "floating point `";
    let Some(start) = msg.find(AT).map(|i| i + AT.len()) else {
        return msg.to_string();
    };
    let Some(len) = msg[start..].find('`') else {
        return msg.to_string();
    };
    match msg[start..start + len].parse::<f64>() {
        Ok(v) => format!(
            "{}{}{}",
            &msg[..start],
            crate::check::show(v),
            &msg[start + len..]
        ),
        Err(_) => msg.to_string(),
    }
}

/// `line:col` (1-based) of byte `offset` in `text`.
fn line_col(text: &str, offset: usize) -> String {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    format!("{line}:{col}")
}

/// Reads and parses `path` with `overrides` (`key.path=value` strings).
///
/// # Errors
/// [`ConfigError`] for an unreadable file, bad syntax, an unknown or mistyped key, or a
/// malformed override.
pub fn load(path: &Path, overrides: &[String]) -> Result<(Config, Source), ConfigError> {
    let label = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
        path: label.clone(),
        msg: e.to_string(),
    })?;
    load_str(&label, &text, overrides)
}

/// Parses `text` (labelled `label` in messages) with `overrides`.
///
/// # Errors
/// As [`load`].
pub fn load_str(
    label: &str,
    text: &str,
    overrides: &[String],
) -> Result<(Config, Source), ConfigError> {
    load_str_as(label, text, overrides)
}

/// As [`load_str`], into any schema `T` (the `dad fit` and `dad simulate` settings).
///
/// # Errors
/// As [`load`].
pub fn load_str_as<T: serde::de::DeserializeOwned>(
    label: &str,
    text: &str,
    overrides: &[String],
) -> Result<(T, Source), ConfigError> {
    let mut source = Source {
        label: label.to_string(),
        text: text.to_string(),
        overrides: Vec::new(),
    };
    let mut table: toml::Table = match text.parse() {
        Ok(t) => t,
        Err(e) => {
            let e: toml::de::Error = e;
            let loc = match e.span() {
                Some(s) => format!("{label}:{}", line_col(text, s.start)),
                None => label.to_string(),
            };
            let msg = e
                .message()
                .lines()
                .next()
                .unwrap_or("invalid toml")
                .trim()
                .to_string();
            return Err(ConfigError::Syntax {
                loc: one_line(&loc),
                msg: one_line(&msg),
            });
        }
    };
    for arg in overrides {
        let (key, value) = arg.split_once('=').ok_or_else(|| ConfigError::Override {
            arg: one_line(arg),
            msg: "expected key.path=value".into(),
        })?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|p| p.is_empty()) {
            return Err(ConfigError::Override {
                arg: one_line(arg),
                msg: "empty key".into(),
            });
        }
        set_path(&mut table, key, parse_value(value.trim())).map_err(|e| {
            ConfigError::Override {
                arg: one_line(arg),
                msg: e.to_string(),
            }
        })?;
        source
            .overrides
            .push((key.to_string(), value.trim().to_string()));
    }
    let value = toml::Value::Table(table);
    let config: T = serde_path_to_error::deserialize(value).map_err(|e| {
        let key = e.path().to_string();
        let inner = e.into_inner().to_string();
        // toml appends "\nin `key`", which the path already says.
        let inner = inner.split("\nin `").next().unwrap_or_default().to_string();
        // A second `[learner.X]` (or `[system.X]`, …) table: say what is wrong.
        let inner = if inner.contains("wanted exactly 1 element") {
            format!("configure exactly one `[{key}.NAME]` table, not several")
        } else {
            inner
        };
        // One line however the input is written: a line break in the message comes from a
        // quoted value, so it is escaped (by `invalid`), not cut.
        let msg = match inner.trim() {
            "" => "invalid value".to_string(),
            m => m.to_string(),
        };
        let msg = shorten_float(&msg);
        // A missing field is reported at its parent (`.` for the top level): name the field.
        if let Some(field) = msg
            .strip_prefix("missing field `")
            .and_then(|m| m.strip_suffix('`'))
        {
            let key = match key.as_str() {
                "" | "." => field.to_string(),
                parent => format!("{parent}.{field}"),
            };
            return source.invalid(&key, "required, but missing");
        }
        source.invalid(&key, msg)
    })?;
    Ok((config, source))
}

/// A `--set` value: TOML if it parses as one (`3`, `1e-4`, `[1, 2]`, `true`, `"s"`), else a
/// bare string.
fn parse_value(raw: &str) -> toml::Value {
    let doc = format!("v = {raw}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(raw.into())),
        Err(_) => toml::Value::String(raw.into()),
    }
}

/// A `--set` key whose prefix already holds a value that is not a table.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{prefix}` is not a table")]
struct NotATable {
    /// The dotted prefix of the key (e.g. `dad.iterations` of `dad.iterations.x`).
    prefix: String,
}

/// Sets the dotted `key` in `table`, creating tables on the way.
fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), NotATable> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = table;
    for (i, part) in parts.iter().enumerate() {
        if i + 1 == parts.len() {
            cur.insert(part.to_string(), value);
            return Ok(());
        }
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = entry.as_table_mut().ok_or_else(|| NotATable {
            prefix: parts[..=i].join("."),
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn syntax_error_names_file_line_and_column() {
        let e = load_str("x.toml", "[experiment]\ntrials = = 3\n", &[]).unwrap_err();
        let s = e.to_string();
        assert!(s.starts_with("x.toml:2:"), "{s}");
        assert_eq!(s.lines().count(), 1);
    }

    #[test]
    fn unknown_key_names_its_line_and_path() {
        let e = load_str(
            "x.toml",
            "[system.cartpole]\n\n[learner.ridge]\nlamda = 3\n",
            &[],
        )
        .unwrap_err();
        let s = e.to_string();
        assert!(
            s.starts_with("x.toml:4:1: learner.ridge.lamda: unknown field"),
            "{s}"
        );
    }

    #[test]
    fn a_huge_float_for_an_integer_key_is_shown_short() {
        let e = load_str(
            "x.toml",
            "[system.cartpole]\n[dad]\niterations = 1e308\n",
            &[],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("floating point `1e308`"), "{e}");
    }

    #[test]
    fn missing_required_table_is_named() {
        let e = load_str("x.toml", "[experiment]\ntrials = 2\n", &[])
            .unwrap_err()
            .to_string();
        assert_eq!(e, "x.toml:1:1: system: required, but missing");
    }

    #[test]
    fn override_errors_are_one_line_without_the_toml_suffix() {
        let set = |arg: &str| {
            load_str(
                "x.toml",
                "[system.cartpole]\n[learner.ridge]\n",
                &[arg.to_string()],
            )
            .unwrap_err()
            .to_string()
        };
        let e = set("learner.ridge.alphaa=1");
        assert!(
            e.ends_with(
                "unknown field `alphaa`, expected one of `alpha`, `standardize`, `penalty`"
            ),
            "{e}"
        );
        assert!(!e.contains("\\n") && !e.contains('\n'), "{e}");
        let e = set("learner.rff.features=10");
        assert!(
            e.ends_with("learner: configure exactly one `[learner.NAME]` table, not several"),
            "{e}"
        );
    }

    #[test]
    fn control_characters_in_values_are_escaped_to_keep_one_line() {
        let e = load_str(
            "x.toml",
            "[system.cartpole]\n[experiment]\nmethods = [\"a\\rb\\nc\"]\n",
            &[],
        )
        .unwrap_err()
        .to_string();
        assert_eq!(e.lines().count(), 1, "{e:?}");
        assert!(!e.contains('\r') && e.contains("a\\rb\\nc"), "{e:?}");
    }

    #[test]
    fn unknown_component_kind_lists_valid_names() {
        let e = load_str("x.toml", "[system.cartpole]\n[learner.gp]\n", &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("learner") && e.contains("ridge"), "{e}");
    }

    #[test]
    fn override_sets_nested_keys_and_is_named_in_errors() {
        let (c, _) = load_str(
            "x.toml",
            "[system.cartpole]\n",
            &["experiment.trials=2".into()],
        )
        .unwrap();
        assert_eq!(c.experiment.trials, 2);
        let e = load_str(
            "x.toml",
            "[system.cartpole]\n",
            &["experiment.trials=many".into()],
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--set experiment.trials=many: experiment.trials:"),
            "{e}"
        );
    }
}

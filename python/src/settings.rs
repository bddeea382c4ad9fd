//! `settings` dicts as the CLI's `--set key=value` overrides, so a setting means the same
//! (same keys, defaults, presets, checks and messages) in Python and on the command line.

use std::sync::{Arc, Mutex};

use dad::commands::fit::FitConfig;
use dad::config::load::ConfigError;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// `{"dad": {"preset": "authors"}, "learner": {"ridge": {"alpha": 1e-3}}}` as
/// `["dad.preset=\"authors\"", "learner.ridge.alpha=0.001"]` (TOML values).
///
/// # Errors
/// `TypeError` for a key that is not a string or a value TOML cannot hold.
pub fn overrides(settings: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let mut out = Vec::new();
    if let Some(d) = settings {
        flatten("", d, &mut out)?;
    }
    Ok(out)
}

fn flatten(prefix: &str, d: &Bound<'_, PyDict>, out: &mut Vec<String>) -> PyResult<()> {
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "settings{}: keys must be strings, got {}",
                show_path(prefix),
                k.repr().map_or("?".into(), |r| r.to_string())
            ))
        })?;
        let path = if prefix.is_empty() {
            key
        } else {
            format!("{prefix}.{key}")
        };
        if let Ok(sub) = v.cast::<PyDict>() {
            flatten(&path, sub, out)?;
        } else {
            let value = toml_value(&path, &v)?;
            out.push(format!("{path}={value}"));
        }
    }
    Ok(())
}

fn show_path(prefix: &str) -> String {
    if prefix.is_empty() {
        String::new()
    } else {
        format!("[{prefix:?}]")
    }
}

/// A Python scalar or list as a TOML value.
fn toml_value(path: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    let bad = || {
        PyTypeError::new_err(format!(
            "settings: {path}: {} cannot be a setting (expected bool, int, float, str or a list of them)",
            v.get_type().name().map_or("?".into(), |n| n.to_string())
        ))
    };
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v.extract().map_err(|_| {
            PyValueError::new_err(format!("settings: {path}: integer out of range"))
        })?;
        return Ok(toml::Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return items
            .iter()
            .map(|x| toml_value(path, x))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    // NumPy scalars and anything else with __float__ / __int__.
    if let Ok(i) = v.call_method0("__index__").and_then(|i| i.extract::<i64>()) {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.call_method0("__float__").and_then(|f| f.extract::<f64>()) {
        return Ok(toml::Value::Float(f));
    }
    Err(bad())
}

/// The CLI's message for a bad setting, with `settings: ` in place of `--set key=value: `.
pub fn config_error(e: ConfigError) -> PyErr {
    let msg = match e {
        ConfigError::Invalid { loc, key, msg } if loc.starts_with("--set ") => {
            format!("settings: {key}: {msg}")
        }
        ConfigError::Override { arg, msg } if arg.starts_with("--learner ") => {
            format!("learner={:?}: {msg}", arg.trim_start_matches("--learner "))
        }
        ConfigError::Override { arg, msg } => format!("settings: {arg}: {msg}"),
        other => other.to_string(),
    };
    PyValueError::new_err(msg)
}

/// The resolved settings (TOML, every key with its value) for `learner` and `settings`:
/// what `dad.fit` would use. `dad validate`'s counterpart for fits.
#[pyfunction]
#[pyo3(signature = (learner=None, settings=None))]
pub fn defaults(learner: Option<&str>, settings: Option<&Bound<'_, PyDict>>) -> PyResult<String> {
    let (_, resolved) = load(learner, &overrides(settings)?).map_err(config_error)?;
    Ok(resolved.to_string())
}

/// A learner name and `--set` overrides, and what [`FitConfig::load`] made of them.
type Loaded = ((Option<String>, Vec<String>), (Arc<FitConfig>, Arc<str>));

/// [`FitConfig::load`] (the configuration and its resolved TOML), remembered for the last
/// learner and overrides it succeeded on: a script fits with the same settings call after
/// call, and resolving them (TOML written, parsed and checked) was a tenth of a demo fit.
/// `load` is a pure function of its arguments, so the remembered result is the one it would
/// return again; failures are not remembered (each call reports its own error).
///
/// # Errors
/// [`FitConfig::load`]'s.
pub fn load(
    learner: Option<&str>,
    overrides: &[String],
) -> Result<(Arc<FitConfig>, Arc<str>), ConfigError> {
    static LAST: Mutex<Option<Loaded>> = Mutex::new(None);
    let key = (learner.map(str::to_string), overrides.to_vec());
    if let Ok(last) = LAST.lock() {
        if let Some((k, v)) = last.as_ref() {
            if *k == key {
                return Ok(v.clone());
            }
        }
    }
    let (cfg, resolved) = FitConfig::load(learner, overrides)?;
    let loaded = (Arc::new(cfg), Arc::<str>::from(resolved));
    if let Ok(mut last) = LAST.lock() {
        *last = Some((key, loaded.clone()));
    }
    Ok(loaded)
}

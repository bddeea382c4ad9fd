//! Validation: ranges and cross-field facts (Q and R match the system's dimensions, the
//! horizon is ≥ 1, …), system defaults filled in, components built. Nothing downstream
//! re-checks or fills in values.

use std::sync::Arc;

use faer::Col;

use super::load::{ConfigError, Source};
use super::{Config, TaskConfig};
use crate::check;
use crate::check::Invalid;
use crate::control::Controller;
use crate::learn::Learner;
use crate::registry::SystemConfig;
use crate::system::System;
use crate::task::Task;

/// A checked experiment, its components built.
pub struct ExperimentSpec {
    /// The resolved config (defaults filled in).
    pub config: Config,
    /// The resolved config as TOML (what `dad validate` prints and runs save).
    pub resolved_toml: String,
    /// FNV-1a hash of `resolved_toml`, stored with results to detect a changed config.
    pub hash: u64,
    /// The true system.
    pub system: Arc<dyn System>,
    /// The task (cost, horizon, reference).
    pub task: Task,
    /// The learner.
    pub learner: Arc<dyn Learner>,
    /// The controller.
    pub controller: Arc<dyn Controller>,
}

/// 64-bit FNV-1a, stable across platforms and Rust versions.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The system's default task weights and horizon.
fn task_defaults(system: &SystemConfig) -> TaskConfig {
    let t = system.default_task(100);
    let nominal = system.has_nominal().then(Default::default);
    TaskConfig {
        horizon: Some(t.horizon),
        q: Some(t.q),
        r: Some(t.r),
        qf: Some(t.qf),
        goal: None,
        nominal,
        cost_cap: Some(t.cost_cap),
    }
}

/// The reference x̄_0..x̄_T for the resolved task.
fn reference(system: &SystemConfig, t: &TaskConfig, horizon: usize) -> Vec<Col<f64>> {
    match &t.goal {
        Some(goal) => vec![Col::from_fn(goal.len(), |i| goal[i]); horizon + 1],
        None => system.default_reference(horizon, &t.nominal.clone().unwrap_or_default()),
    }
}

/// Prefixes a section-relative validation failure with its section.
fn at<'a>(source: &'a Source, section: &str) -> impl Fn(Invalid) -> ConfigError + 'a {
    let section = section.to_string();
    move |e| source.reject(&section, e)
}

/// Validates `config` and builds its components.
///
/// # Errors
/// [`ConfigError::Invalid`] naming the first offending key.
pub fn validate(mut config: Config, source: &Source) -> Result<ExperimentSpec, ConfigError> {
    let e = &config.experiment;
    let name_ok = !e.name.is_empty()
        && e.name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_.-".contains(c))
        && e.name != "."
        && e.name != "..";
    if !name_ok {
        return Err(source.invalid(
            "experiment.name",
            format!(
                "must be non-empty letters, digits, '_', '.', '-' (got {:?})",
                e.name
            ),
        ));
    }
    for (key, v) in [
        ("trials", e.trials),
        ("iterations", e.iterations),
        ("eval_rollouts", e.eval_rollouts),
    ] {
        if v == 0 {
            return Err(source.invalid(&format!("experiment.{key}"), "must be >= 1"));
        }
    }
    if e.trials > 1 << 20 {
        return Err(source.invalid("experiment.trials", "must be <= 1048576"));
    }
    if e.methods.is_empty() {
        return Err(source.invalid(
            "experiment.methods",
            "must name at least one method (dagger, dagger+dad)",
        ));
    }
    let mut seen = e.methods.clone();
    seen.sort();
    seen.dedup();
    if seen.len() != e.methods.len() {
        return Err(source.invalid("experiment.methods", "lists a method twice"));
    }
    let sys_name = config.system.name();
    config
        .system
        .validate()
        .map_err(at(source, &format!("system.{sys_name}")))?;
    let system = config.system.build();
    // Costs, references and models live in observation space (system/mod.rs).
    let (n, m) = (system.observed_dim(), system.control_dim());

    // Task: fill in the system's defaults, then check dimensions.
    let d = task_defaults(&config.system);
    let t = &mut config.task;
    t.horizon = t.horizon.or(d.horizon);
    t.q = t.q.take().or(d.q);
    t.r = t.r.take().or(d.r);
    t.qf = t.qf.take().or(d.qf);
    t.nominal = t.nominal.take().or(d.nominal);
    t.cost_cap = t.cost_cap.or(d.cost_cap);
    let horizon = t.horizon.unwrap_or(100);
    if horizon == 0 || horizon > 1_000_000 {
        return Err(source.invalid(
            "task.horizon",
            format!("must be in [1, 1000000] (got {horizon})"),
        ));
    }
    let (q, r, qf) = (
        t.q.clone().unwrap_or_default(),
        t.r.clone().unwrap_or_default(),
        t.qf.clone().unwrap_or_default(),
    );
    let dim = |key: &str, v: &[f64], want: usize, what: &str| -> Result<(), ConfigError> {
        if v.len() != want {
            return Err(source.invalid(
                key,
                format!("has {} entries but {sys_name} has {want} {what}", v.len()),
            ));
        }
        v.iter().try_for_each(|x| {
            check::non_negative(key, *x).map_err(|e| source.invalid(&e.field, e.reason.to_string()))
        })
    };
    dim("task.q", &q, n, "states")?;
    dim("task.r", &r, m, "controls")?;
    dim("task.qf", &qf, n, "states")?;
    if let Some(goal) = &t.goal {
        check::finite_vec("task.goal", goal, n)
            .map_err(|e| source.invalid(&e.field, e.reason.to_string()))?;
    }
    if let Some(nom) = &t.nominal {
        if nom.swing_steps == 0 {
            return Err(source.invalid("task.nominal.swing_steps", "must be >= 1"));
        }
    }
    let cost_cap = t.cost_cap.unwrap_or(1e6);
    check::positive("task.cost_cap", cost_cap)
        .map_err(|e| source.invalid(&e.field, e.reason.to_string()))?;
    let task = Task {
        horizon,
        q,
        r,
        qf,
        reference: reference(&config.system, t, horizon),
        cost_cap,
    };

    config
        .learner
        .validate()
        .map_err(at(source, &format!("learner.{}", config.learner.name())))?;
    config.controller.validate().map_err(at(
        source,
        &format!("controller.{}", config.controller.name()),
    ))?;
    config.exploration.validate(m).map_err(at(
        source,
        &format!("exploration.{}", config.exploration.name()),
    ))?;
    config.dad.validate().map_err(at(source, "dad"))?;
    // The resolved config names every choice of the DaD preset.
    config.learner.resolve_preset(config.dad.preset);
    config.dad.resolve();

    let resolved_toml = toml::to_string(&config)
        .map_err(|e| source.invalid("", format!("cannot serialise: {e}")))?;
    Ok(ExperimentSpec {
        hash: fnv1a(resolved_toml.as_bytes()),
        resolved_toml,
        learner: config.learner.build(),
        controller: config.controller.build(),
        system,
        task,
        config,
    })
}

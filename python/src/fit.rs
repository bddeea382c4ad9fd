//! `dad.fit`: `dad fit`'s computation on arrays — the learner without and with Data as
//! Demonstrator (Alg. 1), the same settings schema, defaults and presets.

use std::sync::Arc;

use dad::commands::fit::{fit_owned, FitCommandError};
use dad::data::Trajectory;
use dad::trajio::{default_names, Logged, Split, TrajectoryFile};
use numpy::ndarray::Array1;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{trajectories, Arrays};
use crate::guard::released;
use crate::model::{Provenance, PyModel};
use crate::settings::{config_error, load, overrides};

/// The label the models record as their data (`ModelFile::data`).
const DATA_LABEL: &str = "<numpy arrays>";

type Pair<'py> = (Arrays<'py>, Arrays<'py>);

/// Fits the initial and the DaD model. `train`, `validation` and `test` are (states,
/// controls) lists of arrays (see `dad.fit`); returns a dict that `dad.Fit` wraps.
#[pyfunction]
#[pyo3(signature = (train, validation=None, test=None, learner=None, settings=None))]
pub fn fit<'py>(
    py: Python<'py>,
    train: Pair<'py>,
    validation: Option<Pair<'py>>,
    test: Option<Pair<'py>>,
    learner: Option<&str>,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (cfg, resolved) = load(learner, &overrides(settings)?).map_err(config_error)?;
    let tr = trajectories(("states", "controls"), &train.0, &train.1, None)?;
    let dims = Some((tr[0].states.dim(), tr[0].controls.dim()));
    let mut sets = vec![(Split::Train, tr)];
    for (split, name, given) in [
        (
            Split::Validation,
            ("validation[0]", "validation[1]"),
            &validation,
        ),
        (Split::Test, ("test[0]", "test[1]"), &test),
    ] {
        if let Some((s, c)) = given {
            sets.push((split, trajectories(name, s, c, dims)?));
        }
    }
    let file = file_of(sets);
    // What is read of the file after the fit, which takes its trajectories over.
    let (state_columns, control_columns) =
        (file.state_columns.clone(), file.control_columns.clone());
    let count = |s: Split| file.trajectories.iter().filter(|l| l.split == s).count();
    let (n_train, n_val) = (count(Split::Train), count(Split::Validation));
    let outcome = released(py, || fit_owned(file, &cfg, DATA_LABEL))?.map_err(|e| match e {
        FitCommandError::Fit(_) => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    })?;
    let projection = &outcome.projection;
    let wrap = |model: &Arc<dyn dad::learn::Model>, method: &str, it: usize, err: f64| {
        PyModel::new(
            model.clone(),
            projection.clone(),
            Provenance {
                method: method.into(),
                dad_iteration: it,
                validation_error: err,
                state_columns: state_columns.clone(),
                control_columns: control_columns.clone(),
                data: DATA_LABEL.into(),
                config: resolved.to_string(),
            },
        )
    };
    let its = &outcome.dad.iterations;
    let initial_err = its.first().map_or(f64::NAN, |i| i.validation_error);
    let out = PyDict::new(py);
    out.set_item(
        "initial",
        wrap(&outcome.initial, "initial", 0, initial_err)?,
    )?;
    out.set_item(
        "dad",
        wrap(
            &outcome.dad.model,
            "dad",
            outcome.dad.best_iteration,
            outcome.dad.validation_error,
        )?,
    )?;
    let table = PyDict::new(py);
    let col = |f: &dyn Fn(&dad::dad::DadIteration) -> f64| {
        its.iter().map(f).collect::<Array1<f64>>().into_pyarray(py)
    };
    let int_col = |f: &dyn Fn(&dad::dad::DadIteration) -> usize| {
        its.iter()
            .map(|i| f(i) as i64)
            .collect::<Array1<i64>>()
            .into_pyarray(py)
    };
    table.set_item("iteration", int_col(&|i| i.iteration))?;
    table.set_item("generated", int_col(&|i| i.generated))?;
    table.set_item("kept", int_col(&|i| i.kept))?;
    table.set_item("dataset_size", int_col(&|i| i.dataset_size))?;
    table.set_item("validation_error", col(&|i| i.validation_error))?;
    table.set_item(
        "validation_aligned_error",
        col(&|i| i.validation_aligned_error),
    )?;
    out.set_item("iterations", table)?;
    let summary = PyDict::new(py);
    let rows = &outcome.summary;
    summary.set_item("model", rows.iter().map(|r| r.model).collect::<Vec<_>>())?;
    summary.set_item("set", rows.iter().map(|r| r.set).collect::<Vec<_>>())?;
    summary.set_item(
        "trajectories",
        rows.iter()
            .map(|r| r.trajectories as i64)
            .collect::<Array1<i64>>()
            .into_pyarray(py),
    )?;
    summary.set_item(
        "error",
        rows.iter()
            .map(|r| r.error)
            .collect::<Array1<f64>>()
            .into_pyarray(py),
    )?;
    out.set_item("summary", summary)?;
    out.set_item("selected_iteration", outcome.dad.best_iteration)?;
    out.set_item("validation_source", outcome.validation_source)?;
    // Indices within each argument (train first in the file, then validation, then test).
    let local = |idx: &[usize], base: usize| idx.iter().map(|i| i - base).collect::<Vec<_>>();
    out.set_item("train_index", local(&outcome.train, 0))?;
    if validation.is_some() {
        out.set_item("validation_index", local(&outcome.validation, n_train))?;
    } else {
        out.set_item("validation_index", local(&outcome.validation, 0))?;
    }
    out.set_item("test_index", local(&outcome.test, n_train + n_val))?;
    out.set_item("config", &*resolved)?;
    Ok(out)
}

/// A trajectory file of the sets, in order, with their split marks.
fn file_of(sets: Vec<(Split, Vec<Trajectory>)>) -> TrajectoryFile {
    let (n, m) = sets
        .first()
        .and_then(|(_, t)| t.first())
        .map_or((0, 0), |t| (t.states.dim(), t.controls.dim()));
    let mut trajectories = Vec::new();
    for (split, trajs) in sets {
        for trajectory in trajs {
            trajectories.push(Logged {
                id: trajectories.len().to_string(),
                split,
                // No extra columns (the file is fitted, never written).
                extras: Vec::new(),
                trajectory,
                line: 0,
            });
        }
    }
    TrajectoryFile {
        state_columns: default_names("x", n),
        control_columns: default_names("u", m),
        extra_columns: Vec::new(),
        has_split: true,
        trajectories,
    }
}

//! `dad.Model`: a fitted (or loaded) dynamics model x̂_{t+1} = x_t + f̂(x_t, u_t) (Eq. 5),
//! batched over rows, with the CLI's model file format.

use std::path::PathBuf;
use std::sync::Arc;

use dad::commands::fit::StateProjection;
use dad::dad::{multistep_error, rollout};
use dad::learn::Model;
use dad::model_file::{ModelFile, SavedModel};
use faer::ColRef;
use numpy::ndarray::{Array2, Array3};
use numpy::PyUntypedArrayMethods;
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

use crate::arrays::{check_finite, shape, trajectories, value_error, Arrays};
use crate::guard::released;

/// What a saved model file records besides the map.
#[derive(Clone)]
pub struct Provenance {
    /// `initial` or `dad`.
    pub method: String,
    /// DaD iteration of the model (0 = the initial model).
    pub dad_iteration: usize,
    /// Its multi-step error on the validation trajectories (the selection metric).
    pub validation_error: f64,
    /// State column names (n).
    pub state_columns: Vec<String>,
    /// Control column names (m).
    pub control_columns: Vec<String>,
    /// What it was fitted on.
    pub data: String,
    /// The resolved settings (TOML).
    pub config: String,
}

/// A learned transition model (see the module docs).
#[pyclass(name = "Model", module = "dad", frozen)]
pub struct PyModel {
    model: Arc<dyn Model>,
    projection: StateProjection,
    learner: &'static str,
    meta: Provenance,
}

impl PyModel {
    /// Wraps a fitted model.
    pub fn new(
        model: Arc<dyn Model>,
        projection: StateProjection,
        meta: Provenance,
    ) -> PyResult<Self> {
        let learner = SavedModel::of(model.as_ref())
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .learner();
        Ok(Self {
            model,
            projection,
            learner,
            meta,
        })
    }

    fn dims(&self) -> (usize, usize) {
        (self.model.state_dim(), self.model.control_dim())
    }

    /// Checks a batch: `x` (N, n) and `u` (N, m), finite.
    fn check_batch(
        &self,
        x: &PyReadonlyArray2<'_, f64>,
        u: &PyReadonlyArray2<'_, f64>,
    ) -> PyResult<usize> {
        let (n, m) = self.dims();
        let (xs, us) = (x.shape(), u.shape());
        if xs[1] != n {
            return Err(value_error(format!(
                "x: shape {}, expected (N, {n}) for a model of {n} states",
                shape(x.shape())
            )));
        }
        if us[1] != m {
            return Err(value_error(format!(
                "u: shape {}, expected (N, {m}) for a model of {m} controls",
                shape(u.shape())
            )));
        }
        if xs[0] != us[0] {
            return Err(value_error(format!(
                "x has {} rows but u has {}",
                xs[0], us[0]
            )));
        }
        check_finite("x", &x.as_array())?;
        check_finite("u", &u.as_array())?;
        Ok(xs[0])
    }
}

fn contiguous(a: &PyReadonlyArray2<'_, f64>) -> Vec<f64> {
    match a.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => a.as_array().iter().copied().collect(),
    }
}

#[pymethods]
impl PyModel {
    /// Number of state coordinates n.
    #[getter]
    fn state_dim(&self) -> usize {
        self.model.state_dim()
    }

    /// Number of control coordinates m.
    #[getter]
    fn control_dim(&self) -> usize {
        self.model.control_dim()
    }

    /// `ridge` or `rff`.
    #[getter]
    fn learner(&self) -> &'static str {
        self.learner
    }

    /// `initial` (the learner alone) or `dad` (Alg. 1's selected model).
    #[getter]
    fn method(&self) -> &str {
        &self.meta.method
    }

    /// The DaD iteration the model comes from (0 = the initial model).
    #[getter]
    fn dad_iteration(&self) -> usize {
        self.meta.dad_iteration
    }

    /// Its multi-step error on the validation trajectories when it was fitted.
    #[getter]
    fn validation_error(&self) -> f64 {
        self.meta.validation_error
    }

    /// The resolved settings it was fitted with (TOML text).
    #[getter]
    fn config(&self) -> &str {
        &self.meta.config
    }

    /// Next states x̂' = x + f̂(x, u) for a batch: x (N, n), u (N, m) → (N, n). One step,
    /// no state projection (roll-outs apply it).
    fn predict<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
        u: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows = self.check_batch(&x, &u)?;
        let (xv, uv) = (contiguous(&x), contiguous(&u));
        let n = self.model.state_dim();
        let model = self.model.clone();
        let out = released(py, move || {
            let mut out = vec![0.0; rows * n];
            model.predict_batch(&xv, &uv, &mut out);
            out
        })?;
        Array2::from_shape_vec((rows, n), out)
            .map_err(|e| value_error(e.to_string()))
            .map(|a| a.into_pyarray(py))
    }

    /// Eq. 3 from x0 (n,) under controls (T, m): x̂_0 = x0, x̂_{t+1} = project(f̂(x̂_t, u_t)),
    /// shape (T + 1, n). After a non-finite prediction the remaining rows are NaN.
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        x0: PyReadonlyArray1<'py, f64>,
        controls: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (n, m) = self.dims();
        let x0v = x0.as_array();
        if x0v.len() != n {
            return Err(value_error(format!(
                "x0: shape ({},), expected ({n},)",
                x0v.len()
            )));
        }
        if let Some(i) = x0v.iter().position(|v| !v.is_finite()) {
            return Err(value_error(format!("x0[{i}] = {} is not finite", x0v[i])));
        }
        if controls.shape()[1] != m {
            return Err(value_error(format!(
                "controls: shape {}, expected (T, {m})",
                shape(controls.shape())
            )));
        }
        check_finite("controls", &controls.as_array())?;
        let start: Vec<f64> = (0..n).map(|i| x0v[i]).collect();
        let us = crate::arrays::series(&controls.as_array());
        let t = us.len();
        let (model, projection) = (self.model.clone(), self.projection.clone());
        let states = released(py, move || {
            let apply = |x: &mut [f64]| projection.apply(x);
            rollout(
                model.as_ref(),
                &start,
                &us,
                projection.projects().then_some(&apply),
            )
        })?;
        let mut out = Array2::from_elem((t + 1, n), f64::NAN);
        for (k, s) in states.iter().enumerate() {
            for (j, v) in s.iter().enumerate() {
                out[[k, j]] = *v;
            }
        }
        Ok(out.into_pyarray(py))
    }

    /// The exact derivatives of the one-step map at each row: x (N, n), u (N, m) →
    /// (A (N, n, n) = ∂x̂'/∂x, B (N, n, m) = ∂x̂'/∂u).
    #[allow(clippy::type_complexity)]
    fn jacobians<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
        u: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray3<f64>>, Bound<'py, PyArray3<f64>>)> {
        let rows = self.check_batch(&x, &u)?;
        let (n, m) = self.dims();
        let (xv, uv) = (contiguous(&x), contiguous(&u));
        let model = self.model.clone();
        let (a, b) = released(py, move || {
            let mut a = Array3::zeros((rows, n, n));
            let mut b = Array3::zeros((rows, n, m));
            for k in 0..rows {
                let xs = ColRef::from_slice(&xv[k * n..(k + 1) * n]);
                let us = ColRef::from_slice(&uv[k * m..(k + 1) * m]);
                let (ja, jb) = model.jacobians(xs, us);
                for i in 0..n {
                    for j in 0..n {
                        a[[k, i, j]] = ja[(i, j)];
                    }
                    for j in 0..m {
                        b[[k, i, j]] = jb[(i, j)];
                    }
                }
            }
            (a, b)
        })?;
        Ok((a.into_pyarray(py), b.into_pyarray(py)))
    }

    /// Mean multi-step error over trajectories (README "Multi-step error": the aligned form,
    /// sqrt(mean over t = 1..T of ‖x_t − x̂_t‖²), x̂ rolled out from the true x_0 under the
    /// recorded controls, with the model's state projection); `inf` when a roll-out diverges.
    fn multistep_error(
        &self,
        py: Python<'_>,
        states: Arrays<'_>,
        controls: Arrays<'_>,
    ) -> PyResult<f64> {
        let trajs = trajectories(
            ("states", "controls"),
            &states,
            &controls,
            Some(self.dims()),
        )?;
        let (model, projection) = (self.model.clone(), self.projection.clone());
        released(py, move || {
            let apply = |x: &mut [f64]| projection.apply(x);
            multistep_error(
                model.as_ref(),
                &trajs,
                projection.projects().then_some(&apply),
            )
        })
    }

    /// Writes the model in the CLI's format (`dad eval --model PATH` reads it).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        let m = &self.meta;
        let file = ModelFile::new(
            &m.method,
            self.model.as_ref(),
            m.dad_iteration,
            m.validation_error,
            m.state_columns.clone(),
            m.control_columns.clone(),
            &m.data,
            &m.config,
        )
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
        std::fs::write(&path, file.to_json())
            .map_err(|e| PyOSError::new_err(format!("{}: cannot write: {e}", path.display())))
    }

    fn __repr__(&self) -> String {
        format!(
            "dad.Model(learner={:?}, method={:?}, dad_iteration={}, state_dim={}, control_dim={})",
            self.learner,
            self.meta.method,
            self.meta.dad_iteration,
            self.model.state_dim(),
            self.model.control_dim()
        )
    }
}

/// Reads a model saved by `dad fit` or `Model.save`.
#[pyfunction]
pub fn load(path: PathBuf) -> PyResult<PyModel> {
    let mf = ModelFile::read(&path).map_err(|e| match e {
        dad::model_file::ModelFileError::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    })?;
    let model: Arc<dyn Model> = mf
        .build()
        .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?
        .into();
    let projection = StateProjection::of_saved(&mf.config, model.state_dim())
        .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?;
    PyModel::new(
        model,
        projection,
        Provenance {
            method: mf.method,
            dad_iteration: mf.dad_iteration,
            validation_error: mf.validation_error,
            state_columns: mf.state_columns,
            control_columns: mf.control_columns,
            data: mf.data,
            config: mf.config,
        },
    )
}

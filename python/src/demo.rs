//! `dad._dad.demo_data`: the authors' DaD demo data set (`dad::demo`) as arrays, so the
//! Python benchmark and tests use exactly the trajectories `dad fit` and the CLI bench use.

use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray3};
use pyo3::prelude::*;

/// `(states (K, T + 1, 4), controls (K, T, 1), split labels)`: 50 cartpole trajectories ×
/// 50 steps under a random linear policy (`demo.rs`), then `test` more marked `test`.
#[pyfunction]
#[pyo3(signature = (seed=0, test=0))]
#[allow(clippy::type_complexity)]
pub fn demo_data(
    py: Python<'_>,
    seed: u64,
    test: usize,
) -> (
    Bound<'_, PyArray3<f64>>,
    Bound<'_, PyArray3<f64>>,
    Vec<&'static str>,
) {
    let file = dad::demo::file_with_test(seed, test);
    let k = file.trajectories.len();
    let t = file.trajectories.first().map_or(0, |l| l.trajectory.len());
    let (n, m) = (file.state_dim(), file.control_dim());
    let mut xs = Array3::zeros((k, t + 1, n));
    let mut us = Array3::zeros((k, t, m));
    for (i, l) in file.trajectories.iter().enumerate() {
        for (s, x) in l.trajectory.states.iter().enumerate() {
            for j in 0..n {
                xs[[i, s, j]] = x[j];
            }
        }
        for (s, u) in l.trajectory.controls.iter().enumerate() {
            for j in 0..m {
                us[[i, s, j]] = u[j];
            }
        }
    }
    let split = file.trajectories.iter().map(|l| l.split.as_str()).collect();
    (xs.into_pyarray(py), us.into_pyarray(py), split)
}

//! NumPy arrays in and out: trajectories from (T + 1, n) state and (T, m) control arrays,
//! checked with messages that name the argument, the trajectory and the entry.

use dad::data::{Series, Trajectory};
use numpy::ndarray::ArrayView2;
use numpy::{PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::{FromPyObject, PyResult};

/// One set's states or controls as given: all K trajectories stacked in one (K, T + 1, n)
/// array (taken whole: one borrow, one buffer), or one 2-D array per trajectory.
#[derive(FromPyObject)]
pub enum Arrays<'py> {
    Stacked(PyReadonlyArray3<'py, f64>),
    List(Vec<PyReadonlyArray2<'py, f64>>),
}

impl Arrays<'_> {
    /// Each trajectory's 2-D view.
    pub fn views(&self) -> Vec<ArrayView2<'_, f64>> {
        match self {
            Arrays::Stacked(a) => a.as_array().into_outer_iter().collect(),
            Arrays::List(v) => v.iter().map(|a| a.as_array()).collect(),
        }
    }
}

/// `ValueError(msg)`.
pub fn value_error(msg: impl Into<String>) -> pyo3::PyErr {
    PyValueError::new_err(msg.into())
}

/// The first non-finite entry of `a` as `name[r, c] = v is not finite`, if any.
pub fn check_finite(name: &str, a: &ArrayView2<'_, f64>) -> PyResult<()> {
    if clean(a) {
        return Ok(());
    }
    for ((r, c), v) in a.indexed_iter() {
        if !v.is_finite() {
            return Err(value_error(format!("{name}[{r}, {c}] = {v} is not finite")));
        }
    }
    Ok(())
}

/// Whether `a` is C-ordered with every entry finite (one pass over its memory); false for
/// other layouts, which [`check_finite`] goes through entry by entry.
fn clean(a: &ArrayView2<'_, f64>) -> bool {
    a.as_slice()
        .is_some_and(|s| s.iter().fold(true, |ok, v| ok & v.is_finite()))
}

/// A 2-D array's shape (`a.shape()`) as `(r, c)`.
pub fn shape(s: &[usize]) -> String {
    format!("({}, {})", s[0], s[1])
}

/// Trajectories from matching lists: `states[k]` of shape (T_k + 1, n), `controls[k]` of
/// (T_k, m), T_k ≥ 1, every entry finite, n and m the same for every k (and equal to
/// `dims` when given). `name` labels the pair in messages (`states`/`controls`, or
/// `validation`…).
///
/// # Errors
/// `ValueError` naming the argument, the trajectory index and what is wrong.
pub fn trajectories(
    name: (&str, &str),
    states: &Arrays<'_>,
    controls: &Arrays<'_>,
    dims: Option<(usize, usize)>,
) -> PyResult<Vec<Trajectory>> {
    let (sn, cn) = name;
    let (states, controls) = (states.views(), controls.views());
    if states.len() != controls.len() {
        return Err(value_error(format!(
            "{sn} holds {} trajectories but {cn} holds {}",
            states.len(),
            controls.len()
        )));
    }
    if states.is_empty() {
        return Err(value_error(format!("{sn}: no trajectories")));
    }
    let mut dims = dims;
    let mut out = Vec::with_capacity(states.len());
    for (k, (x, u)) in states.iter().zip(&controls).enumerate() {
        let (xs, us) = (x.shape(), u.shape());
        if xs[0] < 2 {
            return Err(value_error(format!(
                "{sn}[{k}]: shape {}; a trajectory needs at least 2 states (T + 1 rows, T ≥ 1)",
                shape(x.shape())
            )));
        }
        if us[0] + 1 != xs[0] {
            return Err(value_error(format!(
                "{cn}[{k}]: shape {}, but {sn}[{k}] has {} rows: expected {} controls (one fewer than states)",
                shape(u.shape()),
                xs[0],
                xs[0] - 1
            )));
        }
        if xs[1] == 0 || us[1] == 0 {
            return Err(value_error(format!(
                "{sn}[{k}] and {cn}[{k}] have shapes {} and {}: need at least one state and one control column",
                shape(x.shape()),
                shape(u.shape())
            )));
        }
        match dims {
            Some((n, m)) if (n, m) != (xs[1], us[1]) => {
                return Err(value_error(format!(
                    "{sn}[{k}] and {cn}[{k}] have {} state and {} control columns, expected {n} and {m}",
                    xs[1], us[1]
                )))
            }
            _ => dims = Some((xs[1], us[1])),
        }
        // The names are only written for a message.
        if !clean(x) {
            check_finite(&format!("{sn}[{k}]"), x)?;
        }
        if !clean(u) {
            check_finite(&format!("{cn}[{k}]"), u)?;
        }
        out.push(Trajectory {
            states: series(x),
            controls: series(u),
        });
    }
    Ok(out)
}

/// The rows of `a` (at least one column) as one series (straight from memory when `a` is
/// C-ordered).
pub fn series(a: &ArrayView2<'_, f64>) -> Series {
    match a.as_slice() {
        Some(s) if a.ncols() > 0 => Series::from_rows(a.ncols(), s),
        _ => {
            let mut out = Series::with_capacity(a.ncols(), a.nrows());
            for r in a.rows() {
                out.push(&r.to_vec());
            }
            out
        }
    }
}

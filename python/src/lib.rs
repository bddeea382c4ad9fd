//! `dad._dad`: the Rust engine of the `dad` Python package (see `python/dad/__init__.py`,
//! which normalises arguments and wraps the results). Every function here checks its
//! arrays (shapes, finiteness) and raises `ValueError` naming the argument; heavy work runs
//! with the GIL released.

mod arrays;
mod demo;
mod fit;
mod guard;
mod model;
mod settings;

use pyo3::prelude::*;

/// The engine's allocator, as in the `dad` binary (Rust allocations only; NumPy and Python
/// keep theirs).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The extension module.
#[pymodule]
fn _dad(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fit::fit, m)?)?;
    m.add_function(wrap_pyfunction!(model::load, m)?)?;
    m.add_function(wrap_pyfunction!(settings::defaults, m)?)?;
    m.add_function(wrap_pyfunction!(demo::demo_data, m)?)?;
    m.add_class::<model::PyModel>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

//! Heavy work with the GIL released and Rust panics turned into Python exceptions.
//!
//! A panic is a bug of `dad`, never a user's error; unwinding through the interpreter would
//! at best raise pyo3's `PanicException` (a `BaseException`, which `except Exception` does
//! not catch). [`released`] catches it on the worker side and raises `RuntimeError` naming
//! it as an internal error, so the interpreter and the caller's program carry on.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// Environment variable that makes every [`released`] call panic inside the released
/// section: the test hook of `python/tests/test_errors.py`, read nowhere else.
pub const TEST_PANIC: &str = "DAD_PYTHON_TEST_PANIC";

/// Runs `work` with the GIL released; a panic in it (or in a thread it joins) becomes
/// `RuntimeError("dad: internal error (please report): MESSAGE")`.
pub fn released<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    F: FnOnce() -> T + Send,
    T: Send,
{
    py.detach(|| {
        catch_unwind(AssertUnwindSafe(|| {
            if std::env::var_os(TEST_PANIC).is_some() {
                panic!("{TEST_PANIC} is set");
            }
            work()
        }))
    })
    .map_err(|payload| {
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".into());
        PyRuntimeError::new_err(format!("dad: internal error (please report): {msg}"))
    })
}

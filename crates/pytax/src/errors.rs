//! Rust errors and panics become Python exceptions with the Rust message.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;
use taxpose_core::CoreError;

/// Input errors are `ValueError`.
pub fn core_err(e: CoreError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Runs `f`, turning a panic into `RuntimeError` so that none reaches Python as a
/// `PanicException` (which is not an `Exception` and escapes ordinary handlers).
pub fn guard<T>(f: impl FnOnce() -> Result<T, PyErr>) -> Result<T, PyErr> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in pytax (please report): {msg}"
            )))
        }
    }
}

pub fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

//! The library's errors, and panics, as the Python exception `MsphError`.

use crate::MsphError as PyMsphError;
use pyo3::PyErr;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// `err` as `MsphError(message)`.
pub fn to_py(err: impl std::fmt::Display) -> PyErr {
    PyMsphError::new_err(err.to_string())
}

/// Runs `f`, turning its error into `MsphError` and a panic (a bug in the library, never an
/// expected outcome) into `MsphError` naming it, so that no panic crosses into Python.
pub fn guarded<T, E: std::fmt::Display>(f: impl FnOnce() -> Result<T, E>) -> Result<T, PyErr> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(t)) => Ok(t),
        Ok(Err(e)) => Err(to_py(e)),
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(to_py(format!(
                "internal error in msph (please report it): {what}"
            )))
        }
    }
}

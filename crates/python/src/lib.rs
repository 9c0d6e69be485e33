//! The native part of the Python package `msph`: clouds from numpy arrays, the operator build,
//! the operators' CSR arrays for `scipy.sparse`, and the Krylov solvers.
//!
//! The Python layer (`python/msph/__init__.py`) wraps these in `scipy.sparse.csr_matrix` and
//! gives them their documented signatures; this crate does the work with the interpreter
//! released, and turns every error of the library, and any panic, into the Python exception
//! `msph.MsphError` carrying the library's message.

mod cloud;
mod errors;
mod export;
mod krylov;
mod operators;
mod options;

use pyo3::prelude::*;

pyo3::create_exception!(
    msph,
    MsphError,
    pyo3::exceptions::PyException,
    "An error of the msph library: bad input (naming the particle, the value and the fix), a \
     stencil that cannot be built, a solve that does not converge."
);

/// Meshless differential operators by the MSPH method (native part; use the package `msph`).
#[pymodule]
fn _msph(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("MsphError", m.py().get_type::<MsphError>())?;
    m.add_class::<cloud::Cloud>()?;
    m.add_class::<operators::Operators>()?;
    m.add_class::<export::CsrOwner>()?;
    m.add_function(wrap_pyfunction!(operators::build, m)?)?;
    m.add_function(wrap_pyfunction!(krylov::solve, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

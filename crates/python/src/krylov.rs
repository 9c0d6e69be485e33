//! `solve`: the library's preconditioned BiCGSTAB and GMRES on a CSR matrix given as numpy
//! arrays (native part of `msph.bicgstab` and `msph.gmres`).

use crate::errors::{guarded, to_py};
use msph::krylov::{bicgstab, gmres, Identity, Ilu0, Jacobi, KrylovOptions, Preconditioner};
use msph::sparse::{CsrMatrix, SparsityPattern};
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

fn indices(a: &PyReadonlyArray1<'_, i64>, what: &str) -> PyResult<Vec<usize>> {
    let s = a.as_slice().map_err(to_py)?;
    s.iter()
        .enumerate()
        .map(|(k, &i)| {
            usize::try_from(i).map_err(|_| to_py(format!("{what}[{k}] = {i} is negative")))
        })
        .collect()
}

/// Solves `A x = b` by `method` (`"bicgstab"` or `"gmres"`) with a `"jacobi"`, `"ilu0"` or
/// `"none"` preconditioner, from `x0`; returns `(x, stats)`.
#[pyfunction]
#[pyo3(signature = (
    method, indptr, indices_, data, shape, b, x0, *, preconditioner, rtol, atol, max_iter, restart
))]
#[allow(clippy::too_many_arguments)]
pub fn solve<'py>(
    py: Python<'py>,
    method: &str,
    indptr: PyReadonlyArray1<'_, i64>,
    indices_: PyReadonlyArray1<'_, i64>,
    data: PyReadonlyArray1<'_, f64>,
    shape: (usize, usize),
    b: PyReadonlyArray1<'_, f64>,
    x0: PyReadonlyArray1<'_, f64>,
    preconditioner: &str,
    rtol: f64,
    atol: f64,
    max_iter: usize,
    restart: usize,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
    if !matches!(method, "bicgstab" | "gmres") {
        return Err(to_py(format!(
            "unknown Krylov method {method:?}; accepted: bicgstab, gmres"
        )));
    }
    if !matches!(preconditioner, "jacobi" | "ilu0" | "none") {
        return Err(to_py(format!(
            "unknown preconditioner {preconditioner:?}; accepted: jacobi, ilu0, none"
        )));
    }
    let (row_ptr, col_idx) = (indices(&indptr, "indptr")?, indices(&indices_, "indices")?);
    let values = data.as_slice().map_err(to_py)?.to_vec();
    if values.len() != col_idx.len() {
        return Err(to_py(msph::MsphError::LengthMismatch {
            what: "CSR data against indices",
            expected: col_idx.len(),
            found: values.len(),
        }));
    }
    let pattern = SparsityPattern::new(shape.0, shape.1, row_ptr, col_idx).ok_or_else(|| {
        to_py(
            "the matrix's CSR arrays are not valid: indptr must rise from 0 to nnz with one \
             entry per row plus one, and each row's columns be sorted, unique and below the \
             number of columns (call A.sum_duplicates() first)",
        )
    })?;
    let a = CsrMatrix::new(Arc::new(pattern), values);
    let b = b.as_slice().map_err(to_py)?.to_vec();
    let mut x = x0.as_slice().map_err(to_py)?.to_vec();
    let opts = KrylovOptions::default()
        .rtol(rtol)
        .atol(atol)
        .max_iter(max_iter)
        .restart(restart);
    let stats = py.detach(|| {
        guarded(|| {
            let pre: Box<dyn Preconditioner> = match preconditioner {
                "jacobi" => Box::new(Jacobi::new(&a)?),
                "ilu0" => Box::new(Ilu0::new(&a)?),
                _ => Box::new(Identity),
            };
            match method {
                "bicgstab" => bicgstab(&a, &b, &mut x, &*pre, &opts),
                _ => gmres(&a, &b, &mut x, &*pre, &opts),
            }
        })
    })?;
    let d = PyDict::new(py);
    d.set_item("iterations", stats.iterations)?;
    d.set_item("matvecs", stats.matvecs)?;
    d.set_item(
        "preconditioner_applications",
        stats.preconditioner_applications,
    )?;
    d.set_item("residual_norm", stats.residual_norm)?;
    d.set_item("rhs_norm", stats.rhs_norm)?;
    d.set_item("restarts", stats.restarts)?;
    Ok((x.into_pyarray(py).into_any(), d))
}

//! CSR matrices as the numpy arrays `scipy.sparse.csr_matrix((data, indices, indptr), shape)`
//! takes.
//!
//! The values are not copied: the `data` array is a view of the library's weights, kept alive
//! by the Python object that owns them (a `CsrOwner`, or the `Operators` for a read-only view
//! of the build's own weights). The indices are `usize` in the library and int32 in scipy
//! (int64 past 2^31 - 1 entries or columns): that layout differs, so they are converted, in
//! parallel, into arrays of each matrix's own (a scipy matrix may sort or prune its indices in
//! place, which must not reach another matrix).

use msph::sparse::{CsrMatrix, SparsityPattern};
use numpy::ndarray::ArrayView1;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

/// A CSR matrix kept alive for the numpy view of its values.
#[pyclass(frozen, module = "msph._msph")]
pub struct CsrOwner {
    matrix: CsrMatrix,
}

/// The arrays `(data, indices, indptr, (nrows, ncols))`.
pub type Parts<'py> = (
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    (usize, usize),
);

/// `x` as int32 (or int64 when `wide`), converted in parallel without the interpreter.
fn index_array<'py>(py: Python<'py>, x: &[usize], wide: bool) -> Bound<'py, PyAny> {
    if wide {
        let v: Vec<i64> = py.detach(|| x.par_iter().map(|&i| i as i64).collect());
        v.into_pyarray(py).into_any()
    } else {
        let v: Vec<i32> = py.detach(|| x.par_iter().map(|&i| i as i32).collect());
        v.into_pyarray(py).into_any()
    }
}

/// The index arrays `(indices, indptr)` of a pattern.
fn pattern_arrays<'py>(
    py: Python<'py>,
    p: &SparsityPattern,
) -> (Bound<'py, PyAny>, Bound<'py, PyAny>) {
    let limit = i32::MAX as usize;
    let wide = p.nnz() > limit || p.ncols() > limit;
    (
        index_array(py, p.col_idx(), wide),
        index_array(py, p.row_ptr(), wide),
    )
}

/// A view of `values` owned by `owner`, writeable or not.
///
/// # Safety
/// `values` must live as long as `owner` and never be reallocated or read by Rust while the
/// view is writeable and alive.
unsafe fn view<'py>(
    values: &[f64],
    owner: Bound<'py, PyAny>,
    writeable: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let py = owner.py();
    // SAFETY: as the caller guarantees.
    let a = unsafe { PyArray1::borrow_from_array(&ArrayView1::from(values), owner) }.into_any();
    if !writeable {
        let kw = PyDict::new(py);
        kw.set_item("write", false)?;
        a.call_method("setflags", (), Some(&kw))?;
    }
    Ok(a)
}

/// The parts of `matrix`, moved into a `CsrOwner`: a writeable view of its values.
pub fn owned_parts(py: Python<'_>, matrix: CsrMatrix) -> PyResult<Parts<'_>> {
    let shape = (matrix.nrows(), matrix.ncols());
    let (indices, indptr) = pattern_arrays(py, matrix.pattern());
    let owner = Bound::new(py, CsrOwner { matrix })?;
    let values = owner.get().matrix.values();
    // SAFETY: the owner is frozen: its matrix is never mutated, reallocated or read again by
    // Rust; it lives as long as the array that references it.
    let data = unsafe { view(values, owner.clone().into_any(), true)? };
    Ok((data, indices, indptr, shape))
}

/// The parts of `values` on `pattern`, owned by `owner`: a read-only view (the owner keeps
/// using them).
///
/// # Safety
/// `values` must belong to `owner` and never be mutated or reallocated while it lives.
pub unsafe fn borrowed_parts<'py>(
    owner: Bound<'py, PyAny>,
    pattern: &SparsityPattern,
    values: &[f64],
) -> PyResult<Parts<'py>> {
    let py = owner.py();
    let (indices, indptr) = pattern_arrays(py, pattern);
    // SAFETY: as the caller guarantees; read-only, so Rust's shared borrows stay valid.
    let data = unsafe { view(values, owner, false)? };
    Ok((data, indices, indptr, (pattern.nrows(), pattern.ncols())))
}

//! `Cloud`: a cloud of particles in 1, 2 or 3 dimensions from numpy arrays.

use crate::errors::{guarded, to_py};
use msph::cloud::Cloud as RustCloud;
use msph::MsphError;
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

/// A cloud of one of the three dimensions.
#[derive(Clone, Debug)]
pub enum AnyCloud {
    /// 1D.
    D1(RustCloud<1>),
    /// 2D.
    D2(RustCloud<2>),
    /// 3D.
    D3(RustCloud<3>),
}

/// Runs `$body` with `$c` bound to the `Cloud<D>` inside an [`AnyCloud`] and `D` a constant.
#[macro_export]
macro_rules! with_cloud {
    ($any:expr, $c:ident, $body:expr) => {
        match $any {
            $crate::cloud::AnyCloud::D1($c) => $body,
            $crate::cloud::AnyCloud::D2($c) => $body,
            $crate::cloud::AnyCloud::D3($c) => $body,
        }
    };
}

/// The crate's error for a dimension other than 1, 2 or 3.
pub fn bad_dimension(d: usize) -> MsphError {
    MsphError::BadParameter {
        name: "dimension",
        value: d as f64,
        why: "clouds are 1D, 2D or 3D",
    }
}

/// The rows of a C-contiguous `(n, D)` array as points.
pub fn points<const D: usize>(a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; D]>> {
    let s = a.as_slice().map_err(to_py)?;
    Ok(s.chunks_exact(D)
        .map(|r| std::array::from_fn(|k| r[k]))
        .collect())
}

fn slice<'a>(a: &'a Option<PyReadonlyArray1<'_, f64>>) -> PyResult<Option<&'a [f64]>> {
    a.as_ref().map(|a| a.as_slice().map_err(to_py)).transpose()
}

fn make<const D: usize>(
    p: Vec<[f64; D]>,
    v: Option<&[f64]>,
    h: Option<&[f64]>,
) -> msph::Result<RustCloud<D>> {
    match (v, h) {
        (None, None) => RustCloud::from_positions(p),
        (v, h) => {
            let v = match v {
                Some(v) => v.to_vec(),
                None => estimated_volumes(&p)?,
            };
            let h = match h {
                Some(h) => h.to_vec(),
                None => RustCloud::from_positions(p.clone())?
                    .smoothing_lengths()
                    .to_vec(),
            };
            RustCloud::new(p, v, h)
        }
    }
}

/// The volumes of [`RustCloud::from_positions`] alone.
fn estimated_volumes<const D: usize>(p: &[[f64; D]]) -> msph::Result<Vec<f64>> {
    if D == 1 {
        Ok(RustCloud::from_positions(p.to_vec())?.volumes().to_vec())
    } else {
        msph::cloud::volumes_knn(p, msph::cloud::VOLUME_NEIGHBOURS[D - 1])
    }
}

/// A cloud of particles: positions, volumes `m/rho` and smoothing lengths (native part of
/// `msph.Cloud`).
#[pyclass(frozen, module = "msph._msph")]
pub struct Cloud {
    pub(crate) inner: AnyCloud,
}

#[pymethods]
impl Cloud {
    /// A cloud from C-contiguous float64 arrays: positions `(n, D)`, and optionally volumes
    /// `(n,)` and smoothing lengths `(n,)` (the library's estimates where absent).
    #[new]
    #[pyo3(signature = (positions, volumes=None, smoothing_lengths=None))]
    fn new(
        py: Python<'_>,
        positions: PyReadonlyArray2<'_, f64>,
        volumes: Option<PyReadonlyArray1<'_, f64>>,
        smoothing_lengths: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<Self> {
        let d = positions.shape()[1];
        let (v, h) = (slice(&volumes)?, slice(&smoothing_lengths)?);
        let inner = match d {
            1 => {
                let p = points::<1>(&positions)?;
                py.detach(|| guarded(|| make(p, v, h).map(AnyCloud::D1)))?
            }
            2 => {
                let p = points::<2>(&positions)?;
                py.detach(|| guarded(|| make(p, v, h).map(AnyCloud::D2)))?
            }
            3 => {
                let p = points::<3>(&positions)?;
                py.detach(|| guarded(|| make(p, v, h).map(AnyCloud::D3)))?
            }
            _ => return Err(to_py(bad_dimension(d))),
        };
        Ok(Self { inner })
    }

    /// The dimension D.
    #[getter]
    fn dim(&self) -> usize {
        with_cloud!(&self.inner, c, dim_of(c))
    }

    fn __len__(&self) -> usize {
        with_cloud!(&self.inner, c, c.len())
    }

    /// The positions, `(n, D)` (a copy).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (flat, d) = with_cloud!(
            &self.inner,
            c,
            (c.positions().as_flattened().to_vec(), dim_of(c))
        );
        let n = flat.len() / d;
        PyArray1::from_vec(py, flat).reshape([n, d])
    }

    /// The volumes `m/rho`, `(n,)` (a copy).
    #[getter]
    fn volumes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        with_cloud!(&self.inner, c, PyArray1::from_slice(py, c.volumes()))
    }

    /// The smoothing lengths, `(n,)` (a copy).
    #[getter]
    fn smoothing_lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        with_cloud!(
            &self.inner,
            c,
            PyArray1::from_slice(py, c.smoothing_lengths())
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "msph.Cloud({} particles in {}D)",
            self.__len__(),
            self.dim()
        )
    }
}

fn dim_of<const D: usize>(_: &RustCloud<D>) -> usize {
    D
}

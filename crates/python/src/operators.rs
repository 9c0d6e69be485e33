//! `build`: the operator build from a `Cloud` and the builder's options, and `Operators`, its
//! result: the operators' CSR arrays, the build summary and the per-stencil reports.

use crate::cloud::{AnyCloud, Cloud};
use crate::errors::{guarded, to_py};
use crate::export::{borrowed_parts, owned_parts, Parts};
use crate::options;
use msph::kernel::kernel_by_name;
use msph::neighbours::MirrorPlane;
use msph::operators::{Derivative, OperatorBuilder, Operators as RustOperators};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Operators of one of the three dimensions.
pub enum AnyOperators {
    /// 1D.
    D1(RustOperators<1>),
    /// 2D.
    D2(RustOperators<2>),
    /// 3D.
    D3(RustOperators<3>),
}

macro_rules! with_ops {
    ($any:expr, $o:ident, $body:expr) => {
        match $any {
            AnyOperators::D1($o) => $body,
            AnyOperators::D2($o) => $body,
            AnyOperators::D3($o) => $body,
        }
    };
}

/// The options of a build, parsed.
struct Options {
    requests: Vec<Derivative>,
    kernel: String,
    order: usize,
    system: msph::operators::MomentSystem,
    mirrors: Vec<MirrorPlane>,
    targets: Option<(Vec<f64>, usize, Vec<f64>)>,
    rule: Option<msph::support::SupportRule>,
    adaptive: Option<msph::operators::Adaptive>,
    pair: msph::neighbours::PairSmoothing,
    ill: msph::operators::IllConditioned,
    poor: msph::operators::PoorQuality,
    condition_limit: f64,
    quality_limit: f64,
    threads: Option<usize>,
}

fn build_at<const D: usize>(
    cloud: &msph::cloud::Cloud<D>,
    o: &Options,
) -> msph::Result<RustOperators<D>> {
    let kernel = kernel_by_name(&o.kernel).expect("checked by build");
    let target_points: Option<Vec<[f64; D]>> = o.targets.as_ref().map(|(flat, _, _)| {
        flat.chunks_exact(D)
            .map(|r| std::array::from_fn(|k| r[k]))
            .collect()
    });
    // `dyn Kernel` itself, not the box: one indirect call per kernel evaluation, not two.
    let mut b = OperatorBuilder::new(cloud, &*kernel)
        .order(o.order)
        .moment_system(o.system)
        .requests(o.requests.iter().copied())
        .adaptive(o.adaptive)
        .pair_smoothing(o.pair)
        .on_ill_conditioned(o.ill)
        .on_poor_quality(o.poor)
        .condition_limit(o.condition_limit)
        .quality_limit(o.quality_limit);
    for &m in &o.mirrors {
        b = b.mirror(m);
    }
    if let Some(r) = o.rule {
        b = b.support_rule(r);
    }
    if let Some(t) = o.threads {
        b = b.threads(t);
    }
    if let (Some(p), Some((_, _, h))) = (target_points.as_ref(), o.targets.as_ref()) {
        b = b.targets(p, h);
    }
    b.build()
}

/// Builds the MSPH operators of a cloud (native part of `msph.build_operators`, whose
/// docstring gives the options).
#[pyfunction]
#[pyo3(signature = (
    cloud, requests, *, kernel, order, moment_system, mirrors, targets, target_h, support_rule,
    adaptive, pair_smoothing, ill_conditioned, poor_quality, condition_limit, quality_limit,
    threads
))]
#[allow(clippy::too_many_arguments)]
pub fn build(
    py: Python<'_>,
    cloud: &Cloud,
    requests: Vec<String>,
    kernel: String,
    order: usize,
    moment_system: Option<Bound<'_, PyAny>>,
    mirrors: Vec<(usize, f64)>,
    targets: Option<PyReadonlyArray2<'_, f64>>,
    target_h: Option<PyReadonlyArray1<'_, f64>>,
    support_rule: Option<Bound<'_, PyAny>>,
    adaptive: Option<Bound<'_, PyAny>>,
    pair_smoothing: String,
    ill_conditioned: String,
    poor_quality: Option<String>,
    condition_limit: f64,
    quality_limit: f64,
    threads: Option<usize>,
) -> PyResult<Operators> {
    let dim = crate::with_cloud!(&cloud.inner, c, dim_of(c));
    if kernel_by_name(&kernel).is_none() {
        return Err(to_py(format!(
            "unknown kernel {kernel:?}; the kernels are gaussian, exponential, quartic and cubic"
        )));
    }
    let mut req = Vec::new();
    for r in &requests {
        req.extend(options::derivatives(r, dim)?);
    }
    let targets = match (targets, target_h) {
        (None, None) => None,
        (Some(t), Some(h)) => {
            let d = t.shape()[1];
            if d != dim {
                return Err(to_py(format!(
                    "targets have {d} coordinates, the cloud {dim}: give them shape (m, {dim})"
                )));
            }
            let flat = t.as_slice().map_err(to_py)?.to_vec();
            Some((flat, d, h.as_slice().map_err(to_py)?.to_vec()))
        }
        _ => {
            return Err(to_py(
                "targets and target_h go together: give the target points and one smoothing \
                 length per target",
            ))
        }
    };
    let o = Options {
        requests: req,
        kernel,
        order,
        system: options::moment_system(moment_system.as_ref(), dim)?,
        mirrors: mirrors
            .into_iter()
            .map(|(axis, position)| MirrorPlane::new(axis, position))
            .collect(),
        targets,
        rule: options::support_rule(support_rule.as_ref())?,
        adaptive: options::adaptive(adaptive.as_ref(), dim)?,
        pair: options::pair_smoothing(&pair_smoothing)?,
        ill: options::ill_conditioned(&ill_conditioned)?,
        poor: options::poor_quality(poor_quality.as_deref(), dim)?,
        condition_limit,
        quality_limit,
        threads,
    };
    for m in &o.mirrors {
        if m.axis >= dim {
            return Err(to_py(msph::MsphError::BadAxis { axis: m.axis, dim }));
        }
    }
    let inner = &cloud.inner;
    let ops = py.detach(|| {
        guarded(|| match inner {
            AnyCloud::D1(c) => build_at(c, &o).map(AnyOperators::D1),
            AnyCloud::D2(c) => build_at(c, &o).map(AnyOperators::D2),
            AnyCloud::D3(c) => build_at(c, &o).map(AnyOperators::D3),
        })
    })?;
    Ok(Operators { inner: ops, dim })
}

fn dim_of<const D: usize>(_: &msph::cloud::Cloud<D>) -> usize {
    D
}

/// The result of a build (native part of `msph.Operators`).
#[pyclass(frozen, module = "msph._msph")]
pub struct Operators {
    inner: AnyOperators,
    dim: usize,
}

#[pymethods]
impl Operators {
    /// The dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.dim
    }
    fn __len__(&self) -> usize {
        with_ops!(&self.inner, o, o.len())
    }
    /// The number of sources (real particles): the columns of the operators.
    #[getter]
    fn n_sources(&self) -> usize {
        with_ops!(&self.inner, o, o.n_sources())
    }
    /// The Taylor order requested.
    #[getter]
    fn order(&self) -> usize {
        with_ops!(&self.inner, o, o.order())
    }
    /// The number of ghosts (mirror images) in the extended cloud.
    #[getter]
    fn n_ghosts(&self) -> usize {
        with_ops!(&self.inner, o, o.ghosts().len())
    }
    /// The names of the outputs built.
    #[getter]
    fn derivatives(&self) -> Vec<String> {
        with_ops!(
            &self.inner,
            o,
            o.derivatives().map(options::derivative_name).collect()
        )
    }

    /// The read-only CSR parts of output `name` (no mirror planes): a view of the build's
    /// weights, not a copy.
    fn matrix_parts<'py>(slf: &Bound<'py, Self>, name: &str) -> PyResult<Parts<'py>> {
        let me = slf.get();
        let d = options::derivative(name, me.dim)?;
        with_ops!(&me.inner, o, {
            if !o.ghosts().is_empty() {
                // The library's message for a build with mirror planes.
                o.matrix(d).map_err(to_py)?;
            }
            let w = o.weights(d).map_err(to_py)?;
            // SAFETY: the weights belong to the frozen Operators, which never mutates them.
            unsafe { borrowed_parts(slf.clone().into_any(), o.pattern(), w) }
        })
    }

    /// The CSR parts and offset of output `name` for a field of the given parities (one per
    /// mirror plane): `(data, indices, indptr, shape, offset)`.
    fn operator_parts<'py>(
        &self,
        py: Python<'py>,
        name: &str,
        parities: Vec<Bound<'py, PyAny>>,
    ) -> PyResult<(Parts<'py>, Bound<'py, PyAny>)> {
        let d = options::derivative(name, self.dim)?;
        let p = parities
            .iter()
            .map(options::parity)
            .collect::<PyResult<Vec<_>>>()?;
        let op = py.detach(|| guarded(|| with_ops!(&self.inner, o, o.operator(d, &p))))?;
        let offset = op.offset.into_pyarray(py).into_any();
        Ok((owned_parts(py, op.matrix)?, offset))
    }

    /// The CSR parts of the raw weights of output `name` over the extended cloud (real
    /// particles, then ghosts): a copy.
    fn raw_parts<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Parts<'py>> {
        let d = options::derivative(name, self.dim)?;
        let m = py.detach(|| guarded(|| with_ops!(&self.inner, o, o.raw(d))))?;
        owned_parts(py, m)
    }

    /// The ghosts: `(source particle, mirror plane)` arrays.
    fn ghosts<'py>(&self, py: Python<'py>) -> (Bound<'py, PyAny>, Bound<'py, PyAny>) {
        let (s, p): (Vec<i64>, Vec<i64>) = with_ops!(
            &self.inner,
            o,
            o.ghosts()
                .iter()
                .map(|g| (g.source as i64, g.plane as i64))
                .unzip()
        );
        (s.into_pyarray(py).into_any(), p.into_pyarray(py).into_any())
    }

    /// The build summary as a dict.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = with_ops!(&self.inner, o, o.summary().clone());
        let d = PyDict::new(py);
        d.set_item("stencils", s.stencils)?;
        d.set_item("enlarged", s.enlarged)?;
        d.set_item("fell_back", s.fell_back)?;
        d.set_item("poor", s.poor)?;
        d.set_item("least_squares", s.least_squares)?;
        d.set_item("unfitted", s.unfitted)?;
        d.set_item("system", format!("{:?}", s.system))?;
        d.set_item("worst_quality", s.worst_quality)?;
        d.set_item("worst_condition", s.worst_condition)?;
        d.set_item("max_growth", s.max_growth)?;
        d.set_item("mean_neighbours", s.mean_neighbours)?;
        d.set_item("search_seconds", s.search_seconds)?;
        d.set_item("solve_seconds", s.solve_seconds)?;
        d.set_item("text", s.to_string())?;
        Ok(d)
    }

    /// The per-stencil reports as a dict of numpy arrays, one entry per row.
    fn reports<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = with_ops!(&self.inner, o, o.reports().to_vec());
        let d = PyDict::new(py);
        let ints = |f: &dyn Fn(&msph::operators::ParticleReport) -> usize| {
            r.iter().map(|p| f(p) as i64).collect::<Vec<i64>>()
        };
        let floats = |f: &dyn Fn(&msph::operators::ParticleReport) -> f64| {
            r.iter().map(f).collect::<Vec<f64>>()
        };
        let bools = |f: &dyn Fn(&msph::operators::ParticleReport) -> bool| {
            r.iter().map(f).collect::<Vec<bool>>()
        };
        d.set_item("neighbours", ints(&|p| p.neighbours).into_pyarray(py))?;
        d.set_item("order", ints(&|p| p.order).into_pyarray(py))?;
        d.set_item("condition", floats(&|p| p.condition).into_pyarray(py))?;
        d.set_item("quality", floats(&|p| p.quality).into_pyarray(py))?;
        d.set_item(
            "moment_residual",
            floats(&|p| p.moment_residual).into_pyarray(py),
        )?;
        d.set_item("growth", floats(&|p| p.growth).into_pyarray(py))?;
        d.set_item("h", floats(&|p| p.h).into_pyarray(py))?;
        d.set_item("poor", bools(&|p| p.poor).into_pyarray(py))?;
        d.set_item("first_moment", floats(&|p| p.first_moment).into_pyarray(py))?;
        d.set_item("third_moment", floats(&|p| p.third_moment).into_pyarray(py))?;
        d.set_item(
            "least_squares",
            bools(&|p| p.least_squares).into_pyarray(py),
        )?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "msph.Operators({} rows x {} sources in {}D, order {}: {})",
            self.__len__(),
            self.n_sources(),
            self.dim,
            self.order(),
            self.derivatives().join(", ")
        )
    }
}

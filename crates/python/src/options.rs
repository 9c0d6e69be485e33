//! The builder's options as Python gives them (names, tuples), parsed into the library's types.
//! Every unknown name is an `MsphError` listing the names accepted.

use crate::errors::to_py;
use msph::neighbours::{PairSmoothing, Parity};
use msph::operators::{Adaptive, Derivative, IllConditioned, MomentSystem, PoorQuality};
use msph::support::SupportRule;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyTuple};

const AXES: [char; 3] = ['x', 'y', 'z'];

fn unknown(what: &str, found: &str, accepted: &str) -> PyErr {
    to_py(format!("unknown {what} {found:?}; accepted: {accepted}"))
}

/// The derivatives a name asks for in `dim` dimensions: `value`, `dx`, `dy`, `dz`, `dxx`,
/// `dxy`, ... `dzz`, `laplacian`, or `gradient` (the `dim` first derivatives). An axis beyond
/// the dimension is the library's `BadAxis` error, raised by the build.
pub fn derivatives(name: &str, dim: usize) -> PyResult<Vec<Derivative>> {
    let axis = |c: char| AXES.iter().position(|&a| a == c);
    let chars: Vec<char> = name.chars().collect();
    let d = match (name, chars.as_slice()) {
        ("value", _) => Derivative::Value,
        ("laplacian", _) => Derivative::Laplacian,
        ("gradient", _) => return Ok((0..dim).map(Derivative::D).collect()),
        (_, ['d', a]) if axis(*a).is_some() => Derivative::D(axis(*a).unwrap_or(0)),
        (_, ['d', a, b]) if axis(*a).is_some() && axis(*b).is_some() => {
            Derivative::D2(axis(*a).unwrap_or(0), axis(*b).unwrap_or(0))
        }
        _ => {
            return Err(unknown(
                "derivative",
                name,
                "value, dx, dy, dz, dxx, dxy, dxz, dyy, dyz, dzz, laplacian, gradient",
            ))
        }
    };
    Ok(vec![d])
}

/// The name of a derivative, as [`derivatives`] reads it (second derivatives with the lower
/// axis first).
pub fn derivative_name(d: Derivative) -> String {
    match d {
        Derivative::Value => "value".into(),
        Derivative::Laplacian => "laplacian".into(),
        Derivative::Partial(m) => {
            let axes: String = (0..3)
                .flat_map(|a| std::iter::repeat_n(AXES[a], m[a] as usize))
                .collect();
            format!("d{axes}")
        }
        Derivative::D(a) => format!("d{}", AXES.get(a).copied().unwrap_or('?')),
        Derivative::D2(a, b) => {
            let (a, b) = (a.min(b), a.max(b));
            format!(
                "d{}{}",
                AXES.get(a).copied().unwrap_or('?'),
                AXES.get(b).copied().unwrap_or('?')
            )
        }
    }
}

/// One derivative by name (not `gradient`).
pub fn derivative(name: &str, dim: usize) -> PyResult<Derivative> {
    match derivatives(name, dim)?.as_slice() {
        [d] if name != "gradient" => Ok(*d),
        _ => Err(to_py(format!(
            "{name:?} names several operators; ask for one of them (dx, dy, ...)"
        ))),
    }
}

/// A field's parity across one mirror plane: `"even"`, `"odd"`, or a number `b`, the value the
/// field is held at on the plane (odd about `b`).
pub fn parity(p: &Bound<'_, PyAny>) -> PyResult<Parity> {
    if let Ok(s) = p.extract::<String>() {
        return match s.as_str() {
            "even" => Ok(Parity::Even),
            "odd" => Ok(Parity::Odd),
            _ => Err(unknown(
                "parity",
                &s,
                "\"even\", \"odd\", or a number b (odd about the value b)",
            )),
        };
    }
    if p.is_instance_of::<PyBool>() {
        return Err(to_py(
            "a parity is \"even\", \"odd\" or a number, not a bool",
        ));
    }
    p.extract::<f64>().map(Parity::OddAbout).map_err(|_| {
        to_py(format!(
            "a parity is \"even\", \"odd\" or a number b (odd about the value b); found {p}"
        ))
    })
}

/// A tuple's name and its numbers (a bare string: the name alone).
fn named(spec: &Bound<'_, PyAny>) -> PyResult<(String, Vec<f64>)> {
    if let Ok(s) = spec.extract::<String>() {
        return Ok((s, Vec::new()));
    }
    let t = spec.cast::<PyTuple>().map_err(|_| {
        to_py(format!(
            "expected a name or a tuple (name, numbers...), found {spec}"
        ))
    })?;
    let name: String = t
        .get_item(0)?
        .extract()
        .map_err(|_| to_py(format!("the first entry of {spec} must be a name")))?;
    let mut nums = Vec::new();
    for k in 1..t.len() {
        nums.push(
            t.get_item(k)?
                .extract::<f64>()
                .map_err(|_| to_py(format!("entry {k} of {spec} must be a number")))?,
        );
    }
    Ok((name, nums))
}

fn arity(name: &str, nums: &[f64], n: usize) -> PyResult<()> {
    if nums.len() == n {
        Ok(())
    } else {
        Err(to_py(format!(
            "{name} takes {n} number(s), found {}",
            nums.len()
        )))
    }
}

/// The moment system: `"kernel"`, `"least_squares"`, `"boundary_fit"` or
/// `("boundary_fit", first_moment)`, `"truncation_fit"` (the dimension's defaults) or
/// `("truncation_fit", first_moment, third_moment, layer)`; `None`: the dimension's default.
pub fn moment_system(spec: Option<&Bound<'_, PyAny>>, dim: usize) -> PyResult<MomentSystem> {
    let Some(spec) = spec else {
        return Ok(MomentSystem::default_for(dim));
    };
    let (name, n) = named(spec)?;
    match (name.as_str(), n.len()) {
        ("kernel", 0) => Ok(MomentSystem::Kernel),
        ("least_squares", 0) => Ok(MomentSystem::LeastSquares),
        ("boundary_fit", 0) => Ok(MomentSystem::BoundaryFit {
            first_moment: MomentSystem::TRUNCATED,
        }),
        ("boundary_fit", _) => {
            arity(&name, &n, 1)?;
            Ok(MomentSystem::BoundaryFit { first_moment: n[0] })
        }
        ("truncation_fit", 0) => Ok(match MomentSystem::default_for(dim.max(2)) {
            s @ MomentSystem::TruncationFit { .. } => s,
            _ => MomentSystem::TruncationFit {
                first_moment: MomentSystem::TRUNCATED,
                third_moment: MomentSystem::THIRD_MOMENT,
                layer: f64::INFINITY,
            },
        }),
        ("truncation_fit", _) => {
            arity(&name, &n, 3)?;
            Ok(MomentSystem::TruncationFit {
                first_moment: n[0],
                third_moment: n[1],
                layer: n[2],
            })
        }
        _ => Err(unknown(
            "moment system",
            &name,
            "\"kernel\", \"least_squares\", \"boundary_fit\", (\"boundary_fit\", first_moment), \
             \"truncation_fit\", (\"truncation_fit\", first_moment, third_moment, layer)",
        )),
    }
}

/// The support rule: `"given"`, `("radius", r)`, `("spacing_1d", c)`,
/// `("neighbour_count", k, margin)`, `("at_least", k, margin)`; `None`: the default.
pub fn support_rule(spec: Option<&Bound<'_, PyAny>>) -> PyResult<Option<SupportRule>> {
    let Some(spec) = spec else { return Ok(None) };
    let (name, n) = named(spec)?;
    let count = |x: f64| -> PyResult<usize> {
        if x >= 0.0 && x.fract() == 0.0 && x < 1e9 {
            Ok(x as usize)
        } else {
            Err(to_py(format!(
                "{name}: the neighbour count must be a whole number, found {x}"
            )))
        }
    };
    let rule = match name.as_str() {
        "given" => {
            arity(&name, &n, 0)?;
            SupportRule::Given
        }
        "radius" => {
            arity(&name, &n, 1)?;
            SupportRule::Radius(n[0])
        }
        "spacing_1d" => {
            arity(&name, &n, 1)?;
            SupportRule::Spacing1d { c: n[0] }
        }
        "neighbour_count" => {
            arity(&name, &n, 2)?;
            SupportRule::NeighbourCount {
                k: count(n[0])?,
                margin: n[1],
            }
        }
        "at_least" => {
            arity(&name, &n, 2)?;
            SupportRule::AtLeast {
                k: count(n[0])?,
                margin: n[1],
            }
        }
        _ => {
            return Err(unknown(
                "support rule",
                &name,
                "\"given\", (\"radius\", r), (\"spacing_1d\", c), (\"neighbour_count\", k, \
                 margin), (\"at_least\", k, margin)",
            ))
        }
    };
    Ok(Some(rule))
}

/// The adaptive enlargement: `True` (the dimension's default), `False` / `None` (off), or
/// `(growth, max_growth)`.
pub fn adaptive(spec: Option<&Bound<'_, PyAny>>, dim: usize) -> PyResult<Option<Adaptive>> {
    let Some(spec) = spec else { return Ok(None) };
    if let Ok(b) = spec.extract::<bool>() {
        return Ok(if b { Adaptive::default_for(dim) } else { None });
    }
    let (g, m): (f64, f64) = spec.extract().map_err(|_| {
        to_py(format!(
            "adaptive is True, False or (growth, max_growth), found {spec}"
        ))
    })?;
    Ok(Some(Adaptive::new(g, m)))
}

/// `"gather"`, `"scatter"` or `"mean"`.
pub fn pair_smoothing(name: &str) -> PyResult<PairSmoothing> {
    match name {
        "gather" => Ok(PairSmoothing::Gather),
        "scatter" => Ok(PairSmoothing::Scatter),
        "mean" => Ok(PairSmoothing::Mean),
        _ => Err(unknown("pair smoothing", name, "gather, scatter, mean")),
    }
}

/// `"error"` or `"fall_back"`.
pub fn ill_conditioned(name: &str) -> PyResult<IllConditioned> {
    match name {
        "error" => Ok(IllConditioned::Error),
        "fall_back" => Ok(IllConditioned::FallBack),
        _ => Err(unknown("ill-conditioned policy", name, "error, fall_back")),
    }
}

/// `"report"` or `"error"`; `None`: the dimension's default.
pub fn poor_quality(name: Option<&str>, dim: usize) -> PyResult<PoorQuality> {
    match name {
        None => Ok(PoorQuality::default_for(dim)),
        Some("report") => Ok(PoorQuality::Report),
        Some("error") => Ok(PoorQuality::Error),
        Some(s) => Err(unknown("poor-quality policy", s, "report, error")),
    }
}

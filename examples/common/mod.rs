//! Shared by the examples and by `tests/convergence_2d3d.rs` and `tests/problems.rs` (included
//! with `#[path]`): the operator-error measurement on the sample clouds of `msph::validation`, and
//! the problem set-ups: [`clouds`] (the PDE examples' clouds by name, and their audit rows),
//! [`heat`] (the plate's ODE system and exact solutions), [`bar`] (the elastic bar and its
//! front analysis). Dirichlet elimination is `msph::boundary::Dirichlet`.
#![allow(dead_code)]

pub mod bar;
pub mod clouds;
pub mod heat;

use msph::prelude::*;
use msph::validation::{unit_box, CloudKind, TestFunction};
use serde_json::{json, Value as Json};
use std::time::Instant;

/// `f = sin 2x cos 3y exp(z / 2)` (the missing coordinates zero), its gradient and Laplacian:
/// the scattered-cloud examples' test field.
pub fn field<const D: usize>(x: &[f64; D]) -> (f64, [f64; 3], f64) {
    let c = |a: usize| if a < D { x[a] } else { 0.0 };
    let (sx, cx) = (2.0 * c(0)).sin_cos();
    let (sy, cy) = (3.0 * c(1)).sin_cos();
    let e = (c(2) / 2.0).exp();
    let f = sx * cy * e;
    let lap = (-4.0 - if D > 1 { 9.0 } else { 0.0 } + if D > 2 { 0.25 } else { 0.0 }) * f;
    (f, [2.0 * cx * cy * e, -3.0 * sx * sy * e, 0.5 * f], lap)
}

/// The max and volume-weighted L2 (RMS) norms of an error over a set of particles.
#[derive(Clone, Copy, Debug, Default)]
pub struct Norms {
    pub max: f64,
    pub l2: f64,
}

impl Norms {
    pub fn of(err: &[f64], vol: &[f64], mask: &[bool]) -> Self {
        let (mut m, mut s, mut w) = (0.0f64, 0.0, 0.0);
        for ((e, v), &k) in err.iter().zip(vol).zip(mask) {
            if k {
                m = m.max(e.abs());
                s += v * e * e;
                w += v;
            }
        }
        Self {
            max: m,
            l2: if w > 0.0 { (s / w).sqrt() } else { 0.0 },
        }
    }
    pub fn json(&self) -> Json {
        json!({"max": self.max, "l2": self.l2})
    }
}

/// Errors of one output on the interior (full support) and near-boundary (truncated support)
/// particles.
#[derive(Clone, Copy, Debug, Default)]
pub struct Split {
    pub interior: Norms,
    pub boundary: Norms,
}

/// One row of a convergence table.
#[derive(Clone, Debug)]
pub struct Row {
    pub per_axis: usize,
    pub particles: usize,
    pub spacing: f64,
    pub interior_particles: usize,
    pub value: Split,
    pub gradient: Split,
    pub laplacian: Split,
    pub build_seconds: f64,
    pub nnz: usize,
}

pub const OUTPUTS: [&str; 3] = ["value", "gradient", "laplacian"];

impl Row {
    pub fn output(&self, k: usize) -> Split {
        [self.value, self.gradient, self.laplacian][k]
    }
}

/// The clouds of the studies: uniform, jittered by 0.4 spacings, graded with ratio 3.
pub fn kinds() -> [CloudKind; 3] {
    [
        CloudKind::Uniform,
        CloudKind::Jittered {
            amplitude: 0.4,
            seed: 12345,
        },
        CloudKind::Graded { strength: 0.5 },
    ]
}

/// A cloud kind of [`kinds`] by its command-line name: `uniform`, `jittered` or `graded`.
pub fn kind_by_name(s: &str) -> std::result::Result<CloudKind, String> {
    let [uniform, jittered, graded] = kinds();
    match s {
        "uniform" => Ok(uniform),
        "jittered" => Ok(jittered),
        "graded" => Ok(graded),
        _ => Err(format!(
            "unknown cloud kind {s}: uniform, jittered or graded"
        )),
    }
}

/// The smoothing-length factor `c` of `h = c d_{2D}` used in `D` dimensions.
pub fn h_factor(dim: usize) -> f64 {
    if dim >= 3 {
        1.6
    } else {
        1.5
    }
}

/// Builds the order-2 operators (value, gradient, Laplacian) on `n^D` particles of `kind` and
/// measures their errors on [`TestFunction`]. A particle is interior when its support
/// (radius `2 h_i`) lies inside the box.
pub fn measure<const D: usize>(n: usize, kind: CloudKind) -> msph::Result<Row> {
    let bc = unit_box::<D>(n, kind)?;
    let cloud = bc.cloud(h_factor(D))?;
    let t = Instant::now();
    let mut reqs = vec![Derivative::Value, Derivative::Laplacian];
    reqs.extend((0..D).map(Derivative::D));
    let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .requests(reqs)
        .build()?;
    let build_seconds = t.elapsed().as_secs_f64();
    let f = TestFunction;
    let p = &bc.positions;
    let u: Vec<f64> = p.iter().map(|x| f.value(x)).collect();
    let support = GaussianPolynomial.support();
    let dist = bc.boundary_distance();
    let interior: Vec<bool> = dist
        .iter()
        .zip(cloud.smoothing_lengths())
        .map(|(d, h)| *d >= support * h)
        .collect();
    let near: Vec<bool> = interior.iter().map(|b| !b).collect();
    let vol = &bc.volumes;
    let split = |e: &[f64]| Split {
        interior: Norms::of(e, vol, &interior),
        boundary: Norms::of(e, vol, &near),
    };
    let value_err: Vec<f64> = ops
        .matrix(Derivative::Value)?
        .mul_vec(&u)
        .iter()
        .zip(&u)
        .map(|(a, b)| a - b)
        .collect();
    // Gradient error: the Euclidean norm of the error vector at each particle.
    let mut g2 = vec![0.0; u.len()];
    for a in 0..D {
        let g = ops.matrix(Derivative::D(a))?.mul_vec(&u);
        for (i, x) in p.iter().enumerate() {
            g2[i] += (g[i] - f.derivative(x, a)).powi(2);
        }
    }
    let grad_err: Vec<f64> = g2.iter().map(|v| v.sqrt()).collect();
    let lap_err: Vec<f64> = ops
        .matrix(Derivative::Laplacian)?
        .mul_vec(&u)
        .iter()
        .zip(p)
        .map(|(a, x)| a - f.laplacian(x))
        .collect();
    Ok(Row {
        per_axis: n,
        particles: bc.len(),
        spacing: bc.spacing,
        interior_particles: interior.iter().filter(|&&b| b).count(),
        value: split(&value_err),
        gradient: split(&grad_err),
        laplacian: split(&lap_err),
        build_seconds,
        nnz: ops.pattern().nnz(),
    })
}

/// Measured orders (least-squares slopes) for output `k` over `rows`:
/// (interior max, interior L2, boundary max, boundary L2).
pub fn orders(rows: &[Row], k: usize) -> [f64; 4] {
    let h: Vec<f64> = rows.iter().map(|r| r.spacing).collect();
    let pick = |g: &dyn Fn(&Split) -> f64| -> f64 {
        let e: Vec<f64> = rows.iter().map(|r| g(&r.output(k))).collect();
        msph::validation::fitted_order(&h, &e)
    };
    [
        pick(&|s| s.interior.max),
        pick(&|s| s.interior.l2),
        pick(&|s| s.boundary.max),
        pick(&|s| s.boundary.l2),
    ]
}

/// Orders from the last two sizes only (the least asymptotic-range bias), same layout as
/// [`orders`].
pub fn last_pair_orders(rows: &[Row], k: usize) -> [f64; 4] {
    if rows.len() < 2 {
        return [f64::NAN; 4];
    }
    orders(&rows[rows.len() - 2..], k)
}

/// The predicted orders (interior, boundary) of output `k` on a cloud kind, with the reason.
pub fn predicted(kind: &CloudKind, k: usize) -> (f64, f64) {
    // A second-order MSPH estimate of a derivative of degree m reproduces quadratics; its error
    // is the cubic Taylor remainder, O(h^3), divided by h^m: 3, 2, 1 for value, gradient,
    // Laplacian. Where the stencil is symmetric (uniform interior), the odd moments of the even
    // weights (value, Laplacian) vanish and the next term, O(h^4) / h^m, leads: 4, -, 2. A
    // smooth grading keeps the asymmetry O(h), which costs one power back: the same 4, 2, 2.
    // Truncated supports near the boundary are one-sided: 3, 2, 1. The default Laplacian of a
    // 2D or 3D build is the positive stencil (msph::operators::Stability) wherever the moment
    // system's has negative weights: it reproduces the cubics where a positive stencil can,
    // which gives the jittered interior its second order (and lifts the boundary rows of the
    // lattices towards it, which the predicted 1 and its window of one order above allow).
    let boundary = [3.0, 2.0, 1.0][k];
    let interior = match kind {
        CloudKind::Jittered { .. } => [3.0, 2.0, 2.0][k],
        _ => [4.0, 2.0, 2.0][k],
    };
    (interior, boundary)
}

pub fn row_json(r: &Row) -> Json {
    let s = |x: &Split| json!({"interior": x.interior.json(), "boundary": x.boundary.json()});
    json!({
        "per_axis": r.per_axis, "particles": r.particles, "spacing": r.spacing,
        "interior_particles": r.interior_particles, "nnz": r.nnz,
        "build_seconds": r.build_seconds,
        "value": s(&r.value), "gradient": s(&r.gradient), "laplacian": s(&r.laplacian),
    })
}

/// Runs an example's body: an error is printed once, in its `Display` form with the option or
/// path it names, and the process exits with status 1 (a `main` returning `Result` would print
/// the `Debug` form).
pub fn exit_on_error(result: Result<(), Box<dyn std::error::Error>>) -> std::process::ExitCode {
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// Refuses an empty list of sizes, or a size below `min`, naming the option: a convergence
/// order needs at least two sizes, and a cloud at least `min` particles per axis.
pub fn check_sizes(
    option: &str,
    sizes: &[usize],
    min: usize,
    at_least: usize,
) -> Result<(), String> {
    if sizes.len() < at_least {
        return Err(format!(
            "{option} gives {} size(s); at least {at_least} are needed",
            sizes.len()
        ));
    }
    if let Some(&n) = sizes.iter().find(|&&n| n < min) {
        return Err(format!(
            "{option}: the size {n} is below the smallest usable, {min}"
        ));
    }
    Ok(())
}

//! The sparse audit at scale: the rightmost eigenvalues of the Dirichlet interior block of the
//! order-2 MSPH Laplacian (2D and 3D unit box) by shift-invert Arnoldi on its sparse LU
//! ([`msph::audit::rightmost_eigenvalues`]), the spectral radius by Arnoldi on the matrix
//! ([`msph::audit::spectral_radius`]), their error bounds and times, optionally against the
//! dense audit and the matrix-free Arnoldi of [`msph::audit::audit_fn`].
//!
//! ```text
//! cargo run --release --example audit_scaling -- --dim 2 --per-axis 41,101,201,318
//! cargo run --release --example audit_scaling -- --dim 3 --per-axis 24,48 --clouds jittered
//! cargo run --release --example audit_scaling -- --per-axis 41,57 --clouds graded --dense
//! cargo run --release --example audit_scaling -- --per-axis 41 --inject 5,30 --dense
//! ```
//! `--inject re,im` appends two unknowns carrying the eigenvalues `re +- i im`, coupled
//! one-way to the Laplacian (block upper triangular: the spectrum is the union), a known
//! growing mode. `--matrix-free` also runs the Arnoldi of `audit_fn` on the matrix itself.
//! Prints one line per case (`--json`: one object).
//!
//! Measured (2 cores shared with other builds, so times are upper bounds): against the dense
//! audit (`--per-axis 41,57 --clouds graded,random,jittered --dense`, 1521 and 3025 unknowns)
//! the abscissa agrees to 9e-14..3.5e-10 (relative at most 1.2e-14), within its bound plus
//! the dense solve's round-off, the radius to relative 3e-11; 0.15-1.3 s against 2-23 s dense.
//! Jittered 2D: 9801 unknowns 26 s, 39 601 unknowns 57-187 s, 99 856 unknowns 257 s
//! (abscissa -19.7377, bound 3e-11, -2 pi^2 = -19.7392; radius 2.54e5 in 4.8 s); jittered
//! 3D, 24 per axis (10 648 unknowns): 257 s (abscissa +0.2136, a growing mode, bound 2e-13):
//! the LU's fill, not the iteration, dominates in 3D.

mod common;
#[path = "common/wave.rs"]
mod wave;

use clap::Parser;
use msph::audit::{
    audit, audit_fn, rightmost_eigenvalues, spectral_radius, AuditMode, AuditOptions,
    RightmostOptions,
};
use msph::boundary::Dirichlet;
use msph::prelude::{Derivative, GaussianPolynomial, OperatorBuilder};
use msph::sparse::{CsrMatrix, SparsityPattern};
use msph::validation::unit_box;
use serde_json::{json, Value as Json};
use std::sync::Arc;
use std::time::Instant;

#[derive(Parser)]
#[command(about = "The sparse spectral audit of a Dirichlet Laplacian at 1e3-1e5 unknowns")]
struct Args {
    /// Dimension: 2 or 3.
    #[arg(long, default_value_t = 2)]
    dim: usize,
    /// Particles per axis.
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec![41, 101, 201])]
    per_axis: Vec<usize>,
    /// Cloud kinds: uniform, jittered, graded, random (2D: `(n - 2)^2` random interior points), wave (2D: the walled acoustic wave of `wave_audit`, collocated pair, instead of the Laplacian).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = vec!["jittered".to_string()])]
    clouds: Vec<String>,
    /// Also the dense audit (slow: about 2 minutes at 4000 unknowns).
    #[arg(long)]
    dense: bool,
    /// Also the matrix-free Arnoldi on the matrix (`audit_fn`, iterative).
    #[arg(long)]
    matrix_free: bool,
    /// Append the eigenvalues `re +- i im` (module docs).
    #[arg(long, value_delimiter = ',', num_args = 2)]
    inject: Option<Vec<f64>>,
    /// Eigenvalues wanted nearest the shift.
    #[arg(long, default_value_t = 12)]
    count: usize,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// The interior block of the Laplacian on `kind` with `n` per axis.
fn laplacian(dim: usize, n: usize, kind: &str) -> Result<CsrMatrix, Box<dyn std::error::Error>> {
    if kind == "random" && dim == 2 {
        return random_laplacian(n);
    }
    if kind == "wave" && dim == 2 {
        return Ok(wave::wave::<2>(n, wave::Pair::Collocated, 0.0).0);
    }
    let kind = common::kind_by_name(kind)?;
    let (lap, held) = match dim {
        2 => {
            let bc = unit_box::<2>(n, kind)?;
            let cloud = bc.cloud(common::h_factor(2))?;
            let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
                .request(Derivative::Laplacian)
                .build()?;
            (ops.matrix(Derivative::Laplacian)?, bc.on_boundary)
        }
        3 => {
            let bc = unit_box::<3>(n, kind)?;
            let cloud = bc.cloud(common::h_factor(3))?;
            let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
                .request(Derivative::Laplacian)
                .build()?;
            (ops.matrix(Derivative::Laplacian)?, bc.on_boundary)
        }
        _ => return Err(format!("--dim {dim}: 2 or 3").into()),
    };
    Ok(Dirichlet::new(&lap, &held)?.into_matrix())
}

/// The interior block on `(n - 2)^2` uniformly random points in the unit square and `4 (n -
/// 1)` points on its edges at spacing `1 / (n - 1)` (held), with `Cloud::from_positions`.
fn random_laplacian(n: usize) -> Result<CsrMatrix, Box<dyn std::error::Error>> {
    let m = n - 1;
    let s = 1.0 / m as f64;
    let mut pos: Vec<[f64; 2]> = (0..m)
        .flat_map(|k| {
            let t = k as f64 * s;
            [[t, 0.0], [1.0, t], [1.0 - t, 1.0], [0.0, 1.0 - t]]
        })
        .collect();
    let held = pos.len();
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..(n - 2) * (n - 2) {
        pos.push([uniform(), uniform()]);
    }
    let on_boundary: Vec<bool> = (0..pos.len()).map(|i| i < held).collect();
    let cloud = msph::cloud::Cloud::from_positions(pos)?;
    let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .request(Derivative::Laplacian)
        .build()?;
    let lap = ops.matrix(Derivative::Laplacian)?;
    Ok(Dirichlet::new(&lap, &on_boundary)?.into_matrix())
}

/// `[[a, c], [0, B]]` with `B = [[re, im], [-im, re]]` and `c` coupling the last two unknowns
/// into every 97th row of `a`.
fn inject(a: &CsrMatrix, re: f64, im: f64) -> CsrMatrix {
    let n = a.nrows();
    let (mut rows, mut values) = (Vec::new(), Vec::new());
    for i in 0..n {
        let (c, w) = a.row(i);
        let mut r = c.to_vec();
        values.extend_from_slice(w);
        if i % 97 == 0 {
            r.extend([n, n + 1]);
            values.extend([1.0, -1.0]);
        }
        rows.push(r);
    }
    rows.push(vec![n, n + 1]);
    values.extend([re, im]);
    rows.push(vec![n, n + 1]);
    values.extend([-im, re]);
    let p = SparsityPattern::from_rows(n + 2, rows).expect("sorted rows");
    CsrMatrix::new(Arc::new(p), values)
}

fn case(args: &Args, n: usize, kind: &str) -> Result<Json, Box<dyn std::error::Error>> {
    let mut a = laplacian(args.dim, n, kind)?;
    if let Some(z) = &args.inject {
        a = inject(&a, z[0], z[1]);
    }
    let t = Instant::now();
    let r = rightmost_eigenvalues(&a, &RightmostOptions::default().count(args.count))?;
    let rightmost_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let rad = spectral_radius(&a, &RightmostOptions::default())?;
    let radius_s = t.elapsed().as_secs_f64();
    let mut row = json!({
        "dim": args.dim, "cloud": kind, "per_axis": n, "unknowns": a.nrows(),
        "nnz": a.values().len(),
        "spectral_abscissa": r.spectral_abscissa, "rightmost_imag": r.rightmost_imag,
        "abscissa_bound": r.abscissa_bound,
        "residual": r.eigenvalues[0].residual, "condition": r.eigenvalues[0].condition,
        "certified": r.certified(), "certified_above": r.certified_above,
        "upper_bound": r.abscissa_upper_bound(),
        "shift": r.shift, "numerical_abscissa": r.numerical_abscissa,
        "imag_bound": r.imag_bound, "covered_radius": r.covered_radius,
        "converged": r.converged, "solves": r.solves, "restarts": r.restarts,
        "rightmost_s": rightmost_s,
        "spectral_radius": rad.spectral_radius, "radius_bound": rad.eigenvalue.bound,
        "radius_converged": rad.converged, "radius_matvecs": rad.matvecs, "radius_s": radius_s,
        "continuous": -(args.dim as f64) * std::f64::consts::PI.powi(2),
    });
    if args.matrix_free {
        let t = Instant::now();
        let mut apply = |x: &[f64], y: &mut [f64]| a.mul_vec_into(x, y);
        let opts = AuditOptions::default().mode(AuditMode::Iterative);
        let f = audit_fn(a.nrows(), &mut apply, None, &opts)?;
        row["matrix_free"] = json!({
            "spectral_abscissa": f.spectral_abscissa, "residual": f.spectral_residual,
            "converged": f.converged, "s": t.elapsed().as_secs_f64(),
        });
    }
    if args.dense {
        let t = Instant::now();
        let d = audit(&a, &AuditOptions::default().mode(AuditMode::Dense))?;
        row["dense"] = json!({
            "spectral_abscissa": d.spectral_abscissa, "rightmost_imag": d.rightmost_imag,
            "spectral_radius": d.spectral_radius, "s": t.elapsed().as_secs_f64(),
            "abscissa_error": (r.spectral_abscissa - d.spectral_abscissa).abs(),
            "radius_error": (rad.spectral_radius - d.spectral_radius).abs(),
        });
    }
    Ok(row)
}

fn main() -> std::process::ExitCode {
    common::exit_on_error(run(Args::parse()))
}

fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let mut rows = Vec::new();
    for kind in &args.clouds {
        for &n in &args.per_axis {
            let r = case(&args, n, kind)?;
            if !args.json {
                println!("{r}");
            }
            rows.push(r);
        }
    }
    if args.json {
        println!("{}", json!({ "rows": rows }));
    }
    Ok(())
}

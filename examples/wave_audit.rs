//! The stability audit ([`msph::audit`]) of the acoustic wave in the unit square and cube with
//! rigid walls on jittered clouds, dense and iterative, for the collocated MSPH pair and the
//! energy-consistent pair, with and without the order-4 hyperviscosity
//! ([`msph::derived::hyperviscosity`]).
//!
//! ```text
//! cargo run --release --example wave_audit -- --n2 14 40 --n3 6 14
//! ```
//! Prints one line per case: dimension, particles per axis, unknowns, pair, eps_0, path
//! (dense/iterative), spectral abscissa with its residual, numerical abscissa in the energy
//! norm with its residual, spectral radius (estimate), seconds.
//!
//! Measured with the command above (2 cores, loaded): the collocated pair grows on every cloud
//! (2D, 40 per axis, 4800 unknowns, iterative: `alpha = 0.62` with residual 9e-9, `omega_W` 13.2;
//! with the hyperviscosity 0.52), the energy-consistent pair does not (`omega_W` 6e-15 by
//! Lanczos; with the hyperviscosity -1.5e-6 in 2D and -4.5e-14 in 3D, 14 per axis, 10 976
//! unknowns). Arnoldi finds the collocated pair's growing real eigenvalue but does not converge
//! on the skew pair's imaginary spectrum (residuals 5e-2 to 8e-2, reported as such): there the
//! numerical abscissa, an upper bound of the spectral one, is the certificate. Iterative
//! times: 2-32 s in 2D, 13-204 s in 3D at 14 per axis.

#[path = "common/wave.rs"]
mod wave;

use clap::Parser;
use msph::audit::{audit, AuditMode, AuditOptions};
use std::time::Instant;
use wave::{wave, Pair};

#[derive(Parser, Debug)]
struct Cli {
    /// Particles per axis of the 2D cases.
    #[arg(long, num_args = 1.., default_values_t = [14, 40])]
    n2: Vec<usize>,
    /// Particles per axis of the 3D cases.
    #[arg(long, num_args = 1.., default_values_t = [6, 10])]
    n3: Vec<usize>,
    /// The largest system solved densely.
    #[arg(long, default_value_t = 1500)]
    dense_limit: usize,
}

fn line(
    d: usize,
    n: usize,
    pair: Pair,
    eps0: f64,
    a: &msph::sparse::CsrMatrix,
    w: Vec<f64>,
    limit: usize,
) {
    let mut opts = AuditOptions::with_weights(w).mode(AuditMode::Auto);
    opts.dense_limit = limit;
    let t = Instant::now();
    let r = audit(a, &opts).expect("audit");
    println!(
        "{d}D {n:>3} {:>6} {:<10} {eps0:<5} {:<9} alpha {:>10.3e} (res {:.1e})  omega_W {:>10.3e} (res {:.1e})  radius {:.3e}  {:.2} s",
        a.nrows(),
        format!("{pair:?}").to_lowercase(),
        if r.dense { "dense" } else { "iterative" },
        r.spectral_abscissa,
        r.spectral_residual,
        r.numerical_abscissa,
        r.numerical_residual,
        r.spectral_radius,
        t.elapsed().as_secs_f64()
    );
}

fn main() {
    let cli = Cli::parse();
    for pair in [Pair::Collocated, Pair::Adjoint] {
        for eps0 in [0.0, 0.01] {
            for &n in &cli.n2 {
                let (a, w) = wave::<2>(n, pair, eps0);
                line(2, n, pair, eps0, &a, w, cli.dense_limit);
            }
            for &n in &cli.n3 {
                let (a, w) = wave::<3>(n, pair, eps0);
                line(3, n, pair, eps0, &a, w, cli.dense_limit);
            }
        }
    }
}

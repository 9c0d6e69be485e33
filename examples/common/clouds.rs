//! The clouds of the PDE examples by their command-line names: the lattice clouds of
//! `msph::validation::unit_box` (uniform, jittered, graded; sized by particles per axis) and
//! the scattered ones of `msph::validation::Scatter` with boundary points on the faces
//! (random, Halton, clustered; sized by interior points), all as `msph::boundary::BoundaryCloud`,
//! and the audit of an operator for the examples' JSON rows.

use super::kinds;
use msph::audit::{audit, AuditOptions};
use msph::boundary::BoundaryCloud;
use msph::sparse::CsrMatrix;
use msph::validation::{CloudKind, Scatter};
use serde_json::{json, Value as Json};

/// A cloud of the examples.
#[derive(Clone, Copy, Debug)]
pub enum CloudSpec {
    /// A lattice cloud, `n` particles per axis.
    Lattice(CloudKind),
    /// A scattered cloud, `n` interior points plus the boundary points.
    Scattered(Scatter),
}

/// The names `--clouds` accepts.
pub const CLOUD_NAMES: &str = "uniform, jittered, graded, random, halton, clustered";

impl CloudSpec {
    /// By name: `uniform`, `jittered`, `graded`, `random`, `halton` or `clustered`.
    pub fn by_name(s: &str) -> Result<Self, String> {
        let [uniform, jittered, graded] = kinds();
        Ok(match s {
            "uniform" => Self::Lattice(uniform),
            "jittered" => Self::Lattice(jittered),
            "graded" => Self::Lattice(graded),
            "random" => Self::Scattered(Scatter::Random { seed: 12345 }),
            "halton" => Self::Scattered(Scatter::Halton),
            "clustered" => Self::Scattered(Scatter::Clustered { seed: 12345 }),
            _ => return Err(format!("unknown cloud {s}: {CLOUD_NAMES}")),
        })
    }

    /// The name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Lattice(k) => k.name(),
            Self::Scattered(s) => s.name(),
        }
    }

    /// Whether the size is a number of interior points (scattered) rather than particles per
    /// axis (lattice).
    pub fn scattered(&self) -> bool {
        matches!(self, Self::Scattered(_))
    }

    /// The cloud of size `n`: a lattice with `h = c d_{2D}`, or `n` scattered interior points
    /// with the volumes and smoothing lengths of `Cloud::from_positions` (`c` unused).
    pub fn build<const D: usize>(&self, n: usize, c: f64) -> msph::Result<BoundaryCloud<D>> {
        match *self {
            Self::Lattice(kind) => BoundaryCloud::lattice(n, kind, c),
            Self::Scattered(scatter) => BoundaryCloud::unit_box(scatter, n),
        }
    }
}

/// The clouds named in a `--clouds` list.
pub fn clouds_by_names(names: &[String]) -> Result<Vec<CloudSpec>, String> {
    names.iter().map(|s| CloudSpec::by_name(s)).collect()
}

/// The spectral abscissa and radius of `a` (`msph::audit`) as JSON, or why they are absent:
/// `null` numbers with `audit_skipped` above `max_unknowns`, or the audit's error.
pub fn audit_json(a: &CsrMatrix, max_unknowns: usize) -> Json {
    if a.nrows() > max_unknowns {
        return json!({"spectral_abscissa": null, "spectral_radius": null,
            "audit_skipped": format!("{} unknowns, above --audit-max {max_unknowns}", a.nrows())});
    }
    let t = std::time::Instant::now();
    match audit(a, &AuditOptions::default()) {
        Ok(r) => json!({
            "spectral_abscissa": r.spectral_abscissa, "spectral_radius": r.spectral_radius,
            "audit_dense": r.dense, "audit_converged": r.converged,
            "audit_seconds": t.elapsed().as_secs_f64(),
        }),
        Err(e) => json!({"spectral_abscissa": null, "spectral_radius": null,
            "audit_error": e.to_string()}),
    }
}

//! The elastic bar of `examples/elastic_bar.rs` and `tests/elastic_bar.rs`: `rho v_t = sigma_x`,
//! `sigma_t = E v_x` on `[0, L]`, fixed at `x = L`, driven by a step velocity `V0` at `x = 0`.
//!
//! Particles sit at the cell centres `(i + 1/2) L / N`, so that none lies on the end planes, and
//! both ends are mirror planes: `v` is odd about `V0` at `x = 0` ([`Parity::OddAbout`]) and odd
//! at `x = L` (`v = 0`); `sigma` is even at both (`sigma_x = rho v_t = 0` where `v` is held). The
//! unknowns are interleaved, `y = (v_0, sigma_0, v_1, sigma_1, ...)`, so the Jacobian is banded.

use msph::cloud::{smoothing_lengths_1d, volumes_1d, Cloud};
use msph::neighbours::{MirrorPlane, Parity};
use msph::ode::{Advance, Bdf, BdfOptions, OdeSystem, RhsError, Stats, Tolerance};
use msph::operators::Operator;
use msph::prelude::{Derivative, GaussianPolynomial, OperatorBuilder};
use msph::sparse::SparsityPattern;

/// The bar and its discretisation.
#[derive(Clone, Debug)]
pub struct BarSetup {
    /// Particles.
    pub n: usize,
    /// Length.
    pub length: f64,
    /// Density.
    pub rho: f64,
    /// Young's modulus.
    pub e: f64,
    /// Applied velocity at `x = 0`.
    pub v0: f64,
    /// Smoothing-length factor, `h = c Delta`.
    pub h_factor: f64,
    /// MSPH order (2) or CSPM (1).
    pub order: usize,
    /// BDF tolerances.
    pub rtol: f64,
    /// BDF absolute tolerance.
    pub atol: f64,
}

impl BarSetup {
    /// A bar of unit length, density and modulus (`c = 1`), `V0 = 1`, `h = 1.5 Delta`, order 2.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            length: 1.0,
            rho: 1.0,
            e: 1.0,
            v0: 1.0,
            h_factor: 1.5,
            order: 2,
            rtol: 1e-6,
            atol: 1e-9,
        }
    }
    /// The wave speed `sqrt(E / rho)`.
    pub fn c(&self) -> f64 {
        (self.e / self.rho).sqrt()
    }
    /// The stress amplitude of the incident wave, `rho c V0`.
    pub fn sigma0(&self) -> f64 {
        self.rho * self.c() * self.v0
    }
}

struct BarSystem {
    d_sigma: Operator,
    d_v: Operator,
    rho: f64,
    e: f64,
    pattern: SparsityPattern,
    /// For each entry of the interleaved pattern: (block, position in that block's values).
    map: Vec<(bool, usize)>,
    v: Vec<f64>,
    s: Vec<f64>,
    dv: Vec<f64>,
    ds: Vec<f64>,
}

impl OdeSystem for BarSystem {
    fn len(&self) -> usize {
        self.pattern.nrows()
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        for (i, c) in y.chunks_exact(2).enumerate() {
            self.v[i] = c[0];
            self.s[i] = c[1];
        }
        self.d_sigma.apply_into(&self.s, &mut self.ds);
        self.d_v.apply_into(&self.v, &mut self.dv);
        for (i, c) in dydt.chunks_exact_mut(2).enumerate() {
            c[0] = self.ds[i] / self.rho;
            c[1] = self.e * self.dv[i];
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        Some(self.pattern.clone())
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], values: &mut [f64]) -> Result<bool, RhsError> {
        for (out, &(sigma_block, k)) in values.iter_mut().zip(&self.map) {
            *out = if sigma_block {
                self.d_sigma.matrix.values()[k] / self.rho
            } else {
                self.e * self.d_v.matrix.values()[k]
            };
        }
        Ok(true)
    }
}

/// The solution at the requested times.
pub struct BarRun {
    /// Particle positions.
    pub x: Vec<f64>,
    /// `(t, v, sigma)` at each output time.
    pub snapshots: Vec<(f64, Vec<f64>, Vec<f64>)>,
    /// The integrator's counters.
    pub stats: Stats,
}

/// Integrates the bar from rest to each of `times` (increasing).
pub fn simulate(setup: &BarSetup, times: &[f64]) -> Result<BarRun, Box<dyn std::error::Error>> {
    let n = setup.n;
    let dx = setup.length / n as f64;
    let x: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * dx).collect();
    let h = smoothing_lengths_1d(&x, setup.h_factor)?;
    let vol = volumes_1d(&x, 0.0, setup.length)?;
    let cloud = Cloud::new(x.iter().map(|&v| [v]).collect(), vol, h)?;
    let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .order(setup.order)
        .request(Derivative::D(0))
        .mirror(MirrorPlane::new(0, 0.0))
        .mirror(MirrorPlane::new(0, setup.length))
        .build()?;
    let d_sigma = ops.operator(Derivative::D(0), &[Parity::Even, Parity::Even])?;
    let d_v = ops.operator(Derivative::D(0), &[Parity::OddAbout(setup.v0), Parity::Odd])?;
    // Interleaved pattern: row 2i (v_i) reads sigma_j, row 2i + 1 (sigma_i) reads v_j.
    let mut rows = Vec::with_capacity(2 * n);
    let mut map = Vec::new();
    for i in 0..n {
        let r = d_sigma.matrix.pattern().row_range(i);
        rows.push(
            d_sigma.matrix.pattern().col_idx()[r.clone()]
                .iter()
                .map(|&j| 2 * j + 1)
                .collect(),
        );
        map.extend(r.map(|k| (true, k)));
        let r = d_v.matrix.pattern().row_range(i);
        rows.push(
            d_v.matrix.pattern().col_idx()[r.clone()]
                .iter()
                .map(|&j| 2 * j)
                .collect(),
        );
        map.extend(r.map(|k| (false, k)));
    }
    let pattern = SparsityPattern::from_rows(2 * n, rows).ok_or("bad bar pattern")?;
    if pattern.nnz() != map.len() {
        return Err("bar operator rows are not unique".into());
    }
    let sys = BarSystem {
        d_sigma,
        d_v,
        rho: setup.rho,
        e: setup.e,
        pattern,
        map,
        v: vec![0.0; n],
        s: vec![0.0; n],
        dv: vec![0.0; n],
        ds: vec![0.0; n],
    };
    let opts = BdfOptions::default()
        .rtol(setup.rtol)
        .atol(Tolerance::Scalar(setup.atol));
    let mut bdf = Bdf::new(sys, 0.0, &vec![0.0; 2 * n], opts)?;
    let mut snapshots = Vec::with_capacity(times.len());
    for &t in times {
        let y = match bdf.advance_to(t)? {
            Advance::Reached { y, .. } => y,
            Advance::Event { .. } => return Err("unexpected event".into()),
        };
        let v = y.iter().step_by(2).copied().collect();
        let s = y.iter().skip(1).step_by(2).copied().collect();
        snapshots.push((t, v, s));
    }
    Ok(BarRun {
        x,
        snapshots,
        stats: bdf.stats().clone(),
    })
}

/// The rightmost crossing of `level` by `f` (sampled at increasing `x`), scanning from the right
/// for the first sample with `f <= level` (compressive, `level < 0`) and interpolating linearly
/// with its right neighbour: the position of the leading wave front at that level.
pub fn front(x: &[f64], f: &[f64], level: f64) -> Option<f64> {
    let k = (0..f.len()).rev().find(|&k| f[k] <= level)?;
    if k + 1 == f.len() {
        return Some(x[k]);
    }
    let (a, b) = (f[k], f[k + 1]);
    Some(x[k] + (x[k + 1] - x[k]) * (level - a) / (b - a))
}

/// The leftmost crossing of `level` by `f` scanning from the left for the first sample with
/// `f <= level` (the reflected front moving left, `level < 0`).
pub fn front_from_left(x: &[f64], f: &[f64], level: f64) -> Option<f64> {
    let k = (0..f.len()).find(|&k| f[k] <= level)?;
    if k == 0 {
        return Some(x[0]);
    }
    let (a, b) = (f[k - 1], f[k]);
    Some(x[k - 1] + (x[k] - x[k - 1]) * (level - a) / (b - a))
}

/// Least-squares slope and intercept of `y` against `t`.
pub fn line_fit(t: &[f64], y: &[f64]) -> (f64, f64) {
    let m = t.len() as f64;
    let (mt, my) = (t.iter().sum::<f64>() / m, y.iter().sum::<f64>() / m);
    let (mut num, mut den) = (0.0, 0.0);
    for (a, b) in t.iter().zip(y) {
        num += (a - mt) * (b - my);
        den += (a - mt) * (a - mt);
    }
    let slope = num / den;
    (slope, my - slope * mt)
}

/// The median of `v` (NaN when empty).
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let k = v.len() / 2;
    if v.len() % 2 == 1 {
        v[k]
    } else {
        0.5 * (v[k - 1] + v[k])
    }
}

/// What the bar run shows, in units of `c` and `sigma0 = rho c V0`.
#[derive(Clone, Debug)]
pub struct BarAnalysis {
    /// Front speed from the mid-jump (`-sigma0 / 2`) crossing, fitted over `0.2 <= ct/L <= 0.8`.
    pub speed_mid: f64,
    /// Front speed from the one-third crossing (`-sigma0 / 3`), same times: for a dispersive
    /// scheme whose phase speed falls below `c` at short wavelengths, the front is the Airy
    /// step `int_z^inf Ai`, which equals 1/3 at `x = ct` while it widens like `t^(1/3)`, so this
    /// crossing moves at `c` without the `O((Delta / ct)^(2/3))` lag of the mid-jump crossing.
    pub speed_third: f64,
    /// Front speed from the leading edge (`-0.05 sigma0` crossing), same times.
    pub speed_edge: f64,
    /// Speed of the reflected front (`-1.5 sigma0` crossing, moving left), `1.2 <= ct/L <= 1.5`.
    pub speed_reflected: f64,
    /// Incident plateau stress / sigma0 (median of `-sigma` over `[0.1, 0.6] c t` at `ct = 0.8 L`).
    pub amplitude: f64,
    /// Reflected plateau stress / sigma0 (median of `-sigma` over `[x_r + 0.1 L, L]` at
    /// `ct = 1.5 L`, `x_r = 2L - ct` the reflected front); d'Alembert gives 2.
    pub amplitude_reflected: f64,
    /// Incident overshoot: `max(-sigma) / sigma0 - 1` at `ct = 0.8 L`.
    pub overshoot: f64,
    /// Reflected overshoot: `max(-sigma) / (2 sigma0) - 1` at `ct = 1.5 L`.
    pub overshoot_reflected: f64,
    /// Velocity behind the incident front / V0 (median over `[0.1, 0.6] c t` at `ct = 0.8 L`).
    pub velocity: f64,
}

/// The output times of [`analyse`], in units of `L / c`: 0.2, 0.25, ..., 1.5.
pub fn analysis_times(setup: &BarSetup) -> Vec<f64> {
    (4..=30)
        .map(|k| k as f64 * 0.05 * setup.length / setup.c())
        .collect()
}

/// Measures the front speeds, amplitudes and overshoots from a run at [`analysis_times`].
pub fn analyse(setup: &BarSetup, run: &BarRun) -> BarAnalysis {
    let (c, l, s0) = (setup.c(), setup.length, setup.sigma0());
    let x = &run.x;
    let at = |ct: f64| {
        run.snapshots
            .iter()
            .min_by(|a, b| (a.0 * c - ct).abs().total_cmp(&(b.0 * c - ct).abs()))
            .expect("snapshots")
    };
    let (mut tm, mut xm, mut xe, mut tr, mut xr) = (vec![], vec![], vec![], vec![], vec![]);
    let mut x3 = vec![];
    for (t, _, s) in &run.snapshots {
        let ct = c * t / l;
        if (0.2 - 1e-9..=0.8 + 1e-9).contains(&ct) {
            let fronts = (
                front(x, s, -0.5 * s0),
                front(x, s, -0.05 * s0),
                front(x, s, -s0 / 3.0),
            );
            if let (Some(a), Some(b), Some(d)) = fronts {
                tm.push(*t);
                xm.push(a);
                xe.push(b);
                x3.push(d);
            }
        }
        if (1.2 - 1e-9..=1.5 + 1e-9).contains(&ct)
            && let Some(a) = front_from_left(x, s, -1.5 * s0)
        {
            tr.push(*t);
            xr.push(a);
        }
    }
    let (_, _, s_inc) = at(0.8 * l);
    let (_, v_inc, _) = at(0.8 * l);
    let behind: Vec<usize> = (0..x.len())
        .filter(|&i| x[i] >= 0.1 * 0.8 * l && x[i] <= 0.6 * 0.8 * l)
        .collect();
    let amplitude = median(behind.iter().map(|&i| -s_inc[i] / s0).collect());
    let velocity = median(behind.iter().map(|&i| v_inc[i] / setup.v0).collect());
    let overshoot = s_inc.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(-v)) / s0 - 1.0;
    let (_, _, s_ref) = at(1.5 * l);
    let x_r = 2.0 * l - 1.5 * l;
    let refl: Vec<f64> = (0..x.len())
        .filter(|&i| x[i] >= x_r + 0.1 * l)
        .map(|i| -s_ref[i] / s0)
        .collect();
    let amplitude_reflected = median(refl);
    let overshoot_reflected =
        s_ref.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(-v)) / (2.0 * s0) - 1.0;
    BarAnalysis {
        speed_mid: line_fit(&tm, &xm).0,
        speed_third: line_fit(&tm, &x3).0,
        speed_edge: line_fit(&tm, &xe).0,
        speed_reflected: -line_fit(&tr, &xr).0,
        amplitude,
        amplitude_reflected,
        overshoot,
        overshoot_reflected,
        velocity,
    }
}

//! The staggered (stress-point) scheme ([`Scheme::Staggered`]): `s`, `theta`, `psi`,
//! `gamma_p` on the particles, the velocity on the points between them. Its homogeneous
//! solution is exact, its adjoint elastic pair conserves the energy, its elastic part has no
//! growing mode, it sees the odd-even mode the collocated pair does not, and it runs from a
//! scene; a checkpoint of another scheme is refused.
//!
//! Small layouts (the paper's 198 particles, a 40-particle graded one) and short runs, so the
//! file stays fast in a debug build.

use super::small_layout;
use msph::audit::AuditOptions;
use shear_band::checkpoint::{self, CheckpointError};
use shear_band::layout::paper_layout;
use shear_band::model::{
    Discretisation, ElasticPair, Scheme, ShearBand, ShearOperators, GAMMA_P, PSI, S, THETA, V,
};
use shear_band::run::{run, run_controlled, RunConfig, RunControl};
use shear_band::scene::Scene;
use shear_band::{InitialConditions, Material};

fn staggered(pair: ElasticPair) -> Discretisation {
    Discretisation {
        scheme: Scheme::staggered(),
        elastic_pair: pair,
        ..Discretisation::default()
    }
}

/// The bare stress points: the staggered scheme without its hyperviscosity.
fn bare(pair: ElasticPair) -> Discretisation {
    Discretisation {
        scheme: Scheme::Staggered {
            h_factor: shear_band::scheme::STAGGERED_H_FACTOR,
            strength: 0.0,
        },
        elastic_pair: pair,
        ..Discretisation::default()
    }
}

const PAIRS: [ElasticPair; 3] = [
    ElasticPair::Msph,
    ElasticPair::Adjoint,
    ElasticPair::AdjointConsistent,
];

/// The velocity points: the midpoints of the particles and the face `y = 1`, one per particle;
/// the model places `v` there and holds only the last.
#[test]
fn velocity_points_lie_between_the_particles() {
    let y = paper_layout(198).unwrap();
    let model = ShearBand::new(&y, Material::paper(), &staggered(ElasticPair::default())).unwrap();
    let z = model.velocity_positions();
    assert_eq!(z.len(), y.len());
    for i in 0..y.len() - 1 {
        assert!(y[i] < z[i] && z[i] < y[i + 1], "point {i}");
        assert!(!model.velocity_held(i));
    }
    assert_eq!(z[y.len() - 1], 1.0);
    assert!(model.velocity_held(y.len() - 1));
    let cells: f64 = model.velocity_cells().iter().sum();
    assert!((cells - 1.0).abs() < 1e-14, "{cells}");
    // The initial velocity v = y is sampled at the velocity points.
    let u = model.initial_state(&InitialConditions::default());
    assert_eq!(model.field(&u, V).unwrap(), z);
    // The other schemes keep the velocity on the particles.
    let col = Discretisation {
        scheme: Scheme::Collocated,
        ..Discretisation::default()
    };
    let col = ShearBand::new(&y, Material::paper(), &col).unwrap();
    assert_eq!(col.velocity_positions(), col.positions());
}

/// The homogeneous state (`v = y` at the velocity points, `s`, `theta`, `psi` uniform) gives
/// the homogeneous ODEs' rates at every particle: `v' = 0`, `s' = mu (1 - phi)`, `theta' =
/// s phi`, `psi' = s phi / (1 + psi/psi0)^n`, `gamma_p' = phi`, for every elastic pair.
/// Tolerance: round-off of the operator sums. `s_y` of a constant sums weights of size
/// `1 / Delta` with `Delta` down to 2e-5 (`|D_s| |s| eps`, a few 1e-12), amplified by `1 / rho`
/// in `v'`: bounded by `1e-13 |D_s|_inf |s| / rho`; `v_y = 1` holds by the affine offset to
/// `1e-13 |D_v|_inf |v|_inf`, times `mu` in `s'`; `theta_yy` of a constant by
/// `1e-13 |L|_inf |theta|` times `kappa`.
#[test]
fn homogeneous_state_is_exact() {
    let y = paper_layout(198).unwrap();
    let m = Material::paper();
    let ic = InitialConditions::homogeneous();
    for pair in PAIRS {
        let mut model = ShearBand::new(&y, m, &staggered(pair)).unwrap();
        let u = model.initial_state(&ic);
        let mut f = vec![0.0; u.len()];
        model.rhs_into(&u, &mut f).unwrap();
        let ops = model.operators();
        let norm = |a: &msph::sparse::CsrMatrix| {
            (0..a.nrows())
                .map(|i| a.row(i).1.iter().map(|w| w.abs()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let fl = *model.fields();
        let (s0, theta0, psi0) = (u[fl.at(0, S)], u[fl.at(0, THETA)], u[fl.at(0, PSI)]);
        let r = m.flow_rate(0, s0, theta0, psi0).unwrap();
        let work = s0 * r.phi;
        let tol_v = 1e-13 * norm(&ops.ds.matrix) * s0.abs() / m.rho;
        let tol_s = 1e-13 * m.mu * norm(&ops.dv.matrix);
        let tol_t = 1e-13 * m.kappa * norm(&ops.lap.as_ref().unwrap().matrix) * theta0;
        for i in 0..y.len() {
            let at = |c| f[fl.at(i, c)];
            assert!(at(V).abs() <= tol_v, "{pair:?} v' at {i}: {:e}", at(V));
            let ds = at(S) - m.mu * (1.0 - r.phi);
            assert!(ds.abs() <= tol_s, "{pair:?} s' at {i}: {ds:e}");
            let dt = at(THETA) - work;
            assert!(
                dt.abs() <= tol_t + 1e-15 * work,
                "{pair:?} theta' at {i}: {dt:e}"
            );
            assert_eq!(at(PSI), work / r.hardening);
            assert_eq!(at(GAMMA_P), r.phi);
        }
    }
}

/// The adjoint staggered pair `v_y = -M_s^{-1} (P D_s)^T M_v` conserves the elastic energy
/// `sum M_v rho v^2 / 2 + sum M_s s^2 / (2 mu)`: the numerical abscissa of the elastic part in
/// that norm is round-off, at most `1e-13` of the spectral radius (a dense symmetric
/// eigenvalue solve of a matrix of norm ~ radius errs by `~1e-16 |A|`; measured 2e-16 on the
/// 442 layout), and the rate `x^T W A x` of random states is zero to `1e-13 |x|_W |A x|_W`.
/// The consistent variant adds a local non-skew part: its abscissa is positive. (The bare
/// stress points: the default's hyperviscosity only removes energy, see
/// `staggered_dissipation_only_removes_energy`.)
#[test]
fn adjoint_staggered_pair_conserves_the_energy() {
    let y = paper_layout(198).unwrap();
    let m = Material::paper();
    for pair in [ElasticPair::Adjoint, ElasticPair::AdjointConsistent] {
        let ops = ShearOperators::new(&y, &bare(pair)).unwrap();
        let w = ops.energy_weights(&y, &m).unwrap();
        let a = ops.elastic_operator(&m);
        let report = ops
            .elastic_audit(&m, AuditOptions::with_weights(w.clone()))
            .unwrap();
        eprintln!("{pair:?}: {report:?}");
        if pair == ElasticPair::AdjointConsistent {
            assert!(report.numerical_abscissa > 1e-10 * report.spectral_radius);
            continue;
        }
        assert!(report.numerical_abscissa.abs() <= 1e-13 * report.spectral_radius);
        let mut state = 7u64;
        for _ in 0..3 {
            let x: Vec<f64> = (0..a.ncols())
                .map(|_| super::centred_uniform(&mut state))
                .collect();
            let ax = a.mul_vec(&x);
            let rate: f64 = (0..x.len()).map(|k| w[k] * x[k] * ax[k]).sum();
            let nx = (0..x.len()).map(|k| w[k] * x[k] * x[k]).sum::<f64>().sqrt();
            let nax = (0..x.len())
                .map(|k| w[k] * ax[k] * ax[k])
                .sum::<f64>()
                .sqrt();
            assert!(rate.abs() <= 1e-13 * nx * nax, "{rate:e} vs {:e}", nx * nax);
        }
    }
}

/// The hyperviscosity on the velocity points (the default strength) with the adjoint pair: the
/// elastic part is skew plus negative semidefinite in the energy norm, so its numerical
/// abscissa is at most round-off (`1e-13` of the radius, as for the bare pair above). Per unit
/// of energy it takes the odd-even velocity mode of the core at least 1e4 times faster than
/// `sin(2 pi z)`, and it vanishes under refinement: on uniform layouts of 101 and 201
/// particles the smooth field's rate falls by `h^3` (8, asserted within 6 to 10: the planes'
/// stencils and the squeezed point on `y = 1` add a little).
#[test]
fn staggered_dissipation_only_removes_energy() {
    let y = paper_layout(198).unwrap();
    let m = Material::paper();
    let ops = ShearOperators::new(&y, &staggered(ElasticPair::Adjoint)).unwrap();
    let w = ops.energy_weights(&y, &m).unwrap();
    let report = ops
        .elastic_audit(&m, AuditOptions::with_weights(w))
        .unwrap();
    eprintln!("{report:?}");
    assert!(report.numerical_abscissa <= 1e-13 * report.spectral_radius);
    let rate = |ops: &ShearOperators, f: &dyn Fn(usize, f64) -> f64| {
        let st = ops.staggering.as_ref().unwrap();
        let q = &ops.dissipation.as_ref().expect("the default has one").v;
        let g: Vec<f64> = st
            .positions
            .iter()
            .enumerate()
            .map(|(i, &z)| f(i, z))
            .collect();
        let energy: f64 = g.iter().zip(&st.cells).map(|(g, m)| m * g * g).sum();
        msph::derived::dissipation_rate(q, &st.cells, &g).unwrap() / energy
    };
    let core = |i: usize, z: f64| {
        if z <= 0.003 {
            [1.0, -1.0][i % 2]
        } else {
            0.0
        }
    };
    let smooth = |_: usize, z: f64| (2.0 * std::f64::consts::PI * z).sin();
    let (r_oe, r_s) = (rate(&ops, &core), rate(&ops, &smooth));
    eprintln!("rates per unit energy: odd-even {r_oe:e}, smooth {r_s:e}");
    assert!(r_oe < 0.0 && r_s < 0.0 && r_oe < 1e4 * r_s);
    let uniform = |n: usize| -> f64 {
        let y: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        let ops = ShearOperators::new(&y, &staggered(ElasticPair::Adjoint)).unwrap();
        rate(&ops, &smooth)
    };
    let ratio = uniform(101) / uniform(201);
    eprintln!("smooth rate 101 / 201 particles: {ratio}");
    assert!((6.0..=10.0).contains(&ratio), "{ratio}");
}

/// No growing mode in the staggered elastic part for any pair on the 198 layout (spectral
/// abscissa within 1e-8 of the radius: the round-off bound of
/// [`msph::audit::AuditReport::has_growing_mode`]).
#[test]
fn staggered_elastic_part_has_no_growing_mode() {
    let y = paper_layout(198).unwrap();
    let m = Material::paper();
    for pair in PAIRS {
        let ops = ShearOperators::new(&y, &staggered(pair)).unwrap();
        let w = ops.energy_weights(&y, &m).unwrap();
        let report = ops
            .elastic_audit(&m, AuditOptions::with_weights(w))
            .unwrap();
        eprintln!("{pair:?}: {report:?}");
        assert!(!report.has_growing_mode(1e-8), "{pair:?}: {report:?}");
    }
}

/// The odd-even mode: on the uniform core (`y <= 0.003`, spacing `Delta` = 2e-5 in the 198
/// layout too) the alternating stress `(-1)^i` is invisible to the collocated pair (`D_v D_s`
/// of it below `1e-9 / Delta^2`: round-off of two sums of weights `~1 / Delta`), while the
/// staggered pair maps it to `~ -kappa^2 (-1)^i` with `(kappa Delta)^2` of order one (measured
/// 2.5 at `h = Delta`; the two-point staggered difference gives 4): asserted above
/// `0.5 / Delta^2` at every core particle clear of the plane's stencils.
#[test]
fn staggered_pair_sees_the_odd_even_mode() {
    let y = paper_layout(198).unwrap();
    let n = y.len();
    let alt: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let core: Vec<usize> = (6..n).take_while(|&i| y[i + 6] <= 0.003).collect();
    assert!(core.len() > 20, "{}", core.len());
    let delta = y[core[0] + 1] - y[core[0]];
    for (scheme, pair) in [
        (Scheme::Collocated, ElasticPair::AdjointConsistent),
        (Scheme::staggered(), ElasticPair::Msph),
        (Scheme::staggered(), ElasticPair::AdjointConsistent),
    ] {
        let disc = Discretisation {
            scheme,
            elastic_pair: pair,
            ..Discretisation::default()
        };
        let ops = ShearOperators::new(&y, &disc).unwrap();
        let dvds = ops.dv.matrix.mul_vec(&ops.ds.matrix.mul_vec(&alt));
        let scaled: Vec<f64> = core.iter().map(|&i| dvds[i] * delta * delta).collect();
        let (lo, hi) = scaled.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &x| {
            (a.min(x.abs()), b.max(x.abs()))
        });
        eprintln!(
            "{}/{pair:?}: |D_v D_s (-1)^i| Delta^2 in [{lo:.3e}, {hi:.3e}]",
            scheme.name()
        );
        match scheme {
            Scheme::Collocated => assert!(hi < 1e-9, "{hi:e}"),
            _ => assert!(lo > 0.5, "{lo:e}"),
        }
    }
}

/// A scene with `numerics.scheme = "staggered"` parses, resolves to [`Scheme::Staggered`]
/// with its smoothing length, and runs for 2 us on a small layout; the run's snapshot carries
/// the velocity points as the velocity's positions; a bad smoothing length or hyperviscosity
/// strength is refused naming its key.
#[test]
fn a_staggered_scene_parses_and_runs() {
    let text = "[numerics]\nscheme = \"staggered\"\nstaggered_h_factor = 1.25\n\
                [loading]\nt_end_us = 2.0\n[output]\nsnapshot_times_us = [2.0]\n";
    let scene = Scene::from_toml(text, "staggered.toml").unwrap();
    let (resolved, problem) = scene.resolve().unwrap();
    let mut config = resolved.run_config(&problem).unwrap();
    config.out_dir = None;
    assert_eq!(
        config.method.discretisation().unwrap().scheme,
        Scheme::Staggered {
            h_factor: 1.25,
            strength: shear_band::scheme::STAGGERED_STRENGTH
        }
    );
    config.layout = small_layout();
    let s = run(&config, &mut |_| {}).unwrap();
    assert!(s.failure.is_none(), "{:?}", s.failure);
    let snap = s.snapshots.last().unwrap();
    assert!((snap.t_us() - 2.0).abs() < 1e-9);
    assert_eq!(snap.y_v.len(), snap.y.len());
    assert!(snap.y_v[0] > 0.0 && snap.y_v[0] < snap.y[1]);
    let bad = Scene::from_toml(
        "[numerics]\nscheme = \"staggered\"\nstaggered_h_factor = -1.0\n",
        "bad.toml",
    )
    .unwrap();
    let (r, p) = bad.resolve().unwrap();
    let e = r.run_config(&p).unwrap_err().to_string();
    assert!(e.contains("numerics.staggered_h_factor"), "{e}");
    // The hyperviscosity's strength: zero is the bare stress points, a negative one is refused.
    let strength = |v: &str| {
        let text = format!("[numerics]\nscheme = \"staggered\"\nstaggered_dissipation = {v}\n");
        let (r, p) = Scene::from_toml(&text, "s.toml")
            .unwrap()
            .resolve()
            .unwrap();
        r.run_config(&p)
            .map(|c| c.method.discretisation().unwrap().scheme.strength())
            .map_err(|e| e.to_string())
    };
    assert_eq!(strength("0.0"), Ok(0.0));
    let e = strength("-1e-3").unwrap_err();
    assert!(e.contains("numerics.staggered_dissipation"), "{e}");
}

/// A checkpoint written by a run of another scheme is refused with
/// [`CheckpointError::OtherConfiguration`], naming the scheme.
#[test]
fn a_checkpoint_of_another_scheme_is_refused() {
    let mut c = RunConfig::paper(198).unwrap();
    c.layout = small_layout();
    c.t_end_us = 1.0;
    c.snapshot_times_us = vec![1.0];
    let dir = std::env::temp_dir().join(format!("msph-staggered-ckpt-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    c.out_dir = Some(dir.clone());
    let control = RunControl::new(Some(0.5), None, false, None);
    run_controlled(&c, &control, &mut |_| {}).unwrap();
    let mut other = c.clone();
    other.discretisation_mut().unwrap().scheme = Scheme::dissipative();
    let e = checkpoint::load(&dir, &other).unwrap_err();
    let CheckpointError::OtherConfiguration { differences, .. } = &e else {
        panic!("{e}");
    };
    assert_eq!(differences.len(), 1, "{differences:?}");
    assert!(
        differences[0].starts_with("scheme: checkpoint staggered, this run dissipative"),
        "{e}"
    );
    // The same scheme resumes.
    assert!(checkpoint::load(&dir, &c).is_ok());
    let _ = std::fs::remove_dir_all(dir);
}

/// Through the collapse on the 198 layout (to 61.5 us, about 370 steps): the bare stress-point run
/// ends without failure, its energy balance closes to 1e-3 of the energy exchanged (measured
/// 5.5e-4; nothing is dissipated), the odd-even RMS of `v` over the core velocity points is at
/// most 0.1 at 61.0 and 61.5 us (measured 0.059 / 0.051; the collocated scheme's is 30 there),
/// and the plastic strain at the centre has grown past 100 by 61.0 us (measured 117).
#[test]
fn staggered_run_through_the_collapse() {
    let mut config = RunConfig::paper(198).unwrap();
    config.discretisation_mut().unwrap().scheme = bare(ElasticPair::default()).scheme;
    config.integrator = shear_band::run::TimeIntegrator::Radau;
    config.snapshot_times_us = vec![61.0, 61.5];
    let s = run(&config, &mut |_| {}).unwrap();
    assert!(s.failure.is_none(), "{:?}", s.failure);
    let e = &s.energy;
    assert!(
        e.relative_residual().abs() <= 1e-3,
        "{}",
        e.relative_residual()
    );
    assert_eq!(e.dissipated, 0.0);
    for snap in &s.snapshots {
        let rms = shear_band::measure::odd_even_rms(snap, shear_band::run::CORE_Y);
        eprintln!(
            "{:.1} us: odd-even RMS {rms}, gamma_p(0) {}",
            snap.t_us(),
            snap.gamma_p[0]
        );
        assert!(rms <= 0.1, "{rms}");
    }
    assert!(s.snapshots[0].gamma_p[0] > 100.0);
}

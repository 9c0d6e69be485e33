//! The demo's command line and scene file, resolved into a [`RunConfig`] and the run's
//! controls. Kept free of the demo's other modules so that the shear band tests can mount it
//! (`#[path]`) and check the parsing.

use clap::Parser;
use msph::neighbours::PairSmoothing;
use serde::Deserialize;
use shear_band::model::{BoundaryVolume, ElasticPair};
use shear_band::run::RunConfig;
use shear_band::{Material, Softening};
use std::path::PathBuf;

/// The command line.
#[derive(Parser, Debug)]
#[command(
    about = "Adiabatic shear band by MSPH (Batra and Zhang 2004, Sec. 3)",
    allow_negative_numbers = true
)]
pub struct Cli {
    /// Particles: 198, 267, 354 or 442 (the layouts of Eq. 3.25) [default: 442].
    #[arg(long)]
    pub particles: Option<usize>,
    /// Kernel: gaussian (Eq. 2.15), exponential (Eq. 3.26), quartic, cubic [default: gaussian].
    #[arg(long)]
    pub kernel: Option<String>,
    /// c in h = c Delta [default: 1.5].
    #[arg(long)]
    pub h_factor: Option<f64>,
    /// Relative tolerance [default: 1e-7, the paper's].
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance [default: 1e-7, the paper's].
    #[arg(long)]
    pub atol: Option<f64>,
    /// Final time, microseconds [default: 61.5].
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Output folder [default: out/adiabatic_shear]. A folder holding another run's files is
    /// refused unless --replace (or --resume) is given.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Remove another run's files from the output folder before the run (files that are not
    /// a run's are left alone).
    #[arg(long, visible_alias = "force")]
    pub replace: bool,
    /// Thermal softening: affine (Eq. 3.11) or exponential (Sec. 3.6) [default: affine].
    #[arg(long)]
    pub softening: Option<String>,
    /// Thermal softening coefficient a [default: 0.4973].
    #[arg(long)]
    pub a: Option<f64>,
    /// Pair smoothing length: gather, scatter or mean [default: mean].
    #[arg(long)]
    pub pair: Option<String>,
    /// Volumes of the particles at y = 0 and y = 1: mirrored (full cells) or half [default: mirrored].
    #[arg(long)]
    pub boundary_volume: Option<String>,
    /// Elastic derivative pair: adjoint-consistent (v_y the negative adjoint of s_y, with the
    /// diagonal term for consistency), adjoint (exactly energy-conserving) or msph (both by
    /// MSPH) [default: adjoint-consistent].
    #[arg(long)]
    pub elastic_pair: Option<String>,
    /// A file of particle positions, one per line, sorted from 0 to 1 (overrides --particles).
    #[arg(long)]
    pub layout_file: Option<PathBuf>,
    /// Largest BDF order [default: 2].
    #[arg(long)]
    pub max_order: Option<usize>,
    /// Onset threshold beta defining t_ASB (one of 3, 10, 30, 100, 300) [default: 10].
    #[arg(long)]
    pub beta: Option<f64>,
    /// Print one JSON object on stdout (no progress bar, no table).
    #[arg(long)]
    pub json: bool,
    /// Skip the PNG figures.
    #[arg(long)]
    pub no_plots: bool,
    /// A TOML scene file with any of the options above; flags override it.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Simulated time between checkpoints, microseconds [default: 5].
    #[arg(long)]
    pub checkpoint_every: Option<f64>,
    /// Wall-clock time between checkpoints, seconds [default: 60].
    #[arg(long)]
    pub checkpoint_every_s: Option<f64>,
    /// Continue the run whose checkpoint is in the output folder (same options; --t-end
    /// may be later).
    #[arg(long)]
    pub resume: bool,
    /// Skip the checks before the run (the support of the kernel against the slab, and the
    /// spectrum of the linearised elastic part: a growing mode is warned about; about 0.3 s at
    /// 442 particles).
    #[arg(long)]
    pub no_check: bool,
    /// Print the elastic spectrum's extremes before the run, stable or not.
    #[arg(long)]
    pub check_spectrum: bool,
}

/// A scene file: any of the options under their long names with underscores.
#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    particles: Option<usize>,
    kernel: Option<String>,
    h_factor: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    t_end: Option<f64>,
    out: Option<PathBuf>,
    softening: Option<String>,
    a: Option<f64>,
    pair: Option<String>,
    boundary_volume: Option<String>,
    elastic_pair: Option<String>,
    layout_file: Option<PathBuf>,
    max_order: Option<usize>,
    beta: Option<f64>,
    checkpoint_every: Option<f64>,
    checkpoint_every_s: Option<f64>,
}

/// The run the command line and the scene describe.
pub struct Resolved {
    /// The configuration, output folder included.
    pub config: RunConfig,
    /// The output folder.
    pub out: PathBuf,
    /// Simulated time between checkpoints, us.
    pub checkpoint_every_us: f64,
    /// Wall time between checkpoints, s.
    pub checkpoint_every_s: f64,
}

fn pick<T: Clone>(name: &str, options: &[(&str, T)], value: &str) -> Result<T, String> {
    options
        .iter()
        .find(|(n, _)| *n == value)
        .map(|(_, v)| v.clone())
        .ok_or_else(|| {
            let names: Vec<&str> = options.iter().map(|(n, _)| *n).collect();
            format!(
                "--{name} {value:?}: unknown; use one of {}",
                names.join(", ")
            )
        })
}

/// Reads the scene file named by `--scene` (none: the defaults).
///
/// # Errors
/// The file cannot be read or parsed (the message names it).
pub fn scene(cli: &Cli) -> Result<Scene, String> {
    match &cli.scene {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).map_err(|e| format!("--scene {}: {e}", p.display()))?;
            toml::from_str(&text).map_err(|e| format!("--scene {}: {e}", p.display()))
        }
        None => Ok(Scene::default()),
    }
}

/// The run `cli` over `scene` describes.
///
/// # Errors
/// An unknown name or an unreadable layout file, naming the option.
pub fn resolve(cli: &Cli, scene: Scene) -> Result<Resolved, String> {
    let particles = cli.particles.or(scene.particles).unwrap_or(442);
    let mut config = RunConfig::paper(particles).map_err(|e| format!("--particles: {e}"))?;
    let d = config
        .discretisation_mut()
        .expect("RunConfig::paper is an MSPH run");
    if let Some(k) = cli.kernel.clone().or(scene.kernel) {
        d.kernel = k;
    }
    d.h_factor = cli.h_factor.or(scene.h_factor).unwrap_or(d.h_factor);
    if let Some(p) = cli.pair.clone().or(scene.pair) {
        let rules = [
            ("gather", PairSmoothing::Gather),
            ("scatter", PairSmoothing::Scatter),
            ("mean", PairSmoothing::Mean),
        ];
        d.pair = pick("pair", &rules, &p)?;
    }
    if let Some(p) = cli.elastic_pair.clone().or(scene.elastic_pair) {
        let pairs = [
            ("adjoint-consistent", ElasticPair::AdjointConsistent),
            ("adjoint", ElasticPair::Adjoint),
            ("msph", ElasticPair::Msph),
        ];
        d.elastic_pair = pick("elastic-pair", &pairs, &p)?;
    }
    if let Some(b) = cli.boundary_volume.clone().or(scene.boundary_volume) {
        let volumes = [
            ("mirrored", BoundaryVolume::Mirrored),
            ("half", BoundaryVolume::Half),
        ];
        d.boundary_volume = pick("boundary-volume", &volumes, &b)?;
    }
    let a = cli.a.or(scene.a).unwrap_or(Material::paper().softening.a());
    let softening = cli
        .softening
        .clone()
        .or(scene.softening)
        .unwrap_or("affine".into());
    config.material.softening = Softening::by_name(&softening, a).ok_or_else(|| {
        format!("--softening {softening:?}: unknown; use one of affine, exponential")
    })?;
    if let Some(path) = cli.layout_file.clone().or(scene.layout_file) {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("--layout-file {}: {e}", path.display()))?;
        config.layout = text
            .split_whitespace()
            .map(|w| {
                w.parse::<f64>()
                    .map_err(|e| format!("--layout-file {}: {w:?}: {e}", path.display()))
            })
            .collect::<Result<_, _>>()?;
    }
    config.max_order = cli
        .max_order
        .or(scene.max_order)
        .unwrap_or(config.max_order);
    config.primary_beta = cli.beta.or(scene.beta).unwrap_or(config.primary_beta);
    config.rtol = cli.rtol.or(scene.rtol).unwrap_or(config.rtol);
    config.atol = cli.atol.or(scene.atol).unwrap_or(config.atol);
    config.t_end_us = cli.t_end.or(scene.t_end).unwrap_or(config.t_end_us);
    let out = cli
        .out
        .clone()
        .or(scene.out)
        .unwrap_or_else(|| PathBuf::from("out/adiabatic_shear"));
    config.out_dir = Some(out.clone());
    let every_us = cli
        .checkpoint_every
        .or(scene.checkpoint_every)
        .unwrap_or(5.0);
    let every_s = cli
        .checkpoint_every_s
        .or(scene.checkpoint_every_s)
        .unwrap_or(60.0);
    for (name, v) in [
        ("checkpoint-every", every_us),
        ("checkpoint-every-s", every_s),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("--{name} {v}: must be positive and finite"));
        }
    }
    Ok(Resolved {
        config,
        out,
        checkpoint_every_us: every_us,
        checkpoint_every_s: every_s,
    })
}

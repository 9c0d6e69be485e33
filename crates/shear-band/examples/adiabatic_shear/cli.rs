//! The demo's command line: the scene ([`shear_band::scene::Scene`], the same type the scene
//! file is read into, so the two cannot drift apart) and the run's controls, resolved into a
//! [`RunConfig`]. Kept free of the demo's other modules so that the shear band tests can mount
//! it (`#[path]`) and check the parsing.

use clap::Parser;
use shear_band::run::RunConfig;
use shear_band::scene::Scene;
use std::path::PathBuf;

/// The command line.
#[derive(Parser, Debug)]
#[command(
    about = "Adiabatic shear band by MSPH (Batra and Zhang 2004, Sec. 3). Every scene key is an \
             option (--density-kg-m3, --t-end-us, ...); a scene file gives any of them and the \
             options given here override it. Defaults: the paper's run (442 particles, to 61.5 us).",
    allow_negative_numbers = true
)]
pub struct Cli {
    /// The scene: material, loading, initial state, numerics, outputs.
    #[command(flatten)]
    pub scene: Scene,
    /// A TOML scene file (sections [material], [loading], [initial], [numerics], [output];
    /// every run writes its resolved scene as scene.toml into its output folder).
    #[arg(long = "scene", value_name = "FILE")]
    pub scene_file: Option<PathBuf>,
    /// Remove another run's files from the output folder before the run (files that are not
    /// a run's are left alone).
    #[arg(long, visible_alias = "force")]
    pub replace: bool,
    /// Print one JSON object on stdout (no progress bar, no table).
    #[arg(long)]
    pub json: bool,
    /// Skip the PNG figures (as `--plots false`).
    #[arg(long)]
    pub no_plots: bool,
    /// Continue the run whose checkpoint is in the output folder (same options; --t-end-us
    /// may be later).
    #[arg(long)]
    pub resume: bool,
    /// Skip the checks before the run (the support of the kernel against the slab, and the
    /// spectrum of the linearised elastic part: a growing mode is warned about; dense up to
    /// 1000 particles, about 0.3 s at 442; the sparse audit of the slow modes above, about
    /// 0.1 s at 4000).
    #[arg(long)]
    pub no_check: bool,
    /// Print the elastic spectrum's extremes before the run, stable or not.
    #[arg(long)]
    pub check_spectrum: bool,
}

/// The run the command line and the scene describe.
pub struct Resolved {
    /// The configuration, output folder included.
    pub config: RunConfig,
    /// The resolved scene, every field set (written beside the output as `scene.toml`).
    pub scene: Scene,
    /// The output folder.
    pub out: PathBuf,
    /// Simulated time between checkpoints, us.
    pub checkpoint_every_us: f64,
    /// Wall time between checkpoints, s.
    pub checkpoint_every_s: f64,
    /// Whether to draw the figures.
    pub plots: bool,
    /// The scene file's keys that the choices of the command line do not read (left out).
    pub dropped: Vec<String>,
}

/// Reads the scene file named by `--scene` (none: an empty scene, all defaults).
///
/// # Errors
/// The file cannot be read or parsed, or holds an unknown key or a key without its unit (the
/// message names the file and the key).
pub fn scene_file(cli: &Cli) -> Result<Scene, String> {
    match &cli.scene_file {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).map_err(|e| format!("--scene {}: {e}", p.display()))?;
            Scene::from_toml(&text, &p.display().to_string())
                .map_err(|e| format!("--scene {}: {e}", p.display()))
        }
        None => Ok(Scene::default()),
    }
}

/// The run the command line over the scene file `file` describes.
///
/// # Errors
/// A bad value, naming its key (the option is the key with dashes).
pub fn resolve(cli: &Cli, file: Scene) -> Result<Resolved, String> {
    let mut over = cli.scene.clone();
    if cli.no_plots {
        over.output.plots = Some(false);
    }
    // An option the chosen scheme (integrator, layout) does not read is refused; a key of the
    // file that an option's choice does not read is dropped, and said.
    let merged = file.clone().overlay(over.clone());
    let choices = merged.choices();
    over.check_read(&choices).map_err(|e| e.to_string())?;
    let dropped = file
        .not_read(&choices)
        .into_iter()
        .map(|k| format!("the scene file's {k}; it is left out"))
        .collect();
    let (scene, problem) = merged.resolve().map_err(|e| e.to_string())?;
    let config = scene.run_config(&problem).map_err(|e| e.to_string())?;
    let o = &scene.output;
    let (every_us, every_s) = (
        o.checkpoint_every_us.unwrap_or(5.0),
        o.checkpoint_every_s.unwrap_or(60.0),
    );
    for (name, v) in [
        ("output.checkpoint_every_us", every_us),
        ("output.checkpoint_every_s", every_s),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("`{name}` = {v}: must be positive and finite"));
        }
    }
    let out = config
        .out_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/adiabatic_shear"));
    let plots = o.plots.unwrap_or(true);
    Ok(Resolved {
        config,
        scene,
        out,
        checkpoint_every_us: every_us,
        checkpoint_every_s: every_s,
        plots,
        dropped,
    })
}

//! The output folder of a run: created if needed, and never a mix of two runs' files. A run
//! refuses a folder holding another run's files unless told to replace them, and then removes
//! them first ([`prepare_out_dir`]).

use super::observers::{ARRIVALS_FILE, ENERGY_FILE, HISTORY_FILE};
use super::RunConfig;
use crate::checkpoint::{self, config_fingerprint};
use crate::ShearBandError;
use std::path::{Path, PathBuf};

/// The file in which a run records which configuration wrote the folder.
pub const MANIFEST_FILE: &str = "run.txt";

/// Whether `name` is one of the files a run (or the demo's figures) writes: the CSV files, the
/// snapshots `snapshot_*us.csv`, the checkpoint, the manifest, the resolved scene, the figures
/// `fig*.png`.
pub fn is_run_file(name: &str) -> bool {
    let checkpoint_tmp = format!("{}.tmp", checkpoint::FILE_NAME);
    [
        HISTORY_FILE,
        ENERGY_FILE,
        ARRIVALS_FILE,
        checkpoint::FILE_NAME,
        checkpoint_tmp.as_str(),
        MANIFEST_FILE,
        super::SCENE_FILE,
    ]
    .contains(&name)
        || (name.starts_with("snapshot_") && name.ends_with("us.csv"))
        || (name.starts_with("fig") && name.ends_with(".png"))
}

fn manifest(config: &RunConfig) -> String {
    format!(
        "msph-shear-band-run 1\nconfiguration {:016x}\nt_end_us {:?}\n",
        config_fingerprint(config),
        config.t_end_us
    )
}

/// The run files in `dir`, sorted.
fn run_files(dir: &Path) -> Result<Vec<PathBuf>, ShearBandError> {
    let folder = |why: String| ShearBandError::OutputFolder {
        path: dir.to_path_buf(),
        why,
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| folder(format!("cannot list it: {e}")))?
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_str().is_some_and(is_run_file))
        .map(|e| e.path())
        .collect();
    files.sort();
    Ok(files)
}

/// Prepares [`RunConfig::out_dir`] for a run (nothing without one): creates it, and
/// - resuming (`resume`): keeps it as it is (the checkpoint decides whether it matches);
/// - otherwise, if it holds run files ([`is_run_file`]): removes them when they are this very
///   run's (the same configuration and final time, by the manifest [`MANIFEST_FILE`]: running
///   the same command again) or when `replace` is set; refuses otherwise.
///
/// Then writes the manifest. Files that are not run files are left alone.
///
/// # Errors
/// [`ShearBandError::OutputFolder`] naming the folder: it cannot be created or written, it is
/// a file, or it holds another run's files and `replace` is not set.
pub fn prepare_out_dir(
    config: &RunConfig,
    resume: bool,
    replace: bool,
) -> Result<(), ShearBandError> {
    let Some(dir) = &config.out_dir else {
        return Ok(());
    };
    let folder = |why: String| ShearBandError::OutputFolder {
        path: dir.clone(),
        why,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(folder(
            "exists and is not a folder: give --out a folder (it is created if missing)".into(),
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| folder(format!("cannot create it: {e}")))?;
    let manifest_path = dir.join(MANIFEST_FILE);
    if !resume {
        let files = run_files(dir)?;
        let same_run = std::fs::read_to_string(&manifest_path).is_ok_and(|m| m == manifest(config));
        if !(files.is_empty() || same_run || replace) {
            let names: Vec<String> = files
                .iter()
                .take(4)
                .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                .collect();
            let more = if files.len() > 4 {
                format!(" and {} more", files.len() - 4)
            } else {
                String::new()
            };
            return Err(folder(format!(
                "holds the files of another run ({}{more}); pass --replace to remove them first, --resume to continue that run, or choose another --out",
                names.join(", ")
            )));
        }
        for f in files {
            std::fs::remove_file(&f)
                .map_err(|e| folder(format!("cannot remove {}: {e}", f.display())))?;
        }
    }
    std::fs::write(&manifest_path, manifest(config))
        .map_err(|e| folder(format!("cannot write {}: {e}", manifest_path.display())))?;
    Ok(())
}

//! The output folder: a run refuses a folder holding another run's files unless told to
//! replace them (and then removes them first); a repeated identical run replaces its own; every
//! error names the folder.

use shear_band::run::{prepare_out_dir, RunConfig, MANIFEST_FILE};
use shear_band::ShearBandError;
use std::path::PathBuf;

fn config(dir: &std::path::Path) -> RunConfig {
    let mut c = RunConfig::paper(198).unwrap();
    c.out_dir = Some(dir.to_path_buf());
    c
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("msph-outdir-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn another_runs_folder_is_refused_unless_replaced() {
    let dir = temp("other");
    let c = config(&dir);
    prepare_out_dir(&c, false, false).unwrap();
    for f in ["history_y0.csv", "snapshot_060.50us.csv", "fig6_band.png"] {
        std::fs::write(dir.join(f), "old").unwrap();
    }
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    // The same run again: its own files are replaced.
    prepare_out_dir(&c, false, false).unwrap();
    assert!(!dir.join("history_y0.csv").exists());
    for f in ["history_y0.csv", "snapshot_060.50us.csv"] {
        std::fs::write(dir.join(f), "old").unwrap();
    }
    // Another run (another tolerance) is refused, naming the folder and the fix.
    let mut other = c.clone();
    other.rtol = 1e-8;
    let e = prepare_out_dir(&other, false, false).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, ShearBandError::OutputFolder { .. }), "{msg}");
    assert!(
        msg.contains(&dir.display().to_string()) && msg.contains("--replace"),
        "{msg}"
    );
    assert!(dir.join("history_y0.csv").exists());
    // Replaced: the run files go, the others stay.
    prepare_out_dir(&other, false, true).unwrap();
    assert!(!dir.join("history_y0.csv").exists());
    assert!(!dir.join("snapshot_060.50us.csv").exists());
    assert!(dir.join("notes.txt").exists() && dir.join(MANIFEST_FILE).exists());
    // Resuming keeps the files (the checkpoint decides).
    std::fs::write(dir.join("history_y0.csv"), "old").unwrap();
    prepare_out_dir(&c, true, false).unwrap();
    assert!(dir.join("history_y0.csv").exists());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn unusable_folders_are_named() {
    // A file.
    let file = std::env::temp_dir().join(format!("msph-outdir-{}-file", std::process::id()));
    std::fs::write(&file, "x").unwrap();
    let e = prepare_out_dir(&config(&file), false, false).unwrap_err();
    assert!(e.to_string().contains(&file.display().to_string()), "{e}");
    assert!(e.to_string().contains("not a folder"), "{e}");
    let _ = std::fs::remove_file(&file);
    // A place where no folder can be made.
    let proc = PathBuf::from("/proc/msph-no-such/x");
    let e = prepare_out_dir(&config(&proc), false, false).unwrap_err();
    assert!(e.to_string().contains("/proc/msph-no-such/x"), "{e}");
}

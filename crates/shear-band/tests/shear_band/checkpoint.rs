//! A run stopped and resumed from its checkpoints gives the same results as the uninterrupted
//! run, to the last bit: the checkpoint stores every `f64` by its bits and the integrator's
//! whole state (msph's `BdfSnapshot` or `RadauSnapshot` through serde), and nothing else
//! enters the arithmetic.
//!
//! The 198-particle layout to 60.5 us (about 0.6 s a run): through the elastic transient, the
//! change to the fine history interval at 60 us and the onset of the band (t_ASB = 60.357 us
//! at beta = 10), so the checkpoints hold onsets found and not yet found.

use shear_band::checkpoint::{self, CheckpointError};
use shear_band::run::{run_controlled, RunConfig, RunControl, RunSummary, TimeIntegrator};
use shear_band::ShearBandError;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

fn config(dir: &str) -> RunConfig {
    config_with(dir, TimeIntegrator::Bdf)
}

fn config_with(dir: &str, integrator: TimeIntegrator) -> RunConfig {
    let mut c = RunConfig::paper(198).unwrap();
    c.integrator = integrator;
    c.t_end_us = 60.5;
    c.snapshot_times_us = vec![0.0, 20.0, 40.0, 60.4, 60.5];
    let out =
        std::env::temp_dir().join(format!("msph-checkpoint-test-{}-{dir}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    c.out_dir = Some(out);
    c
}

/// Runs `c`, setting the stop flag at the first output time at or after `stop_at_us`.
fn run_until(c: &RunConfig, resume: bool, stop_at_us: Option<f64>) -> RunSummary {
    let stop = Arc::new(AtomicBool::new(false));
    let control = RunControl::new(Some(7.0), None, resume, Some(stop.clone()));
    run_controlled(c, &control, &mut |p| {
        if stop_at_us.is_some_and(|t| p.t_us >= t) {
            stop.store(true, Ordering::SeqCst);
        }
    })
    .unwrap()
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Stopped at 30 us and at 60.4 us (after the beta = 10 onset, before the steeper ones) and
/// resumed each time: the history, the energy balance, the onsets, the front's arrivals, the
/// snapshots, the integrator's counters and the CSV files are bit-identical to the
/// uninterrupted run's. BDF.
#[test]
fn stopped_and_resumed_run_is_bit_identical() {
    stopped_and_resumed(TimeIntegrator::Bdf);
}

/// The same with Radau IIA: its state (collocation polynomial, Jacobian, the step size its
/// factors were computed for, controller memory) is restored bit for bit.
#[test]
fn stopped_and_resumed_radau_run_is_bit_identical() {
    stopped_and_resumed(TimeIntegrator::Radau);
}

fn stopped_and_resumed(integrator: TimeIntegrator) {
    let name = integrator.name();
    let a_cfg = config_with(&format!("a-{name}"), integrator);
    let a = run_controlled(&a_cfg, &RunControl::default(), &mut |_| {}).unwrap();
    assert!(a.failure.is_none() && !a.stopped);
    assert!(a.t_asb_us.is_some(), "the band initiates before 60.5 us");

    let b_cfg = config_with(&format!("b-{name}"), integrator);
    let b1 = run_until(&b_cfg, false, Some(30.0));
    assert!(
        b1.stopped && b1.t_reached_us >= 29.99 && b1.t_reached_us < 30.2,
        "{} {} {:?}",
        b1.stopped,
        b1.t_reached_us,
        b1.failure
    );
    let b2 = run_until(&b_cfg, true, Some(60.4));
    assert!(b2.stopped);
    // The output time as listed (k * 0.1 us) against the one recovered from the state's time.
    assert!((b2.resumed_from_us.unwrap() - b1.t_reached_us).abs() < 1e-9);
    let b = run_until(&b_cfg, true, None);
    assert!(!b.stopped && b.failure.is_none());

    assert_eq!(a.history.len(), b.history.len());
    for (ra, rb) in a.history.iter().zip(&b.history) {
        assert!(same_bits(ra, rb), "history {ra:?} vs {rb:?}");
    }
    assert_eq!(a.energy, b.energy);
    assert_eq!(a.onsets, b.onsets);
    assert_eq!(a.t_asb_us, b.t_asb_us);
    assert_eq!(a.work, b.work);
    assert_eq!(a.arrivals.betas, b.arrivals.betas);
    for (ta, tb) in a.arrivals.arrivals.iter().zip(&b.arrivals.arrivals) {
        assert!(same_bits(ta, tb), "front arrivals differ");
    }
    assert_eq!(a.snapshots.len(), b.snapshots.len());
    for (sa, sb) in a.snapshots.iter().zip(&b.snapshots) {
        for (fa, fb) in [
            (&sa.v, &sb.v),
            (&sa.s, &sb.s),
            (&sa.theta, &sb.theta),
            (&sa.psi, &sb.psi),
            (&sa.gamma_p, &sb.gamma_p),
        ] {
            assert!(same_bits(fa, fb), "snapshot at {} us differs", sa.t_us());
        }
    }
    let dir = |c: &RunConfig| -> PathBuf { c.out_dir.clone().unwrap() };
    for f in [
        "history_y0.csv",
        "energy.csv",
        "snapshot_060.50us.csv",
        "front_arrivals.csv",
    ] {
        let fa = std::fs::read(dir(&a_cfg).join(f)).unwrap();
        let fb = std::fs::read(dir(&b_cfg).join(f)).unwrap();
        assert!(fa == fb, "{f} differs");
    }
    let _ = std::fs::remove_dir_all(dir(&a_cfg));
    let _ = std::fs::remove_dir_all(dir(&b_cfg));
}

/// A checkpoint is refused, with a typed error, when it was written by another configuration,
/// is truncated (a process killed while writing it leaves only the temporary file, but a
/// truncated copy must not be taken for a checkpoint either), or is missing.
#[test]
fn bad_checkpoints_are_refused() {
    let mut c = config("bad");
    c.t_end_us = 2.0;
    let s = run_until(&c, false, None);
    assert!(s.checkpoints_written >= 1);
    let dir = c.out_dir.clone().unwrap();
    let path = checkpoint::path(&dir);
    assert!(checkpoint::load(&dir, &c).is_ok());
    // Another configuration.
    let mut other = c.clone();
    other.rtol = 1e-8;
    let e = checkpoint::load(&dir, &other).unwrap_err();
    assert!(e.to_string().contains("other options: rtol"), "{e}");
    // A later end time is the same configuration.
    let mut later = c.clone();
    later.t_end_us = 5.0;
    assert!(checkpoint::load(&dir, &later).is_ok());
    // Truncated.
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, &text[..text.len() / 2]).unwrap();
    let e = checkpoint::load(&dir, &c).unwrap_err();
    assert!(e.to_string().contains("checkpoint"), "{e}");
    // Missing.
    std::fs::remove_file(&path).unwrap();
    let control = RunControl::new(None, None, true, None);
    let e = run_controlled(&c, &control, &mut |_| {}).unwrap_err();
    assert!(
        matches!(
            e,
            ShearBandError::Checkpoint(CheckpointError::Missing { .. })
        ),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// A completed run to 30 us continued to 60.5 us gives the uninterrupted run to 60.5 us bit
/// for bit: the integrator is never stopped at the final time (output times are
/// interpolated), so its steps do not depend on where the first run ended.
#[test]
fn extended_run_is_bit_identical() {
    let a_cfg = config("full");
    let a = run_controlled(&a_cfg, &RunControl::default(), &mut |_| {}).unwrap();
    let mut c = config("later");
    c.t_end_us = 30.0;
    let first = run_until(&c, false, None);
    assert!(!first.stopped && first.checkpoints_written >= 1);
    c.t_end_us = 60.5;
    let b = run_until(&c, true, None);
    assert_eq!(a.t_asb_us, b.t_asb_us);
    assert_eq!(a.onsets, b.onsets);
    assert_eq!(a.work, b.work);
    assert_eq!(a.energy, b.energy);
    assert_eq!(a.history.len(), b.history.len());
    for (ra, rb) in a.history.iter().zip(&b.history) {
        assert!(same_bits(ra, rb), "history {ra:?} vs {rb:?}");
    }
    for f in ["history_y0.csv", "energy.csv", "snapshot_060.50us.csv"] {
        let fa = std::fs::read(a_cfg.out_dir.as_ref().unwrap().join(f)).unwrap();
        let fb = std::fs::read(c.out_dir.as_ref().unwrap().join(f)).unwrap();
        assert!(fa == fb, "{f} differs");
    }
    let _ = std::fs::remove_dir_all(a_cfg.out_dir.unwrap());
    let _ = std::fs::remove_dir_all(c.out_dir.unwrap());
}

/// One digit changed in the integrator's state (the first value of the Nordsieck history in
/// the `integrator_state` item, still valid JSON and a valid bit pattern): the checksum
/// refuses the checkpoint with [`CheckpointError::Corrupt`], and `--resume` fails with it
/// instead of continuing from a wrong state.
#[test]
fn corrupted_checkpoint_is_refused() {
    let mut c = config("corrupt");
    c.t_end_us = 2.0;
    run_until(&c, false, None);
    let dir = c.out_dir.clone().unwrap();
    let path = checkpoint::path(&dir);
    let text = std::fs::read_to_string(&path).unwrap();
    let line = text
        .lines()
        .position(|l| l.starts_with("integrator_state "))
        .unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    // The last digit of the first Nordsieck value.
    let at = lines[line].find("\"zn\":[[").unwrap() + 7;
    let end = at + lines[line][at..].find([',', ']']).unwrap();
    let last = lines[line].as_bytes()[end - 1];
    let digit = if last == b'0' { "1" } else { "0" };
    lines[line].replace_range(end - 1..end, digit);
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let e = checkpoint::load(&dir, &c).unwrap_err();
    assert!(matches!(e, CheckpointError::Corrupt { .. }), "{e}");
    assert!(e.to_string().contains(&path.display().to_string()), "{e}");
    let control = RunControl::new(None, None, true, None);
    let e = run_controlled(&c, &control, &mut |_| {}).unwrap_err();
    assert!(
        matches!(
            e,
            ShearBandError::Checkpoint(CheckpointError::Corrupt { .. })
        ),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// A resume with another option names it (with both values), and a final time before the
/// checkpoint's is refused in microseconds.
#[test]
fn resume_errors_name_the_option_in_microseconds() {
    let mut c = config("options");
    c.t_end_us = 2.0;
    run_until(&c, false, None);
    let dir = c.out_dir.clone().unwrap();
    let mut other = c.clone();
    other.rtol = 1e-8;
    other.discretisation_mut().unwrap().h_factor = 2.0;
    let e = checkpoint::load(&dir, &other).unwrap_err();
    let CheckpointError::OtherConfiguration { differences, .. } = &e else {
        panic!("{e}");
    };
    assert_eq!(differences.len(), 2, "{differences:?}");
    assert!(
        differences[0].starts_with("h-factor: checkpoint 1.5, this run 2.0"),
        "{e}"
    );
    assert!(
        differences[1].starts_with("rtol: checkpoint 1e-7, this run 1e-8"),
        "{e}"
    );
    let mut earlier = c.clone();
    earlier.t_end_us = 1.0;
    let e = checkpoint::load(&dir, &earlier).unwrap_err();
    assert!(
        matches!(e, CheckpointError::EndBeforeCheckpoint { .. }),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("t_end = 1 us") && msg.contains("2.0000 us"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// `text` (a checkpoint) with the version `version` in its first line, and its own checksum.
fn as_version(text: &str, version: usize) -> String {
    let body_end = text.trim_end().rfind('\n').unwrap() + 1;
    let body = &text[..body_end];
    let first = body.find('\n').unwrap();
    let body = format!("msph-shear-band-checkpoint {version}{}", &body[first..]);
    let crc = crc32fast::hash(body.as_bytes());
    format!("{body}crc32 1 {crc:08x}\n")
}

/// A checkpoint of the versions before the integrator's state was serialised whole (3 and 4,
/// with its `bdf_*` / `radau_*` items) or of an unknown version is refused with
/// [`CheckpointError::UnsupportedVersion`] naming its version and the path; a BDF checkpoint
/// resumed by a Radau run is refused naming the option.
#[test]
fn older_versions_and_other_integrators() {
    let mut c = config("versions");
    c.t_end_us = 2.0;
    run_until(&c, false, None);
    let dir = c.out_dir.clone().unwrap();
    let path = checkpoint::path(&dir);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with(&format!(
        "msph-shear-band-checkpoint {}\n",
        checkpoint::VERSION
    )));
    let current = checkpoint::load(&dir, &c).unwrap();
    // The rewritten header with the same version reads as the same state.
    std::fs::write(&path, as_version(&text, checkpoint::VERSION)).unwrap();
    // (Compared by Debug: the front arrivals not yet seen are NaN.)
    let again = checkpoint::load(&dir, &c).unwrap();
    assert_eq!(format!("{again:?}"), format!("{current:?}"));
    // A state of another shape (a field renamed), its checksum intact: refused naming the
    // item and the field.
    std::fs::write(&path, as_version(&text.replace("\"zn\":", "\"zz\":"), 5)).unwrap();
    let e = checkpoint::load(&dir, &c).unwrap_err();
    assert!(matches!(e, CheckpointError::Malformed { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("integrator_state") && msg.contains("`zn`"),
        "{msg}"
    );
    for old in [2, 3, 4, 6] {
        std::fs::write(&path, as_version(&text, old)).unwrap();
        let e = checkpoint::load(&dir, &c).unwrap_err();
        assert!(
            matches!(e, CheckpointError::UnsupportedVersion { found, .. } if found == old),
            "{e}"
        );
        let msg = e.to_string();
        assert!(
            msg.contains(&format!("version {old}")) && msg.contains(&path.display().to_string()),
            "{msg}"
        );
    }
    std::fs::write(&path, &text).unwrap();
    let mut radau = c.clone();
    radau.integrator = TimeIntegrator::Radau;
    let e = checkpoint::load(&dir, &radau).unwrap_err();
    assert!(
        e.to_string()
            .contains("other options: integrator: checkpoint bdf, this run radau"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

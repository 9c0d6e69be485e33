//! Memory does not grow with the final time: the output times are generated as the run goes
//! and the history kept in memory is bounded. Measured by counting the bytes allocated on the
//! test's own thread (a counting global allocator: other tests run on other threads), for a
//! run stopped at its first output time with `t_end = 61.5 us` and with `t_end = 1e7 us`
//! (1e8 output times at 0.1 us: listing them up front took 1.6 GB).

use shear_band::run::{run_controlled, History, RunConfig, RunControl};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

struct Counting;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn account(delta: isize) {
    let _ = LIVE.try_with(|live| {
        let now = live.get() + delta;
        live.set(now);
        let _ = PEAK.try_with(|p| p.set(p.get().max(now)));
    });
}

// SAFETY: every call is forwarded to the system allocator unchanged; the counters are
// thread-local cells with constant initialisers (no allocation, no destructor).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        account(layout.size() as isize);
        // SAFETY: the caller's contract for `alloc`, passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        account(-(layout.size() as isize));
        // SAFETY: as for `alloc`.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        account(new_size as isize - layout.size() as isize);
        // SAFETY: as for `alloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The peak bytes allocated on this thread by `f`, above what was live before it.
fn peak_of(f: impl FnOnce()) -> isize {
    let base = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(base));
    f();
    PEAK.with(Cell::get) - base
}

fn stopped_at_first_output(t_end_us: f64, name: &str) -> isize {
    let mut c = RunConfig::paper(198).unwrap();
    c.t_end_us = t_end_us;
    let dir = std::env::temp_dir().join(format!("msph-memory-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    c.out_dir = Some(dir.clone());
    let stop = Arc::new(AtomicBool::new(true));
    let control = RunControl::new(None, None, false, Some(stop));
    let peak = peak_of(|| {
        let s = run_controlled(&c, &control, &mut |_| {}).unwrap();
        assert!(s.stopped && s.t_reached_us == 0.0);
    });
    let _ = std::fs::remove_dir_all(dir);
    peak
}

/// The run to 1e7 us allocates, up to its first output, within 1 MB of the run to 61.5 us
/// (the model, the integrator and the checkpoint text are the same; an up-front list of output
/// times would add 1.6 GB).
#[test]
fn memory_does_not_grow_with_the_final_time() {
    let short = stopped_at_first_output(61.5, "short");
    let long = stopped_at_first_output(1e7, "long");
    eprintln!("peak bytes: t_end 61.5 us {short}, 1e7 us {long}");
    assert!(long < short + (1 << 20), "{long} against {short}");
}

/// The output times of a run to 1e7 us are generated lazily and in order, with the fine
/// interval from 60 us, and the snapshots among them.
#[test]
fn output_times_are_generated_as_the_run_goes() {
    let mut c = RunConfig::paper(198).unwrap();
    c.t_end_us = 1e7;
    let peak = peak_of(|| {
        let mut times = c.output_times(59.95);
        assert_eq!(times.next(), Some((60.0, false)));
        assert!((times.next().unwrap().0 - 60.002).abs() < 1e-12);
        let snap = times.find(|t| t.1).unwrap();
        assert!((snap.0 - 60.5).abs() < 1e-12, "{snap:?}");
    });
    assert!(peak < 4096, "{peak} bytes");
    // The default run: 600 coarse + 751 fine times, the snapshots merged into them.
    c.t_end_us = 61.5;
    let times: Vec<_> = c.output_times(f64::NEG_INFINITY).collect();
    assert_eq!(times.len(), 600 + 751);
    assert_eq!(times.iter().filter(|t| t.1).count(), 14);
    assert!(times.windows(2).all(|w| w[1].0 > w[0].0));
}

/// The history kept in memory stays within its capacity and evenly thinned.
#[test]
fn history_in_memory_is_bounded() {
    let mut h = History::new();
    let n = 5 * History::CAPACITY + 123;
    for k in 0..n {
        h.push([k as f64; 7]);
    }
    assert!(h.rows.len() <= History::CAPACITY);
    assert_eq!(h.stride, 8);
    assert!(h
        .rows
        .iter()
        .enumerate()
        .all(|(i, r)| r[0] == (i * 8) as f64));
}

//! The Rust side of the bindings' build benchmark (`examples/bench_build.py` runs it): reads
//! `DIR/positions.bin` (`n x 2` float64) and times, `REPEAT` times after one warm-up, the
//! build that the Python side times: `Cloud::from_positions`, the gradient and the Laplacian
//! at order 2 with the default options, and the matrices (`Operators::into_matrices`).
//! Prints the wall and CPU seconds (all threads: `/proc/self/stat`'s user and system time, in
//! the kernel's fixed 1/100 s ticks) of each timed build, one build per line.
//!
//! ```text
//! bench_build DIR REPEAT
//! ```

use msph::cloud::Cloud;
use msph::kernel::GaussianPolynomial;
use msph::operators::{Derivative, OperatorBuilder};
use std::time::Instant;

fn build(p: &[[f64; 2]]) -> Result<usize, msph::MsphError> {
    let cloud = Cloud::from_positions(p.to_vec())?;
    let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
        .gradient()
        .request(Derivative::Laplacian)
        .build()?;
    let m = ops.into_matrices()?;
    Ok(m.iter().map(|(_, a)| a.pattern().nnz()).sum())
}

/// The process's CPU seconds, all threads, user and system (0 where `/proc` is absent).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // The fields after the command name, which is in parentheses and may hold spaces.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|v| v.parse().ok())
        .collect();
    f.iter().sum::<f64>() / 100.0
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, dir, repeat] = args.as_slice() else {
        return Err("usage: bench_build DIR REPEAT".into());
    };
    let raw = std::fs::read(std::path::Path::new(dir).join("positions.bin"))?;
    let flat: Vec<f64> = raw
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    let p: Vec<[f64; 2]> = flat.chunks_exact(2).map(|r| [r[0], r[1]]).collect();
    build(&p)?;
    for _ in 0..repeat.parse::<usize>()? {
        let (t, c) = (Instant::now(), cpu_seconds());
        let nnz = build(&p)?;
        std::hint::black_box(nnz);
        println!("{} {}", t.elapsed().as_secs_f64(), cpu_seconds() - c);
    }
    Ok(())
}

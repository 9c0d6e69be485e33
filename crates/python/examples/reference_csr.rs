//! The operators of a cloud through the Rust API alone, written as raw little-endian arrays:
//! the reference the Python tests compare the bindings against, bit for bit.
//!
//! ```text
//! reference_csr DIR DIM
//! ```
//!
//! Reads `DIR/positions.bin` (`n x DIM` float64, row-major) and writes, for each case below,
//! `DIR/<case>_<output>_{indptr,indices}.bin` (uint64) and `DIR/<case>_<output>_data.bin`
//! (float64), `DIR/<case>_<output>_offset.bin` where the case has one, the cloud's estimated
//! `DIR/volumes.bin` and `DIR/h.bin`, and `DIR/errors.txt`, one line per bad input: the
//! library's message for it.
//!
//! Cases (2D clouds in the unit square; the Python tests build the same):
//! - `plain`: `Cloud::from_positions`, the Gaussian kernel, order 2, default options;
//!   outputs `dx`, `dy`, `laplacian` (`Operators::into_matrices`).
//! - `mirror`: the same cloud with mirror planes `x = 0` and `y = 0`, the Laplacian for a
//!   field even across the first plane and held at 0.5 on the second
//!   (`Operators::operator`), quartic kernel, order 1 CSPM for `dx`.

use msph::cloud::Cloud;
use msph::kernel::kernel_by_name;
use msph::neighbours::{MirrorPlane, Parity};
use msph::operators::{Derivative, OperatorBuilder};
use msph::sparse::CsrMatrix;
use std::path::Path;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn write_u64(path: &Path, x: &[usize]) -> Res<()> {
    let b: Vec<u8> = x.iter().flat_map(|&v| (v as u64).to_le_bytes()).collect();
    Ok(std::fs::write(path, b)?)
}

fn write_f64(path: &Path, x: &[f64]) -> Res<()> {
    let b: Vec<u8> = x.iter().flat_map(|v| v.to_le_bytes()).collect();
    Ok(std::fs::write(path, b)?)
}

fn write_csr(dir: &Path, stem: &str, m: &CsrMatrix) -> Res<()> {
    write_u64(
        &dir.join(format!("{stem}_indptr.bin")),
        m.pattern().row_ptr(),
    )?;
    write_u64(
        &dir.join(format!("{stem}_indices.bin")),
        m.pattern().col_idx(),
    )?;
    write_f64(&dir.join(format!("{stem}_data.bin")), m.values())
}

fn name(d: Derivative) -> &'static str {
    match d {
        Derivative::D(0) => "dx",
        Derivative::D(1) => "dy",
        Derivative::Laplacian => "laplacian",
        _ => "other",
    }
}

/// The library's message for each bad input the Python tests give, one per line.
fn errors(cloud: &Cloud<2>) -> Vec<String> {
    let mut p = cloud.positions().to_vec();
    p[3][1] = f64::NAN;
    let nan = Cloud::from_positions(p).expect_err("a NaN position");
    let dim =
        Cloud::<4>::new(vec![[0.0; 4]; 3], vec![1.0; 3], vec![1.0; 3]).expect_err("a 4D cloud");
    let kernel = kernel_by_name("gaussian").expect("a kernel");
    let order = OperatorBuilder::new(cloud, &kernel)
        .order(16)
        .request(Derivative::Laplacian)
        .build()
        .expect_err("order 16, above the basis limit");
    let low = OperatorBuilder::new(cloud, &kernel)
        .order(1)
        .request(Derivative::Laplacian)
        .build()
        .expect_err("a Laplacian at order 1");
    let n = cloud.len();
    let vol = Cloud::new(cloud.positions().to_vec(), vec![1.0; n - 1], vec![0.1; n])
        .expect_err("one volume short");
    let mut h = cloud.smoothing_lengths().to_vec();
    h[7] = -1.0;
    let bad_h = Cloud::new(cloud.positions().to_vec(), cloud.volumes().to_vec(), h)
        .expect_err("a negative h");
    let inside = OperatorBuilder::new(cloud, &kernel)
        .mirror(MirrorPlane::new(0, 0.5))
        .request(Derivative::Laplacian)
        .build()
        .expect_err("a plane inside the cloud");
    [nan, dim, order, low, vol, bad_h, inside]
        .iter()
        .map(|e| e.to_string())
        .collect()
}

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().collect();
    let [_, dir, dim] = args.as_slice() else {
        return Err("usage: reference_csr DIR DIM".into());
    };
    if dim != "2" {
        return Err("reference_csr writes the 2D cases only".into());
    }
    let dir = Path::new(dir);
    let raw = std::fs::read(dir.join("positions.bin"))?;
    let flat: Vec<f64> = raw
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    let positions: Vec<[f64; 2]> = flat.chunks_exact(2).map(|r| [r[0], r[1]]).collect();
    let cloud = Cloud::from_positions(positions)?;
    write_f64(&dir.join("volumes.bin"), cloud.volumes())?;
    write_f64(&dir.join("h.bin"), cloud.smoothing_lengths())?;

    let gaussian = kernel_by_name("gaussian").ok_or("gaussian")?;
    let plain = OperatorBuilder::new(&cloud, &gaussian)
        .gradient()
        .request(Derivative::Laplacian)
        .build()?;
    for (d, m) in plain.into_matrices()? {
        write_csr(dir, &format!("plain_{}", name(d)), &m)?;
    }

    let quartic = kernel_by_name("quartic").ok_or("quartic")?;
    let parities = [Parity::Even, Parity::OddAbout(0.5)];
    let mirror = OperatorBuilder::new(&cloud, &quartic)
        .mirror(MirrorPlane::new(0, 0.0))
        .mirror(MirrorPlane::new(1, 0.0))
        .request(Derivative::Laplacian)
        .build()?;
    let lap = mirror.operator(Derivative::Laplacian, &parities)?;
    write_csr(dir, "mirror_laplacian", &lap.matrix)?;
    write_f64(&dir.join("mirror_laplacian_offset.bin"), &lap.offset)?;
    let cspm = OperatorBuilder::new(&cloud, &quartic)
        .order(1)
        .mirror(MirrorPlane::new(0, 0.0))
        .mirror(MirrorPlane::new(1, 0.0))
        .request(Derivative::D(0))
        .build()?;
    let dx = cspm.operator(Derivative::D(0), &parities)?;
    write_csr(dir, "mirror_dx", &dx.matrix)?;
    write_f64(&dir.join("mirror_dx_offset.bin"), &dx.offset)?;

    std::fs::write(dir.join("errors.txt"), errors(&cloud).join("\n") + "\n")?;
    Ok(())
}

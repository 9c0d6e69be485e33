//! Fingerprints of the operator weights: a 64-bit FNV-1a hash of the raw bits of every weight
//! (and of the neighbour pattern) of the builds on the validation clouds, one line per build,
//! then the hash of all lines. Two commits whose output agrees build bit-identical weights.
//!
//! ```text
//! cargo run --release --example weight_fingerprint
//! ```
//!
//! The builds: 1D lattice, jittered and graded boxes (with and without mirror planes at the
//! ends), 2D and 3D lattice, jittered and graded boxes and the random, Halton and clustered
//! scatter clouds; Taylor orders 0, 1, 2 (each with every output it can give: the value, the
//! first derivatives, the second derivatives and the Laplacian); the paper's system (Eq. 2.5),
//! the least-squares form and the default (Eq. 2.5 with the truncation fit in 2D and 3D); the
//! moment system's own weights and the default stability pass. Builds that fail print their
//! error, which is hashed too.

use msph::operators::{MomentSystem, Stability};
use msph::prelude::*;
use msph::validation::{unit_box, CloudKind, Scatter};

/// FNV-1a over 64-bit words.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn bytes(&mut self, s: &[u8]) {
        for &b in s {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}

fn requests(dim: usize, order: usize) -> Vec<Derivative> {
    let mut r = vec![Derivative::Value];
    if order >= 1 {
        r.extend((0..dim).map(Derivative::D));
    }
    if order >= 2 {
        for a in 0..dim {
            for b in a..dim {
                r.push(Derivative::D2(a, b));
            }
        }
        r.push(Derivative::Laplacian);
    }
    r
}

fn hash_build<const D: usize>(
    cloud: &Cloud<D>,
    order: usize,
    system: Option<MomentSystem>,
    stability: Option<Stability>,
    planes: &[MirrorPlane],
) -> (u64, String) {
    let mut b = OperatorBuilder::new(cloud, &GaussianPolynomial)
        .order(order)
        .requests(requests(D, order));
    if let Some(s) = system {
        b = b.moment_system(s);
    }
    if let Some(s) = stability {
        b = b.stability(s);
    }
    for &p in planes {
        b = b.mirror(p);
    }
    let mut h = Fnv::new();
    match b.build() {
        Ok(ops) => {
            let p = ops.pattern();
            for &c in p.col_idx() {
                h.word(c as u64);
            }
            for &r in p.row_ptr() {
                h.word(r as u64);
            }
            for d in requests(D, order) {
                for w in ops.weights(d).expect("requested") {
                    h.word(w.to_bits());
                }
            }
            (h.0, format!("{} stencils", ops.len()))
        }
        Err(e) => {
            let s = format!("error: {e}");
            h.bytes(s.as_bytes());
            (h.0, s)
        }
    }
}

fn clouds<const D: usize>(n_axis: usize, n_scatter: usize) -> Vec<(String, Cloud<D>)> {
    let mut out = Vec::new();
    for kind in [
        CloudKind::Uniform,
        CloudKind::Jittered {
            amplitude: 0.4,
            seed: 7,
        },
        CloudKind::Graded { strength: 0.5 },
    ] {
        let b = unit_box::<D>(n_axis, kind).expect("box");
        let cloud = if D == 1 {
            let x: Vec<f64> = b.positions.iter().map(|p| p[0]).collect();
            let h = smoothing_lengths_1d(&x, 1.5).expect("distinct");
            Cloud::new(b.positions.clone(), b.volumes.clone(), h).expect("cloud")
        } else {
            b.cloud(1.3).expect("cloud")
        };
        out.push((kind.name().to_string(), cloud));
    }
    if D > 1 {
        for s in [
            Scatter::Random { seed: 11 },
            Scatter::Halton,
            Scatter::Clustered { seed: 13 },
        ] {
            let p = s.points::<D>(n_scatter);
            let v = if matches!(s, Scatter::Clustered { .. }) {
                volumes_knn(&p, msph::cloud::VOLUME_NEIGHBOURS[D - 1]).expect("distinct")
            } else {
                vec![1.0 / n_scatter as f64; n_scatter]
            };
            let h = smoothing_lengths_knn(&p, if D == 2 { 1.3 } else { 1.0 }).expect("distinct");
            out.push((s.name().to_string(), Cloud::new(p, v, h).expect("cloud")));
        }
    }
    out
}

fn run<const D: usize>(n_axis: usize, n_scatter: usize, all: &mut Fnv) {
    let systems = [
        ("default", None),
        ("kernel", Some(MomentSystem::Kernel)),
        ("least-squares", Some(MomentSystem::LeastSquares)),
    ];
    let stabilities = [("report", Some(Stability::Report)), ("default", None)];
    for (name, cloud) in clouds::<D>(n_axis, n_scatter) {
        let mut plane_sets = vec![vec![]];
        if D == 1 {
            plane_sets.push(vec![MirrorPlane::new(0, 0.0), MirrorPlane::new(0, 1.0)]);
        }
        for planes in &plane_sets {
            for order in 0..=2 {
                for (sn, system) in systems {
                    for (tn, stability) in stabilities {
                        let (h, what) = hash_build(&cloud, order, system, stability, planes);
                        all.word(h);
                        println!(
                            "{D}D {name:9} planes {} order {order} system {sn:13} stability {tn:7} {h:016x} {what}",
                            planes.len()
                        );
                    }
                }
            }
        }
    }
}

fn main() {
    let mut all = Fnv::new();
    run::<1>(81, 0, &mut all);
    run::<2>(30, 1500, &mut all);
    run::<3>(11, 1500, &mut all);
    println!("all {:016x}", all.0);
}

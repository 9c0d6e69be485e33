//! The acoustic wave `p' = -div u`, `u' = -grad p` (speed 1) in the unit square or cube with
//! rigid walls (mirror planes on every face: `p` even, the normal velocity odd), on a jittered
//! cloud, as one CSR operator for the stability audit ([`msph::audit`]). Shared by
//! `examples/wave_audit.rs` and `tests/operators/audit.rs` (included with `#[path]`). The face
//! particles keep the box's half (quarter, ...) cells in the kernel sums too, which costs the
//! hyperviscosity its order next to the walls (see [`msph::derived::hyperviscosity`]) but not
//! its sign: the audit's statements do not depend on it.
#![allow(dead_code)]

use msph::audit::{assemble_blocks, Block};
use msph::derived::{hyperviscosity, negative_adjoint, Consistency};
use msph::kernel::GaussianPolynomial;
use msph::neighbours::{MirrorPlane, Parity};
use msph::operators::{Derivative, OperatorBuilder};
use msph::sparse::CsrMatrix;
use msph::validation::{unit_box, CloudKind};

/// The pair of first derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pair {
    /// `grad` and `div` both by the moment system.
    Collocated,
    /// `div` the negative adjoint of `grad` in the volume inner product.
    Adjoint,
}

/// The wave operator on the jittered unit box with `n` particles per axis, over `(p, u_0, .., u_{D-1})`, field by field, and its energy weights.
pub fn wave<const D: usize>(n: usize, pair: Pair, eps0: f64) -> (CsrMatrix, Vec<f64>) {
    let bc = unit_box::<D>(
        n,
        CloudKind::Jittered {
            amplitude: 0.4,
            seed: 7,
        },
    )
    .unwrap();
    let cloud = bc.cloud(if D == 2 { 1.3 } else { 1.1 }).unwrap();
    let mut b = OperatorBuilder::new(&cloud, &GaussianPolynomial);
    for a in 0..D {
        b = b
            .mirror(MirrorPlane::new(a, 0.0))
            .mirror(MirrorPlane::new(a, 1.0));
    }
    let ops = b
        .requests((0..D).map(Derivative::D))
        .request(Derivative::Laplacian)
        .build()
        .unwrap();
    // Parities per field: p even everywhere, u_a odd across the planes normal to axis a.
    let parity = |field: usize| -> Vec<Parity> {
        (0..D)
            .flat_map(|a| {
                let odd = field == a + 1;
                let p = if odd { Parity::Odd } else { Parity::Even };
                [p, p]
            })
            .collect()
    };
    let np = bc.len();
    let vol = &bc.volumes;
    let h = cloud.smoothing_lengths().to_vec();
    let grad: Vec<CsrMatrix> = (0..D)
        .map(|a| ops.operator(Derivative::D(a), &parity(0)).unwrap().matrix)
        .collect();
    let div: Vec<CsrMatrix> = (0..D)
        .map(|a| match pair {
            Pair::Collocated => {
                ops.operator(Derivative::D(a), &parity(a + 1))
                    .unwrap()
                    .matrix
            }
            Pair::Adjoint => {
                negative_adjoint(&grad[a], vol, &vec![false; np], Consistency::None).unwrap()
            }
        })
        .collect();
    let diss: Vec<CsrMatrix> = (0..=D)
        .map(|f| {
            let lap = ops
                .operator(Derivative::Laplacian, &parity(f))
                .unwrap()
                .matrix;
            hyperviscosity(&lap, vol, &h, 4, eps0).unwrap()
        })
        .collect();
    let mut blocks = Vec::new();
    for a in 0..D {
        blocks.push(Block {
            row: 0,
            col: a + 1,
            scale: -1.0,
            matrix: &div[a],
        });
        blocks.push(Block {
            row: a + 1,
            col: 0,
            scale: -1.0,
            matrix: &grad[a],
        });
    }
    if eps0 > 0.0 {
        for (f, q) in diss.iter().enumerate() {
            blocks.push(Block {
                row: f,
                col: f,
                scale: 1.0,
                matrix: q,
            });
        }
    }
    let a = assemble_blocks(&vec![np; D + 1], &blocks).unwrap();
    let w = (0..=D).flat_map(|_| vol.iter().copied()).collect();
    (a, w)
}

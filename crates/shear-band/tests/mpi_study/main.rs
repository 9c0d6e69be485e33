//! The distributed study against the single-process one, under `mpirun` (harness = false: every
//! rank runs this program; `.ci/run` runs it on 2 ranks):
//!
//! ```text
//! cargo test --release -p shear-band --features mpi --test mpi_study --no-run
//! RAYON_NUM_THREADS=1 mpirun -np 2 <the test binary>
//! ```
//!
//! The quick grid of the study (FE p = 3, 4, 5 and MSPH 198 particles, dissipative and
//! staggered, at rtol 1e-7, each against the FE reference), spread over the ranks, must give
//! rank 0 the table of the single-process loop: the same rows in the same order, every number bit for bit (tolerance
//! zero: each run is deterministic), the measured wall times aside.

use mpi::traits::*;
use shear_band::study::grid::{grid, grid_row, reference_run, Row};
use shear_band::study::ranks::{encode, Ranks};

/// The row's bytes without its wall time: what must agree exactly.
fn timeless(r: &Row) -> Vec<u8> {
    let mut r = r.clone();
    r.wall_s = 0.0;
    encode(&r)
}

fn main() {
    let universe = mpi::initialize().expect("MPI initialises");
    let world = universe.world();
    let ranks = Ranks::Mpi(&world);
    let (rank, size) = (ranks.rank(), ranks.size());
    let (_, reference) = reference_run(None).expect("the reference runs");
    assert!(reference.failure.is_none(), "{:?}", reference.failure);
    let specs = grid(None, true);
    let mut ran_here = Vec::new();
    let distributed = ranks.map(specs.len(), |k| {
        ran_here.push(k);
        grid_row(&specs[k], None, &reference.snapshots).map_err(|e| e.to_string())
    });
    // One run per rank at a time, job k on rank k mod p, each job once.
    assert_eq!(
        ran_here,
        (rank..specs.len()).step_by(size).collect::<Vec<_>>()
    );
    let mut jobs = 0u64;
    world.all_reduce_into(
        &(ran_here.len() as u64),
        &mut jobs,
        mpi::collective::SystemOperation::sum(),
    );
    assert_eq!(jobs as usize, specs.len());
    let distributed: Vec<Row> = distributed
        .into_iter()
        .map(|r| r.expect("every entry runs"))
        .collect();
    if rank == 0 {
        let serial = Ranks::Serial.map(specs.len(), |k| {
            grid_row(&specs[k], None, &reference.snapshots).expect("every entry runs")
        });
        assert_eq!(serial.len(), distributed.len());
        for (k, (s, d)) in serial.iter().zip(&distributed).enumerate() {
            assert!(
                timeless(s) == timeless(d),
                "row {k} differs:\nsingle process {s:?}\nover {size} ranks {d:?}"
            );
        }
        println!(
            "distributed study on {size} ranks: {} rows equal to the single-process ones (all but the wall time, bit for bit)",
            serial.len()
        );
    }
    world.barrier();
}

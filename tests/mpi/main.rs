//! Tests of `msph::distributed`, run by every rank under `mpirun -np P` (any P >= 1; CI runs 2
//! and 4): each test compares what the ranks build with the single-process build of the same
//! cloud, which every rank also makes. A test returns its failure; the ranks agree on the
//! outcome, rank 0 prints one line per test, and the process exits non-zero if any failed.
//!
//! ```text
//! cargo build --release --features mpi --test mpi
//! mpirun --oversubscribe -np 4 target/release/deps/mpi-<hash> [filter]
//! ```

use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use msph::boundary::Dirichlet;
use msph::distributed::GlobalRows;
use msph::distributed::{
    bicgstab, gmres, map_gather, BlockPreconditioner, DistMatrix, DistributedCloud,
    DistributedError, DistributedOperatorBuilder, GlobalColumn, Halo,
};
use msph::krylov::{self, KrylovError, KrylovOptions};
use msph::neighbours::{find_neighbours_brute_force, ExtendedCloud};
use msph::operators::{Operators, PoorQuality};
use msph::prelude::*;
use msph::support::SupportRule;
use msph::validation::{random_points, unit_box, CloudKind, TestFunction};

type Outcome = Result<(), String>;

/// A test: its name and its body, run by every rank.
type Test = (&'static str, fn(&SimpleCommunicator) -> Outcome);

macro_rules! ensure {
    ($cond:expr, $($fmt:tt)*) => {
        // A NaN comparison is false, so it fails the check.
        let ok: bool = $cond;
        if !ok {
            return Err(format!($($fmt)*));
        }
    };
}

/// A test cloud: name, cloud, mirror planes, pair rule.
struct Case<const D: usize> {
    name: &'static str,
    cloud: Cloud<D>,
    planes: Vec<MirrorPlane>,
    pair: PairSmoothing,
    /// The Taylor order (the quartic spline at order 2, the Gaussian-polynomial kernel above).
    order: usize,
}

fn box_case<const D: usize>(name: &'static str, n: usize, kind: CloudKind, c: f64) -> Case<D> {
    let b = unit_box::<D>(n, kind).expect("valid box");
    Case {
        name,
        cloud: b.cloud(c).expect("valid cloud"),
        planes: Vec::new(),
        pair: PairSmoothing::Gather,
        order: 2,
    }
}

/// Uniformly random points, and a cluster: half the points in a square of side 0.15.
fn scattered_case(name: &'static str, n: usize, clustered: bool) -> Case<2> {
    let mut p = random_points::<2>(n, 7);
    if clustered {
        for q in p.iter_mut().step_by(2) {
            *q = [0.3 + 0.15 * q[0], 0.6 + 0.15 * q[1]];
        }
    }
    let h = smoothing_lengths_knn(&p, 2.0).expect("distinct points");
    // The smoothing lengths are a global choice, made once before the cloud is distributed:
    // the support stage raises h where a support holds too few points for order 2.
    let knn = Cloud::new(p.clone(), vec![1.0 / n as f64; n], h).expect("valid cloud");
    let h = SupportRule::default_for(2, 2)
        .smoothing_lengths(&knn, QuarticSpline.support())
        .expect("a servable cloud");
    Case {
        name,
        cloud: Cloud::new(p, vec![1.0 / n as f64; n], h).expect("valid cloud"),
        planes: Vec::new(),
        pair: PairSmoothing::Gather,
        order: 2,
    }
}

fn cases() -> (Vec<Case<3>>, Vec<Case<2>>) {
    let jitter = CloudKind::Jittered {
        amplitude: 0.4,
        seed: 11,
    };
    let mut mirrored = box_case::<3>("3D jittered, mirror planes x=0, y=0", 11, jitter, 1.3);
    mirrored.planes = vec![MirrorPlane::new(0, 0.0), MirrorPlane::new(1, 0.0)];
    let mut graded = box_case::<3>(
        "3D graded, mean pair smoothing",
        10,
        CloudKind::Graded { strength: 0.5 },
        1.3,
    );
    graded.pair = PairSmoothing::Mean;
    let mut clustered = scattered_case("2D clustered, mirror plane y=0", 1500, true);
    clustered.planes = vec![MirrorPlane::new(1, 0.0)];
    let mut scatter = scattered_case("2D random, scatter pair smoothing", 1200, false);
    scatter.pair = PairSmoothing::Scatter;
    // Order 4: h for the order-4 neighbour count, set once before the cloud is distributed.
    let mut high = scattered_case("2D random, order 4, mirror plane x=0", 1200, false);
    let h = SupportRule::default_for(2, 4)
        .smoothing_lengths(&high.cloud, GaussianPolynomial.support())
        .expect("a servable cloud");
    high.cloud = Cloud::new(
        high.cloud.positions().to_vec(),
        high.cloud.volumes().to_vec(),
        h,
    )
    .expect("valid cloud");
    high.planes = vec![MirrorPlane::new(0, 0.0)];
    high.order = 4;
    (vec![mirrored, graded], vec![clustered, scatter, high])
}

fn requests(d: usize) -> Vec<Derivative> {
    let mut r = vec![
        Derivative::Value,
        Derivative::Laplacian,
        Derivative::D2(0, 1),
    ];
    r.extend((0..d).map(Derivative::D));
    r
}

/// Both builds of a case: the single-process operators and this rank's distributed ones.
fn both<const D: usize>(
    w: &SimpleCommunicator,
    case: &Case<D>,
) -> Result<
    (
        Operators<D>,
        DistributedCloud<D>,
        msph::distributed::DistributedOperators<D>,
    ),
    String,
> {
    let kernel: Box<dyn Kernel> = if case.order > 2 {
        Box::new(GaussianPolynomial)
    } else {
        Box::new(QuarticSpline)
    };
    let mut b = given(OperatorBuilder::new(&case.cloud, &kernel))
        .order(case.order)
        .pair_smoothing(case.pair)
        .requests(requests(D))
        .on_ill_conditioned(IllConditioned::FallBack);
    for &p in &case.planes {
        b = b.mirror(p);
    }
    let single = b
        .build()
        .map_err(|e| format!("{}: single build: {e}", case.name))?;
    let halo = Halo::for_kernel(&kernel).pair(case.pair);
    let dc = DistributedCloud::from_replicated(w, &case.cloud, halo)
        .map_err(|e| format!("{}: partition: {e}", case.name))?;
    let mut db = DistributedOperatorBuilder::new(&dc, &kernel)
        .order(case.order)
        .on_ill_conditioned(IllConditioned::FallBack);
    for d in requests(D) {
        db = db.request(d);
    }
    for &p in &case.planes {
        db = db.mirror(p);
    }
    let dist = db
        .build(w)
        .map_err(|e| format!("{}: distributed build: {e}", case.name))?;
    Ok((single, dc, dist))
}

/// The single-process row of particle `i`, columns as global columns.
fn single_row<const D: usize>(
    ops: &Operators<D>,
    d: Derivative,
    i: usize,
) -> Vec<(GlobalColumn, f64)> {
    let (p, w, n) = (ops.pattern(), ops.weights(d).expect("requested"), ops.len());
    p.row_range(i)
        .map(|q| {
            let c = p.col_idx()[q];
            let col = if c < n {
                GlobalColumn::Particle(c)
            } else {
                let g = ops.ghosts()[c - n];
                GlobalColumn::Ghost {
                    plane: g.plane,
                    source: g.source,
                }
            };
            (col, w[q])
        })
        .collect()
}

fn partition_covers_and_balances(w: &SimpleCommunicator) -> Outcome {
    let (c3, c2) = cases();
    let p = w.size() as usize;
    for case in &c3 {
        check_partition(w, case, p)?;
    }
    for case in &c2 {
        check_partition(w, case, p)?;
    }
    Ok(())
}

fn check_partition<const D: usize>(w: &SimpleCommunicator, case: &Case<D>, p: usize) -> Outcome {
    let dc = DistributedCloud::from_replicated(w, &case.cloud, Halo::new(2.0))
        .map_err(|e| e.to_string())?;
    let n = case.cloud.len();
    let mine = dc.owned_ids();
    ensure!(
        mine.len() == n / p || mine.len() == n / p + 1,
        "{}: {} owned of {n} on {p} ranks",
        case.name,
        mine.len()
    );
    let mut counts = vec![0i32; p];
    w.all_gather_into(&(mine.len() as i32), &mut counts[..]);
    let total: i32 = counts.iter().sum();
    ensure!(total as usize == n, "{}: {total} owned in all", case.name);
    let mut seen = vec![0u8; n];
    let mut all = vec![0u64; n];
    let displs: Vec<i32> = counts
        .iter()
        .scan(0, |a, &c| {
            let d = *a;
            *a += c;
            Some(d)
        })
        .collect();
    let mine64: Vec<u64> = mine.iter().map(|&i| i as u64).collect();
    {
        let mut part = mpi::datatype::PartitionMut::new(&mut all[..], &counts[..], &displs[..]);
        w.all_gather_varcount_into(&mine64[..], &mut part);
    }
    for &i in &all {
        seen[i as usize] += 1;
    }
    ensure!(
        seen.iter().all(|&s| s == 1),
        "{}: a particle owned twice or never",
        case.name
    );
    // Local particles copied exactly from the cloud.
    for (k, &g) in dc.global_ids().iter().enumerate() {
        ensure!(
            dc.local().positions()[k] == case.cloud.positions()[g]
                && dc.local().smoothing_lengths()[k] == case.cloud.smoothing_lengths()[g],
            "{}: local particle {k} is not global {g}",
            case.name
        );
    }
    Ok(())
}

fn neighbours_equal_brute_force(w: &SimpleCommunicator) -> Outcome {
    let (c3, c2) = cases();
    for case in &c3 {
        check_neighbours(w, case)?;
    }
    for case in &c2 {
        check_neighbours(w, case)?;
    }
    Ok(())
}

fn check_neighbours<const D: usize>(w: &SimpleCommunicator, case: &Case<D>) -> Outcome {
    let (_, dc, dist) = both(w, case)?;
    let support = QuarticSpline.support();
    let ext = ExtendedCloud::new(&case.cloud, &case.planes, support * case.cloud.h_max())
        .map_err(|e| e.to_string())?;
    let brute = find_neighbours_brute_force(&ext, support, case.pair);
    let n = case.cloud.len();
    let mut crossing = 0;
    for (k, &g) in dc.owned_ids().iter().enumerate() {
        let got: Vec<GlobalColumn> = dist
            .raw_row(Derivative::Value, k)
            .map_err(|e| e.to_string())?
            .into_iter()
            .map(|c| c.0)
            .collect();
        let want: Vec<GlobalColumn> = brute
            .row(g)
            .iter()
            .map(|&c| {
                if c < n {
                    GlobalColumn::Particle(c)
                } else {
                    let gh = ext.ghosts()[c - n];
                    GlobalColumn::Ghost {
                        plane: gh.plane,
                        source: gh.source,
                    }
                }
            })
            .collect();
        ensure!(
            got == want,
            "{}: neighbours of particle {g} differ from the brute-force search",
            case.name
        );
        crossing += got.iter().any(|c| match c {
            GlobalColumn::Particle(j) | GlobalColumn::Ghost { source: j, .. } => {
                dist.owner_of(*j) != Some(dc.rank())
            }
        }) as usize;
    }
    // With several ranks, rows across the rank borders must have been checked.
    ensure!(
        dc.ranks() == 1 || crossing > 0,
        "{}: no owned row reaches another rank",
        case.name
    );
    Ok(())
}

fn rows_bitwise_equal(w: &SimpleCommunicator) -> Outcome {
    let (c3, c2) = cases();
    for case in &c3 {
        check_rows(w, case)?;
    }
    for case in &c2 {
        check_rows(w, case)?;
    }
    Ok(())
}

fn check_rows<const D: usize>(w: &SimpleCommunicator, case: &Case<D>) -> Outcome {
    let (single, dc, dist) = both(w, case)?;
    let ids = dc.owned_ids();
    for d in requests(D) {
        for (k, &g) in ids.iter().enumerate() {
            let got = dist.raw_row(d, k).map_err(|e| e.to_string())?;
            let want = single_row(&single, d, g);
            ensure!(
                got.len() == want.len()
                    && got
                        .iter()
                        .zip(&want)
                        .all(|(a, b)| a.0 == b.0 && a.1.to_bits() == b.1.to_bits()),
                "{}: {d} row of particle {g} differs from the single-process build",
                case.name
            );
            // Compared as printed (exact for every f64, and NaN equal to NaN: the third moment
            // is NaN above order 2).
            ensure!(
                format!("{:?}", dist.report(k)) == format!("{:?}", single.reports()[g]),
                "{}: report of particle {g} differs",
                case.name
            );
        }
        // Folded with parities: every kind across the planes.
        let kinds = [Parity::Odd, Parity::OddAbout(0.7), Parity::Even];
        let parity: Vec<Parity> = (0..case.planes.len()).map(|k| kinds[k % 3]).collect();
        let op = single.operator(d, &parity).map_err(|e| e.to_string())?;
        let (rows, offset) = dist.rows(d, &parity).map_err(|e| e.to_string())?;
        for (k, &g) in rows.rows.iter().enumerate() {
            let (c, v) = rows.row(k);
            let (c0, v0) = op.matrix.row(g);
            ensure!(
                c == c0
                    && v.iter().zip(v0).all(|(a, b)| a.to_bits() == b.to_bits())
                    && offset[k].to_bits() == op.offset[g].to_bits(),
                "{}: folded {d} row of particle {g} differs",
                case.name
            );
        }
        // The distributed mat-vec gives the single-process one bit for bit: same row order.
        let (m, _) = dist.matrix(w, d, &parity).map_err(|e| e.to_string())?;
        let f: Vec<f64> = case
            .cloud
            .positions()
            .iter()
            .map(|x| TestFunction.value(x))
            .collect();
        let x: Vec<f64> = m.rows().iter().map(|&g| f[g]).collect();
        let y = m.apply(w, &x);
        let y0 = op.matrix.mul_vec(&f);
        for (k, &g) in m.rows().iter().enumerate() {
            ensure!(
                y[k].to_bits() == y0[g].to_bits(),
                "{}: distributed {d} mat-vec at particle {g}: {} against {}",
                case.name,
                y[k],
                y0[g]
            );
        }
    }
    Ok(())
}

/// The Poisson cube of examples/poisson_cube.rs (quartic spline, h = 1.3 d_6, Dirichlet
/// particles on the faces) on a jittered 14^3 cloud: the distributed solves (BiCGSTAB with
/// Jacobi, GMRES with block ILU(0)) against the single-process BiCGSTAB solve. Both at
/// relative residual 1e-12; with a condition number of the system below ~1e3, the solutions
/// then agree to about 1e-9, so 1e-8 relative (max norm) leaves a margin without hiding a
/// wrong solve (a missing halo column gives differences of order 1e-3 and above).
fn poisson_cube_agrees(w: &SimpleCommunicator) -> Outcome {
    let bc = unit_box::<3>(
        14,
        CloudKind::Jittered {
            amplitude: 0.4,
            seed: 5,
        },
    )
    .map_err(|e| e.to_string())?;
    let cloud = bc.cloud(1.3).map_err(|e| e.to_string())?;
    let f = TestFunction;
    let exact: Vec<f64> = bc.positions.iter().map(|x| f.value(x)).collect();
    let kernel = QuarticSpline;
    let opts = KrylovOptions::default().rtol(1e-12).max_iter(20_000);
    // Single process.
    let lap = given(OperatorBuilder::new(&cloud, &kernel))
        .request(Derivative::Laplacian)
        .build()
        .and_then(|o| o.matrix(Derivative::Laplacian))
        .map_err(|e| e.to_string())?;
    let sys = Dirichlet::new(&lap, &bc.on_boundary)
        .map_err(|e| e.to_string())?
        .scaled(-1.0);
    let f_all: Vec<f64> = bc.positions.iter().map(|x| -f.laplacian(x)).collect();
    let rhs = sys.rhs(&f_all, &exact).map_err(|e| e.to_string())?;
    let mut x0 = vec![0.0; rhs.len()];
    let jac = krylov::Jacobi::new(sys.matrix()).map_err(|e| e.to_string())?;
    krylov::bicgstab(sys.matrix(), &rhs, &mut x0, &jac, &opts).map_err(|e| e.to_string())?;
    let mut reference = exact.clone();
    for (k, &i) in sys.unknowns().iter().enumerate() {
        reference[i] = x0[k];
    }
    // Distributed.
    let dc = DistributedCloud::from_replicated(w, &cloud, Halo::for_kernel(&kernel))
        .map_err(|e| e.to_string())?;
    let dops = DistributedOperatorBuilder::new(&dc, &kernel)
        .request(Derivative::Laplacian)
        .build(w)
        .map_err(|e| e.to_string())?;
    let (rows, _) = dops
        .rows(Derivative::Laplacian, &[])
        .map_err(|e| e.to_string())?;
    let (a_rows, coupling) = rows.restrict(|j| bc.on_boundary[j], |j| exact[j], -1.0);
    let a = DistMatrix::new(w, a_rows, |j| dops.owner_of(j)).map_err(|e| e.to_string())?;
    let b: Vec<f64> = a
        .rows()
        .iter()
        .zip(&coupling)
        .map(|(&i, c)| -f.laplacian(&bc.positions[i]) - c)
        .collect();
    let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (method, prec) in [
        ("bicgstab", "jacobi"),
        ("gmres", "ilu0"),
        ("bicgstab", "ilu0"),
    ] {
        let m = BlockPreconditioner::by_name(w, prec, &a).map_err(|e| e.to_string())?;
        let mut x = vec![0.0; a.len()];
        let st = match method {
            "bicgstab" => bicgstab(w, &a, &b, &mut x, &m, &opts),
            _ => gmres(w, &a, &b, &mut x, &m, &opts),
        }
        .map_err(|e| format!("{method} + {prec}: {e}"))?;
        let diff = a
            .rows()
            .iter()
            .zip(&x)
            .fold(0.0f64, |d, (&i, v)| d.max((v - reference[i]).abs()));
        let mut worst = 0.0;
        w.all_reduce_into(&diff, &mut worst, mpi::collective::SystemOperation::max());
        ensure!(
            worst <= 1e-8 * scale,
            "{method} + {prec} on {} ranks: max difference {worst:e} from the single-process solve (scale {scale:e}), {} iterations",
            w.size(),
            st.iterations
        );
        if w.rank() == 0 {
            println!(
                "  {method} + {prec}: {} iterations, max difference {:.2e} relative",
                st.iterations,
                worst / scale
            );
        }
    }
    Ok(())
}

/// The typed stops of the shared Krylov recurrences, distributed: BiCGSTAB + Jacobi on the
/// indefinite system of the serial unit tests (upwinded convection-diffusion on 20 x 20,
/// `wind = -0.8`, shifted by `-2`: eigenvalues real, on both sides of zero) stops with
/// `Diverged` by twice its first excess on every rank, as the serial solve does (the same
/// iteration on one rank, where the sums are the serial ones); GMRES(20) on the cyclic shift
/// with `b = e_0` stops with `Stagnated` after its first cycle.
fn krylov_stops_agree(w: &SimpleCommunicator) -> Outcome {
    let (r, p) = (w.rank() as usize, w.size() as usize);
    let m = 20;
    let n = m * m;
    let indefinite = |i: usize| -> Vec<(usize, f64)> {
        let (ix, iy) = (i % m, i / m);
        let mut row = vec![(i, 4.0 - 0.8 - 2.0)];
        if ix > 0 {
            row.push((i - 1, -1.0 + 0.8));
        }
        if ix + 1 < m {
            row.push((i + 1, -1.0));
        }
        if iy > 0 {
            row.push((i - m, -1.0));
        }
        if iy + 1 < m {
            row.push((i + m, -1.0));
        }
        row.sort_by_key(|e| e.0);
        row
    };
    let shift = |i: usize| vec![((i + n - 1) % n, 1.0)];
    let owner = |j: usize| (0..p).find(|&q| j < (q + 1) * n / p);
    let mine: Vec<usize> = (r * n / p..(r + 1) * n / p).collect();
    let dist = |rows_of: &dyn Fn(usize) -> Vec<(usize, f64)>| -> Result<DistMatrix, String> {
        let (mut ptr, mut cols, mut vals) = (vec![0], Vec::new(), Vec::new());
        for &i in &mine {
            for (j, v) in rows_of(i) {
                cols.push(j);
                vals.push(v);
            }
            ptr.push(cols.len());
        }
        let g = GlobalRows::new(mine.clone(), ptr, cols, vals).map_err(|e| e.to_string())?;
        DistMatrix::new(w, g, owner).map_err(|e| e.to_string())
    };
    let serial = |rows_of: &dyn Fn(usize) -> Vec<(usize, f64)>| -> CsrMatrix {
        let rows: Vec<Vec<(usize, f64)>> = (0..n).map(rows_of).collect();
        let pat =
            SparsityPattern::from_rows(n, rows.iter().map(|r| r.iter().map(|e| e.0).collect()))
                .expect("valid rows");
        CsrMatrix::new(
            std::sync::Arc::new(pat),
            rows.iter().flatten().map(|e| e.1).collect(),
        )
    };
    let opts = KrylovOptions::default().max_iter(3000);
    // BiCGSTAB + Jacobi: Diverged.
    let b_all: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
    let a = serial(&indefinite);
    let mut x = vec![0.0; n];
    let jac = krylov::Jacobi::new(&a).map_err(|e| e.to_string())?;
    let want = krylov::bicgstab(&a, &b_all, &mut x, &jac, &opts);
    let Err(KrylovError::Diverged {
        iteration: i0,
        first_exceeded: k0,
        ..
    }) = want
    else {
        return Err(format!(
            "serial BiCGSTAB + Jacobi: expected a divergence, got {want:?}"
        ));
    };
    let da = dist(&indefinite)?;
    let m_jac = BlockPreconditioner::jacobi(w, &da).map_err(|e| e.to_string())?;
    let b: Vec<f64> = mine.iter().map(|&i| b_all[i]).collect();
    let mut x = vec![0.0; mine.len()];
    match bicgstab(w, &da, &b, &mut x, &m_jac, &opts) {
        Err(DistributedError::Krylov(KrylovError::Diverged {
            iteration,
            first_exceeded,
            ..
        })) => {
            ensure!(
                iteration <= 2 * first_exceeded,
                "Diverged at {iteration}, first excess at {first_exceeded}"
            );
            ensure!(
                p > 1 || (iteration, first_exceeded) == (i0, k0),
                "one rank: Diverged at {iteration} ({first_exceeded}), serial at {i0} ({k0})"
            );
            if r == 0 {
                println!("  BiCGSTAB + Jacobi: Diverged at {iteration} (first excess {first_exceeded}; serial {i0}, {k0})");
            }
        }
        other => {
            return Err(format!(
                "distributed BiCGSTAB: expected a divergence, got {other:?}"
            ))
        }
    }
    // GMRES(20) on the cyclic shift: Stagnated after one cycle.
    let ds = dist(&shift)?;
    let b: Vec<f64> = mine
        .iter()
        .map(|&i| if i == 0 { 1.0 } else { 0.0 })
        .collect();
    let mut x = vec![0.0; mine.len()];
    let got = gmres(
        w,
        &ds,
        &b,
        &mut x,
        &BlockPreconditioner::Identity,
        &opts.clone().restart(20),
    );
    ensure!(
        matches!(
            got,
            Err(DistributedError::Krylov(KrylovError::Stagnated {
                iteration: 20,
                ..
            }))
        ),
        "distributed GMRES(20) on the cyclic shift: expected a stagnation after 20, got {got:?}"
    );
    Ok(())
}

fn errors_reach_every_rank(w: &SimpleCommunicator) -> Outcome {
    let case = box_case::<2>("2D lattice", 9, CloudKind::Uniform, 1.3);
    let (r, p, n) = (w.rank() as usize, w.size() as usize, case.cloud.len());
    // The last rank repeats index 0 instead of its last particle.
    let range = r * n / p..(r + 1) * n / p;
    let mut ids: Vec<usize> = range.clone().collect();
    if r == p - 1 {
        *ids.last_mut().expect("nonempty") = 0;
    }
    let piece = Cloud::new(
        case.cloud.positions()[range.clone()].to_vec(),
        case.cloud.volumes()[range.clone()].to_vec(),
        case.cloud.smoothing_lengths()[range].to_vec(),
    )
    .map_err(|e| e.to_string())?;
    match DistributedCloud::new(w, &ids, &piece, Halo::new(2.0)) {
        Err(DistributedError::Msph(MsphError::BadParameter { value: 0.0, .. })) => {}
        Err(DistributedError::OnRank { .. }) => {}
        other => return Err(format!("a repeated index gave {other:?}")),
    }
    // A kernel wider than the halo is refused on every rank.
    let dc = DistributedCloud::from_replicated(w, &case.cloud, Halo::new(1.0))
        .map_err(|e| e.to_string())?;
    let r = DistributedOperatorBuilder::new(&dc, &QuarticSpline)
        .request(Derivative::Laplacian)
        .build(w);
    ensure!(
        matches!(
            r,
            Err(DistributedError::Msph(MsphError::BadParameter { .. }))
        ),
        "a kernel wider than the halo was accepted: {:?}",
        r.map(|_| ())
    );
    Ok(())
}

/// An isolated particle fails the single-process build; the distributed build names the same
/// particle, on the rank that owns it, and fails on every other rank too.
fn owned_failures_name_the_particle(w: &SimpleCommunicator) -> Outcome {
    let b = unit_box::<2>(12, CloudKind::Uniform).map_err(|e| e.to_string())?;
    let mut pos = b.positions.clone();
    let k = pos.len() / 2;
    pos[k] = [5.0, 5.0];
    let mut h = smoothing_lengths_knn(&b.positions, 1.3).map_err(|e| e.to_string())?;
    h[k] = 0.1;
    let cloud = Cloud::new(pos, b.volumes.clone(), h).map_err(|e| e.to_string())?;
    let single = given(OperatorBuilder::new(&cloud, &QuarticSpline))
        .request(Derivative::Laplacian)
        .build();
    let named = |e: &MsphError| match e {
        MsphError::TooFewNeighbours { particle, .. }
        | MsphError::IllConditioned { particle, .. }
        | MsphError::FallBackImpossible { particle, .. } => Some(*particle),
        _ => None,
    };
    let want = single.as_ref().err().and_then(named);
    ensure!(want == Some(k), "single build: {:?}", single.map(|_| ()));
    let dc = DistributedCloud::from_replicated(w, &cloud, Halo::for_kernel(&QuarticSpline))
        .map_err(|e| e.to_string())?;
    let r = DistributedOperatorBuilder::new(&dc, &QuarticSpline)
        .request(Derivative::Laplacian)
        .build(w);
    let owner = dc.owned_ids().contains(&k);
    match r {
        Err(DistributedError::Msph(e)) if owner => {
            ensure!(named(&e) == Some(k), "the owner reports {e}");
        }
        Err(DistributedError::OnRank { .. }) if !owner => {}
        other => return Err(format!("rank {}: {:?}", w.rank(), other.map(|_| ()))),
    }
    Ok(())
}

fn map_gather_keeps_the_order(w: &SimpleCommunicator) -> Outcome {
    // Jobs of varying output length, more jobs than ranks and fewer.
    for n in [0, 3, 17] {
        let got = map_gather(w, n, |k| vec![k as u8; k % 5]);
        let want: Vec<Vec<u8>> = (0..n).map(|k| vec![k as u8; k % 5]).collect();
        ensure!(got == want, "{n} jobs gathered out of order");
    }
    Ok(())
}

fn main() {
    let universe = mpi::initialize().expect("MPI initialises once");
    let world = universe.world();
    let filter = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    let tests: [Test; 8] = [
        (
            "partition_covers_and_balances",
            partition_covers_and_balances,
        ),
        ("neighbours_equal_brute_force", neighbours_equal_brute_force),
        ("rows_bitwise_equal", rows_bitwise_equal),
        ("poisson_cube_agrees", poisson_cube_agrees),
        ("errors_reach_every_rank", errors_reach_every_rank),
        (
            "owned_failures_name_the_particle",
            owned_failures_name_the_particle,
        ),
        ("map_gather_keeps_the_order", map_gather_keeps_the_order),
        ("krylov_stops_agree", krylov_stops_agree),
    ];
    let mut failed = 0;
    for (name, test) in tests {
        if filter.as_ref().is_some_and(|f| !name.contains(f.as_str())) {
            continue;
        }
        let t = std::time::Instant::now();
        let outcome = test(&world);
        if let Err(e) = &outcome {
            eprintln!("rank {}: {name}: {e}", world.rank());
        }
        let mine = outcome.is_err() as i32;
        let mut any = 0;
        world.all_reduce_into(&mine, &mut any, mpi::collective::SystemOperation::max());
        failed += any;
        if world.rank() == 0 {
            println!(
                "test {name} on {} ranks ... {} ({:.2} s)",
                world.size(),
                if any == 0 { "ok" } else { "FAILED" },
                t.elapsed().as_secs_f64()
            );
        }
    }
    if failed > 0 {
        if world.rank() == 0 {
            eprintln!("{failed} test(s) failed");
        }
        drop(universe);
        std::process::exit(1);
    }
}

/// The single-process build with the distributed build's support: the smoothing lengths as
/// given, no adaptive enlargement, poor stencils reported (`msph::distributed` module docs).
fn given<'a, K: Kernel + ?Sized, const D: usize>(
    b: OperatorBuilder<'a, K, D>,
) -> OperatorBuilder<'a, K, D> {
    b.support_rule(SupportRule::Given)
        .adaptive(None)
        .moment_system(msph::operators::MomentSystem::default_for(D).without_layer())
        .on_poor_quality(PoorQuality::Report)
}

//! The k-d tree neighbour lists against an all-pairs search.
//!
//! Random clouds in 1D, 2D and 3D with smoothing lengths varying by a factor of about 3 across
//! the cloud (so the three [`PairSmoothing`] rules give different lists), with and without mirror
//! planes, and large enough (up to 2500 particles) that the search runs over several chunks of
//! its spatial visiting order. The lists must be *equal*: both searches compare the squared
//! distance with the squared radius, and a random cloud has no pair at its support radius to
//! within round-off (the probability of a tie is of order 1e-16 per pair).

use msph::neighbours::{find_neighbours, find_neighbours_brute_force, ExtendedCloud};
use msph::prelude::*;

/// The test suite's one generator, stepped in place.
fn lcg(s: &mut u64) -> f64 {
    let mut r = crate::common::Rng(*s);
    let u = r.uniform();
    *s = r.0;
    u
}

/// `n` random points in `[0, 1]^D` with `h` from `h0` to about `3 h0` along the first axis.
fn random_cloud<const D: usize>(n: usize, h0: f64, seed: u64) -> Cloud<D> {
    let mut s = seed;
    let p: Vec<[f64; D]> = (0..n)
        .map(|_| std::array::from_fn(|_| lcg(&mut s)))
        .collect();
    let h = p
        .iter()
        .map(|x| h0 * (1.0 + 2.0 * x[0] * x[0]) * (0.9 + 0.2 * lcg(&mut s)))
        .collect();
    Cloud::new(p, vec![1.0 / n as f64; n], h).unwrap()
}

fn compare<const D: usize>(cloud: &Cloud<D>, planes: &[MirrorPlane], what: &str) -> usize {
    let support = 2.0;
    let ext = ExtendedCloud::new(cloud, planes, support * cloud.h_max()).unwrap();
    let mut total = 0;
    for pair in [
        PairSmoothing::Gather,
        PairSmoothing::Scatter,
        PairSmoothing::Mean,
    ] {
        let tree = find_neighbours(&ext, support, pair).unwrap();
        let brute = find_neighbours_brute_force(&ext, support, pair);
        assert_eq!(tree.nrows(), cloud.len());
        assert_eq!(tree.ncols(), ext.len());
        for i in 0..cloud.len() {
            assert_eq!(
                tree.row(i),
                brute.row(i),
                "{what} {D}D {pair:?}: row {i} differs"
            );
            assert!(tree.row(i).contains(&i), "a particle is its own neighbour");
        }
        assert_eq!(tree, brute, "{what} {D}D {pair:?}");
        total += tree.nnz();
    }
    total
}

#[test]
fn tree_equals_brute_force_1d() {
    for seed in 0..4 {
        let c = random_cloud::<1>(2500, 0.002, seed);
        compare(&c, &[], "free");
        let planes = [MirrorPlane::new(0, 0.0), MirrorPlane::new(0, 1.0)];
        compare(&c, &planes, "mirrored");
    }
}

#[test]
fn tree_equals_brute_force_2d() {
    for seed in 0..3 {
        let c = random_cloud::<2>(2500, 0.02, 10 + seed);
        compare(&c, &[], "free");
        let planes = [MirrorPlane::new(0, 0.0), MirrorPlane::new(1, 1.0)];
        compare(&c, &planes, "mirrored");
    }
}

#[test]
fn tree_equals_brute_force_3d() {
    for seed in 0..2 {
        let c = random_cloud::<3>(2500, 0.06, 20 + seed);
        let nnz = compare(&c, &[], "free");
        assert!(
            nnz > 3 * 2500 * 10,
            "the test needs real neighbourhoods: {nnz}"
        );
        let planes = [
            MirrorPlane::new(0, 0.0),
            MirrorPlane::new(1, 0.0),
            MirrorPlane::new(2, 1.0),
        ];
        compare(&c, &planes, "mirrored");
    }
}

/// The ghosts: one per real particle within reach of a plane (and not on it), at the mirror
/// image, with the source's volume and h.
#[test]
fn ghosts_are_mirror_images() {
    let c = random_cloud::<2>(400, 0.03, 5);
    let planes = [MirrorPlane::new(0, 0.0), MirrorPlane::new(1, 1.0)];
    let reach = 0.1;
    let ext = ExtendedCloud::new(&c, &planes, reach).unwrap();
    let mut expected = 0;
    for (k, pl) in planes.iter().enumerate() {
        expected += c
            .positions()
            .iter()
            .filter(|p| (p[pl.axis] - pl.position).abs() <= reach)
            .count();
        for (g, ghost) in ext.ghosts().iter().enumerate() {
            if ghost.plane != k {
                continue;
            }
            let src = c.positions()[ghost.source];
            let img = ext.positions()[c.len() + g];
            assert_eq!(img[pl.axis], 2.0 * pl.position - src[pl.axis]);
            assert_eq!(img[1 - pl.axis], src[1 - pl.axis]);
            assert_eq!(ext.volumes()[c.len() + g], c.volumes()[ghost.source]);
            assert_eq!(
                ext.smoothing_lengths()[c.len() + g],
                c.smoothing_lengths()[ghost.source]
            );
        }
    }
    assert_eq!(ext.ghosts().len(), expected);
    assert!(expected > 0);
}

/// Two particles at the same place: a typed error naming both, from the tree search and from
/// the operator build, never a panic.
#[test]
fn coincident_particles_are_an_error() {
    let mut c = random_cloud::<3>(300, 0.1, 9);
    let mut p = c.positions().to_vec();
    p[200] = p[17];
    c = Cloud::new(p, c.volumes().to_vec(), c.smoothing_lengths().to_vec()).unwrap();
    let ext = ExtendedCloud::new(&c, &[], 0.0).unwrap();
    let e = find_neighbours(&ext, 2.0, PairSmoothing::Gather).unwrap_err();
    assert!(
        matches!(
            e,
            MsphError::CoincidentParticles {
                particle: 17,
                other: 200,
                ..
            }
        ),
        "{e:?}"
    );
    let e = OperatorBuilder::new(&c, &GaussianPolynomial)
        .request(Derivative::Value)
        .build()
        .unwrap_err();
    assert!(
        matches!(e, MsphError::CoincidentParticles { particle: 17, .. }),
        "{e:?}"
    );
}

//! Criterion benchmarks of the operator core, in particles per second: neighbour search (k-d
//! tree and lists), operator build (order 2, the gradient and the Laplacian) and operator
//! apply (the D + 1 outputs on one field), for 1e3 to 1e5 random particles in 1D, 2D and 3D.
//!
//! ```text
//! cargo bench --bench operators
//! ```
//!
//! The clouds are those of `examples/operator_throughput.rs` (uniform random points in the
//! unit cube, h by the paper's rule in 1D with factor 1.5, by the k-nearest rule in 2D/3D with
//! factors 1.3 and 1.0), built with the default support and the adaptive step in every
//! dimension. Measurement times are short (10 samples, 1 s); the example gives the
//! larger sizes.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use msph::neighbours::{find_neighbours, ExtendedCloud};
use msph::prelude::*;
use std::hint::black_box;
use std::time::Duration;

fn random_cloud<const D: usize>(n: usize) -> Cloud<D> {
    let p: Vec<[f64; D]> =
        msph::validation::random_points(n, 0x5EED ^ (n as u64) ^ ((D as u64) << 40));
    let h = if D == 1 {
        let x: Vec<f64> = p.iter().map(|q| q[0]).collect();
        smoothing_lengths_1d(&x, 1.5).unwrap()
    } else {
        smoothing_lengths_knn(&p, [1.3, 1.0][D - 2]).unwrap()
    };
    Cloud::new(p, vec![1.0 / n as f64; n], h).unwrap()
}

fn requests(dim: usize) -> Vec<Derivative> {
    let mut r: Vec<Derivative> = (0..dim).map(Derivative::D).collect();
    r.push(Derivative::Laplacian);
    r
}

fn bench_dim<const D: usize>(c: &mut Criterion) {
    let sizes = [1_000usize, 10_000, 100_000];
    let mut group = c.benchmark_group(format!("{D}d"));
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    for &n in &sizes {
        let cloud = random_cloud::<D>(n);
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::new("neighbours", n), &cloud, |b, cloud| {
            b.iter(|| {
                let ext = ExtendedCloud::new(cloud, &[], 0.0).unwrap();
                black_box(find_neighbours(&ext, 2.0, PairSmoothing::Gather).unwrap())
            })
        });
        group.bench_with_input(BenchmarkId::new("build", n), &cloud, |b, cloud| {
            b.iter(|| {
                black_box(
                    OperatorBuilder::new(cloud, &GaussianPolynomial)
                        .requests(requests(D))
                        .adaptive(Some(Adaptive::default()))
                        .build()
                        .unwrap(),
                )
            })
        });
        let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
            .requests(requests(D))
            .adaptive(Some(Adaptive::default()))
            .build()
            .unwrap();
        let f: Vec<f64> = cloud
            .positions()
            .iter()
            .map(|x| x.iter().map(|v| (3.0 * v).sin()).sum())
            .collect();
        let mut out = vec![0.0; n];
        group.bench_function(BenchmarkId::new("apply", n), |b| {
            b.iter(|| {
                for d in requests(D) {
                    ops.apply_into(d, &f, &mut out).unwrap();
                }
                black_box(&out);
            })
        });
    }
    group.finish();
}

fn benches(c: &mut Criterion) {
    bench_dim::<1>(c);
    bench_dim::<2>(c);
    bench_dim::<3>(c);
}

criterion_group!(operator_benches, benches);
criterion_main!(operator_benches);

//! Criterion benchmarks of the hot geometry paths, sized as the issue asks so the figures can be
//! put next to numpy (benchmarks/numpy_core_ops.py) and Open3D (shared/anchors/open3d_fps.py).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nalgebra::{Isometry3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::hint::black_box;
use taxpose_core::{
    downsample, farthest_point_sample, knn, procrustes, procrustes_batch_flat, remove_outliers,
    voxel_downsample, DownsampleParams,
};

/// A tabletop-like cloud: a plane, three boxes' surfaces and a sphere, 1 mm noise (the same
/// shape as the Open3D anchor's "surface" cloud).
fn surface_cloud(n: usize, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let noise = |r: &mut ChaCha8Rng| r.random_range(-0.001f32..0.001);
            match i % 5 {
                0 | 1 => [
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.4..0.4),
                    noise(&mut rng),
                ],
                2 | 3 => {
                    let c = [(i % 3) as f32 * 0.15 - 0.15, 0.1, 0.025];
                    let face = rng.random_range(0..6);
                    let (u, v) = (
                        rng.random_range(-0.025..0.025),
                        rng.random_range(-0.025..0.025),
                    );
                    let s = if face % 2 == 0 { 0.025 } else { -0.025 };
                    match face / 2 {
                        0 => [c[0] + s, c[1] + u, c[2] + v],
                        1 => [c[0] + u, c[1] + s, c[2] + v],
                        _ => [c[0] + u, c[1] + v, c[2] + s],
                    }
                }
                _ => {
                    let d = Vector3::new(
                        rng.random_range(-1.0f32..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    )
                    .normalize();
                    [0.2 + 0.04 * d.x, -0.2 + 0.04 * d.y, 0.04 + 0.04 * d.z]
                }
            }
        })
        .collect()
}

fn procrustes_problems(batch: usize, n: usize) -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<f32>) {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut src = Vec::with_capacity(batch * n);
    let mut dst = Vec::with_capacity(batch * n);
    let mut w = Vec::with_capacity(batch * n);
    for _ in 0..batch {
        let t = Isometry3::new(
            Vector3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
            ),
            Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ),
        );
        for _ in 0..n {
            let p = Point3::new(
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.1..0.1),
            );
            let q = t * p;
            src.push([p.x as f32, p.y as f32, p.z as f32]);
            dst.push([
                q.x as f32 + rng.random_range(-1e-3..1e-3),
                q.y as f32,
                q.z as f32,
            ]);
            w.push(rng.random_range(0.0..1.0));
        }
    }
    (src, dst, w)
}

/// The sum of `values` with sixteen independent partial sums, so that it runs at the speed the
/// values arrive.
fn read_sum(values: &[f64]) -> f64 {
    let mut acc = [0.0; 16];
    let (chunks, rest) = values.as_chunks::<16>();
    for chunk in chunks {
        for (a, v) in acc.iter_mut().zip(chunk) {
            *a += v;
        }
    }
    acc.iter().sum::<f64>() + rest.iter().sum::<f64>()
}

fn bench_procrustes(c: &mut Criterion) {
    let mut g = c.benchmark_group("procrustes");
    let (src, dst, w) = procrustes_problems(1, 512);
    g.bench_function("single_512", |b| {
        b.iter(|| procrustes(black_box(&src), black_box(&dst), Some(&w)).unwrap())
    });
    let (src, dst, w) = procrustes_problems(10_000, 512);
    g.throughput(Throughput::Elements(10_000));
    g.sample_size(10);
    g.bench_function("batch_10000x512", |b| {
        b.iter(|| procrustes_batch_flat(black_box(&src), black_box(&dst), Some(&w), 512).unwrap())
    });
    // The layout pytax hands over (f64), and what reading those inputs once costs: the floor a
    // batch that streams from memory cannot go below.
    let wide = |p: &[[f32; 3]]| -> Vec<[f64; 3]> { p.iter().map(|q| q.map(f64::from)).collect() };
    let (src, dst, w): (_, _, Vec<f64>) = (
        wide(&src),
        wide(&dst),
        w.iter().map(|&x| x.into()).collect(),
    );
    g.bench_function("batch_10000x512_f64", |b| {
        b.iter(|| procrustes_batch_flat(black_box(&src), black_box(&dst), Some(&w), 512).unwrap())
    });
    g.bench_function("read_inputs_10000x512_f64", |b| {
        b.iter(|| {
            let (s, d) = (src.as_flattened(), dst.as_flattened());
            let sums: Vec<f64> = (
                s.par_chunks(3 * 512),
                d.par_chunks(3 * 512),
                w.par_chunks(512),
            )
                .into_par_iter()
                .map(|(s, d, w)| read_sum(s) + read_sum(d) + read_sum(w))
                .collect();
            black_box(sums)
        })
    });
    g.finish();
}

fn bench_fps(c: &mut Criterion) {
    let mut g = c.benchmark_group("fps");
    g.sample_size(10);
    for (n, k) in [(100_000usize, 512usize), (20_000, 1024)] {
        let pts = surface_cloud(n, 1);
        g.bench_with_input(
            BenchmarkId::new("surface", format!("{n}->{k}")),
            &pts,
            |b, p| b.iter(|| farthest_point_sample(black_box(p), k, 0).unwrap()),
        );
    }
    g.finish();
}

fn bench_filters(c: &mut Criterion) {
    let mut g = c.benchmark_group("filters_100k");
    g.sample_size(10);
    let pts = surface_cloud(100_000, 2);
    g.bench_function("voxel_5mm", |b| {
        b.iter(|| voxel_downsample(black_box(&pts), 0.005).unwrap())
    });
    g.bench_function("outliers_r1cm_min1", |b| {
        b.iter(|| remove_outliers(black_box(&pts), 0.01, 1).unwrap())
    });
    g.finish();
}

/// What each prediction's clouds go through: the two-stage down-sampling of one label's points to
/// its share (5,800 points to 128: FPS to 256, radius outlier removal, FPS to 128), and the DGCNN
/// graph of a 256-point cloud (k = 12, the `cpu` preset).
fn bench_prediction_clouds(c: &mut Criterion) {
    let object = surface_cloud(5_800, 4);
    c.bench_function("downsample_5800_to_128", |b| {
        b.iter(|| downsample(black_box(&object), &DownsampleParams::new(128, 0)).unwrap())
    });
    let pts = surface_cloud(256, 3);
    c.bench_function("knn_256_k12", |b| {
        b.iter(|| knn(black_box(&pts), 12).unwrap())
    });
}

criterion_group!(
    benches,
    bench_procrustes,
    bench_fps,
    bench_filters,
    bench_prediction_clouds
);
criterion_main!(benches);

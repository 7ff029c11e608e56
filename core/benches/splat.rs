//! Splat throughput: C = 1, 3 and 64 features (at one the time is nearly all per point), 512×1024
//! source onto a 256×512 target, against a straightforward per-pixel reference of the same formula
//! in the same run (and, with the `rayon` feature, the threaded splat on two threads). Then the
//! full-resolution composite's splat, 3 channels from 512×1024 onto 512×1024: the paper's splat of
//! the 2× upsampled source against the supersampled splat of the source itself.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use pnvs_core::splat::{SUPERSAMPLE_SPACING, splat_supersampled};
use pnvs_core::{DVec2, DVec3, Equirect, FeatureMap, Room, SplatOptions, SplatOutput, Warp, splat};
use std::hint::black_box;

const SRC_H: usize = 512;
const DST_H: usize = 256;

fn scene_depth() -> Vec<f32> {
    let poly = [
        DVec2::new(-2.0, -1.5),
        DVec2::new(3.0, -1.5),
        DVec2::new(3.0, 2.5),
        DVec2::new(-2.0, 2.5),
    ];
    let room = Room::new(&poly, -1.6, 1.2).unwrap();
    let mut depth = FeatureMap::zeros(1, SRC_H, 2 * SRC_H).unwrap();
    room.layout_depth(depth.view_mut()).unwrap();
    depth.into_vec()
}

fn features(c: usize) -> FeatureMap {
    let n = SRC_H * 2 * SRC_H;
    let data = (0..c * n)
        .map(|k| ((k * 2_654_435_761) % 1000) as f32 / 1000.0)
        .collect();
    FeatureMap::from_vec(data, c, SRC_H, 2 * SRC_H).unwrap()
}

/// The formula written the obvious way: per source pixel, the warp map, then 4 neighbours × C
/// channels, no blocking.
fn reference(src: &FeatureMap, depth: &[f32], t: DVec3, out: &mut [f32], weights: &mut [f32]) {
    let (c, sh, sw) = (src.channels(), src.height(), src.width());
    let (th, tw) = (DST_H, 2 * DST_H);
    let warp = Warp::new(
        Equirect::with_height(sh as u32).unwrap(),
        Equirect::with_height(th as u32).unwrap(),
        t,
    )
    .unwrap();
    out.fill(0.0);
    weights.fill(0.0);
    for j in 0..sh {
        for i in 0..sw {
            let d = depth[j * sw + i];
            let Some(hit) = warp.map(DVec2::new(i as f64 + 0.5, j as f64 + 0.5), f64::from(d))
            else {
                continue;
            };
            let z = (-hit.distance / 10.0).exp() as f32;
            let (x, y) = (hit.uv.x - 0.5, hit.uv.y - 0.5);
            let (fx, fy) = ((x - x.floor()) as f32, (y - y.floor()) as f32);
            let (i0, j0) = (x.floor() as i64, y.floor() as i64);
            for (di, dj, b) in [
                (0, 0, (1.0 - fx) * (1.0 - fy)),
                (1, 0, fx * (1.0 - fy)),
                (0, 1, (1.0 - fx) * fy),
                (1, 1, fx * fy),
            ] {
                let (mut ti, mut tj) = (i0 + di, j0 + dj);
                if tj < 0 {
                    tj = -1 - tj;
                    ti += tw as i64 / 2;
                } else if tj >= th as i64 {
                    tj = 2 * th as i64 - 1 - tj;
                    ti += tw as i64 / 2;
                }
                let index = tj as usize * tw + ti.rem_euclid(tw as i64) as usize;
                let w = b * z;
                weights[index] += w;
                for ch in 0..c {
                    out[ch * th * tw + index] += w * src.as_slice()[ch * sh * sw + j * sw + i];
                }
            }
        }
    }
    for ch in 0..c {
        for (x, &w) in out[ch * th * tw..][..th * tw]
            .iter_mut()
            .zip(weights.iter())
        {
            *x /= w + 1e-8;
        }
    }
}

fn bench_splat(c: &mut Criterion) {
    let depth = scene_depth();
    let t = DVec3::new(0.6, 0.8, 0.0);
    let mut group = c.benchmark_group("splat_512x1024_to_256x512");
    group.sample_size(10);
    group.throughput(Throughput::Elements((SRC_H * 2 * SRC_H) as u64));
    for channels in [1usize, 3, 64] {
        let src = features(channels);
        let mut out = FeatureMap::zeros(channels, DST_H, 2 * DST_H).unwrap();
        let mut weights = vec![0.0f32; DST_H * 2 * DST_H];
        let mut zbuf = vec![0.0f32; DST_H * 2 * DST_H];
        group.bench_function(BenchmarkId::new("pnvs_core", channels), |b| {
            b.iter(|| {
                let output = SplatOutput {
                    features: out.view_mut(),
                    weights: &mut weights,
                    depth: &mut zbuf,
                };
                black_box(splat(src.view(), &depth, t, output, SplatOptions::default()).unwrap())
            });
        });
        // The threaded splat on two threads (feature `rayon`).
        #[cfg(feature = "rayon")]
        {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(2)
                .build()
                .unwrap();
            group.bench_function(BenchmarkId::new("pnvs_core_parallel_2", channels), |b| {
                b.iter(|| {
                    let output = SplatOutput {
                        features: out.view_mut(),
                        weights: &mut weights,
                        depth: &mut zbuf,
                    };
                    pool.install(|| {
                        black_box(
                            pnvs_core::parallel::splat(
                                src.view(),
                                &depth,
                                t,
                                output,
                                SplatOptions::default(),
                            )
                            .unwrap(),
                        )
                    })
                });
            });
        }
        let mut ref_out = vec![0.0f32; channels * DST_H * 2 * DST_H];
        group.bench_function(BenchmarkId::new("reference", channels), |b| {
            b.iter(|| reference(&src, &depth, t, &mut ref_out, &mut weights));
        });
        // Same formula: the two must agree.
        reference(&src, &depth, t, &mut ref_out, &mut weights);
        let output = SplatOutput {
            features: out.view_mut(),
            weights: &mut weights,
            depth: &mut zbuf,
        };
        splat(src.view(), &depth, t, output, SplatOptions::default()).unwrap();
        let max_diff = out
            .as_slice()
            .iter()
            .zip(&ref_out)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        assert!(max_diff < 1e-4, "splat and reference differ by {max_diff}");
    }
    group.finish();
}

fn bench_composite(c: &mut Criterion) {
    let depth = scene_depth();
    let t = DVec3::new(0.4, 0.8, 0.0);
    let src = features(3);
    let (mut src2, mut depth2) = (
        FeatureMap::zeros(3, 2 * SRC_H, 4 * SRC_H).unwrap(),
        FeatureMap::zeros(1, 2 * SRC_H, 4 * SRC_H).unwrap(),
    );
    pnvs_core::upsample_nearest_2x(src.view(), src2.view_mut()).unwrap();
    let depth1 = pnvs_core::FeatureMapRef::from_slice(&depth, 1, SRC_H, 2 * SRC_H).unwrap();
    pnvs_core::upsample_nearest_2x(depth1, depth2.view_mut()).unwrap();
    let mut out = FeatureMap::zeros(3, SRC_H, 2 * SRC_H).unwrap();
    let mut weights = vec![0.0f32; SRC_H * 2 * SRC_H];
    let mut zbuf = vec![0.0f32; SRC_H * 2 * SRC_H];
    let mut group = c.benchmark_group("composite_512x1024");
    group.sample_size(10);
    group.throughput(Throughput::Elements((SRC_H * 2 * SRC_H) as u64));
    group.bench_function("upsampled_2x", |b| {
        b.iter(|| {
            let output = SplatOutput {
                features: out.view_mut(),
                weights: &mut weights,
                depth: &mut zbuf,
            };
            let options = SplatOptions::default();
            black_box(splat(src2.view(), depth2.as_slice(), t, output, options).unwrap())
        });
    });
    group.bench_function("supersampled", |b| {
        b.iter(|| {
            let output = SplatOutput {
                features: out.view_mut(),
                weights: &mut weights,
                depth: &mut zbuf,
            };
            let (options, spacing) = (SplatOptions::default(), SUPERSAMPLE_SPACING);
            black_box(splat_supersampled(src.view(), &depth, t, output, options, spacing).unwrap())
        });
    });
    group.finish();
}

criterion_group!(benches, bench_splat, bench_composite);
criterion_main!(benches);

//! Layout map drawing at 256×512: boundary map B, corner map C, and the layout depth, for a
//! cuboid and an L-shaped room.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use pnvs_core::{DVec2, FeatureMap, Room, Sigma, draw_boundaries, draw_corners};
use std::hint::black_box;

fn rooms() -> [(&'static str, Room); 2] {
    let p = DVec2::new;
    let cuboid = [p(-2.0, -1.5), p(3.0, -1.5), p(3.0, 2.5), p(-2.0, 2.5)];
    let l = [
        p(-1.0, -1.0),
        p(4.0, -1.0),
        p(4.0, 1.0),
        p(1.0, 1.0),
        p(1.0, 4.0),
        p(-1.0, 4.0),
    ];
    [
        ("cuboid", Room::new(&cuboid, -1.6, 1.2).unwrap()),
        ("l_shape", Room::new(&l, -1.6, 1.2).unwrap()),
    ]
}

fn bench_draw(c: &mut Criterion) {
    let mut group = c.benchmark_group("layout_maps_256x512");
    let mut b = FeatureMap::zeros(3, 256, 512).unwrap();
    let mut corners = FeatureMap::zeros(1, 256, 512).unwrap();
    let sigma = Sigma::default();
    for (name, room) in rooms() {
        group.bench_function(BenchmarkId::new("boundary", name), |bench| {
            bench.iter(|| draw_boundaries(black_box(&room), b.view_mut(), sigma).unwrap());
        });
        group.bench_function(BenchmarkId::new("corner", name), |bench| {
            bench.iter(|| draw_corners(black_box(&room), corners.view_mut(), sigma).unwrap());
        });
        group.bench_function(BenchmarkId::new("layout_depth", name), |bench| {
            bench.iter(|| room.layout_depth(corners.view_mut()).unwrap());
        });
    }
    group.finish();
}

criterion_group!(benches, bench_draw);
criterion_main!(benches);

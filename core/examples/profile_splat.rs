//! Runs the C = 64 splat of the benchmark a few times, for a profiler.
use pnvs_core::{DVec2, DVec3, FeatureMap, Room, SplatOptions, SplatOutput, splat};

fn main() {
    let poly = [
        DVec2::new(-2.0, -1.5),
        DVec2::new(3.0, -1.5),
        DVec2::new(3.0, 2.5),
        DVec2::new(-2.0, 2.5),
    ];
    let room = Room::new(&poly, -1.6, 1.2).unwrap();
    let mut depth = FeatureMap::zeros(1, 512, 1024).unwrap();
    room.layout_depth(depth.view_mut()).unwrap();
    let c = 64;
    let data = (0..c * 512 * 1024)
        .map(|k| (k % 1000) as f32 / 1000.0)
        .collect();
    let src = FeatureMap::from_vec(data, c, 512, 1024).unwrap();
    let mut out = FeatureMap::zeros(c, 256, 512).unwrap();
    let (mut w, mut z) = (vec![0.0; 256 * 512], vec![0.0; 256 * 512]);
    for _ in 0..5 {
        let o = SplatOutput {
            features: out.view_mut(),
            weights: &mut w,
            depth: &mut z,
        };
        splat(
            src.view(),
            depth.as_slice(),
            DVec3::new(0.6, 0.8, 0.0),
            o,
            SplatOptions::default(),
        )
        .unwrap();
    }
}

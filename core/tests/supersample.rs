//! The supersampled splat against the paper's splat of the 2× upsampled source: the same points
//! where every pixel splits, nearly the same image and holes at the default spacing with far
//! fewer points, the source itself from an unmoved camera, and its errors.

use pnvs_core::splat::{SUPERSAMPLE_SPACING, splat_supersampled};
use pnvs_core::{
    DVec2, DVec3, Error, FeatureMap, FeatureMapRef, Param, Room, SplatOptions, SplatOutput,
    SplatStats, ZBuffer, splat, upsample_nearest_2x,
};

/// A 4 × 5 m room with a 1 m box standing in it: layout depth with steps at the box's edges.
fn room_source(h: usize) -> (FeatureMap, Vec<f32>) {
    let corners = [
        DVec2::new(-1.5, -2.0),
        DVec2::new(2.5, -2.0),
        DVec2::new(2.5, 3.0),
        DVec2::new(-1.5, 3.0),
    ];
    let room = Room::new(&corners, -1.6, 1.2).unwrap();
    let mut depth = FeatureMap::zeros(1, h, 2 * h).unwrap();
    room.layout_depth(depth.view_mut()).unwrap();
    let mut depth = depth.into_vec();
    let w = 2 * h;
    // The box: columns around straight ahead, the rows below the horizon, at 1.8 m.
    for j in h / 2 + h / 16..h {
        for i in w / 2 - w / 20..w / 2 + w / 20 {
            depth[j * w + i] = depth[j * w + i].min(1.8);
        }
    }
    // A texture of a few pixels' period: structure that every sub-pixel shift shows.
    let data: Vec<f32> = (0..3 * h * w)
        .map(|k| {
            let (c, i, j) = (k / (h * w), k % w, k / w % h);
            0.5 + 0.4 * (0.9 * i as f32 + c as f32).sin() * (0.7 * j as f32).cos()
        })
        .collect();
    (FeatureMap::from_vec(data, 3, h, w).unwrap(), depth)
}

type Splatted = (SplatStats, Vec<f32>, Vec<f32>);

fn run(
    source: &FeatureMap,
    depth: &[f32],
    t: DVec3,
    options: SplatOptions,
    spacing: Option<f32>,
) -> Splatted {
    let h = source.height();
    let mut out = FeatureMap::zeros(source.channels(), h, 2 * h).unwrap();
    let (mut weights, mut zbuf) = (vec![0.0; 2 * h * h], vec![0.0; 2 * h * h]);
    let o = SplatOutput {
        features: out.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    let stats = match spacing {
        Some(s) => splat_supersampled(source.view(), depth, t, o, options, s),
        None => splat(source.view(), depth, t, o, options),
    }
    .unwrap();
    (stats, out.into_vec(), weights)
}

/// The paper's splat: the source and its depth nearest-upsampled 2×, into the source's size.
fn upsampled(source: &FeatureMap, depth: &[f32], t: DVec3, options: SplatOptions) -> Splatted {
    let (c, h, w) = (source.channels(), source.height(), source.width());
    let mut source2 = FeatureMap::zeros(c, 2 * h, 2 * w).unwrap();
    let mut depth2 = FeatureMap::zeros(1, 2 * h, 2 * w).unwrap();
    upsample_nearest_2x(source.view(), source2.view_mut()).unwrap();
    let depth1 = FeatureMapRef::from_slice(depth, 1, h, w).unwrap();
    upsample_nearest_2x(depth1, depth2.view_mut()).unwrap();
    let mut out = FeatureMap::zeros(c, h, w).unwrap();
    let (mut weights, mut zbuf) = (vec![0.0; h * w], vec![0.0; h * w]);
    let o = SplatOutput {
        features: out.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    let stats = splat(source2.view(), depth2.as_slice(), t, o, options).unwrap();
    (stats, out.into_vec(), weights)
}

const MOVES: [DVec3; 3] = [
    DVec3::new(0.6, 0.8, 0.0),
    DVec3::new(-0.4, -1.0, 0.3),
    DVec3::new(0.0, 1.2, -0.5),
];

#[test]
fn splitting_every_pixel_is_the_splat_of_the_upsampled_source() {
    let (source, depth) = room_source(64);
    for options in [
        SplatOptions::default(),
        SplatOptions {
            zbuffer: ZBuffer::Softmax { temperature: 0.1 },
            ..SplatOptions::default()
        },
    ] {
        for t in MOVES {
            let (stats, features, weights) = run(&source, &depth, t, options, Some(1e-6));
            let (want_stats, want_features, want_weights) = upsampled(&source, &depth, t, options);
            assert_eq!(stats.splatted, want_stats.splatted, "{t}");
            // The same points, summed in another order.
            for (a, b) in weights.iter().zip(&want_weights) {
                assert!(
                    (a - b).abs() <= 1e-5 * b.max(1.0),
                    "Σw {a} against {b} at {t}"
                );
            }
            for (a, b) in features.iter().zip(&want_features) {
                assert!((a - b).abs() <= 1e-4, "{a} against {b} at {t}");
            }
        }
    }
}

#[test]
fn the_default_spacing_keeps_the_image_and_the_holes_with_far_fewer_points() {
    let (source, depth) = room_source(256);
    let (h, w) = (256, 512);
    for t in MOVES {
        let options = SplatOptions::default();
        let (stats, features, weights) =
            run(&source, &depth, t, options, Some(SUPERSAMPLE_SPACING));
        let (want_stats, want_features, want_weights) = upsampled(&source, &depth, t, options);
        let share = stats.splatted as f64 / want_stats.splatted as f64;
        assert!(share < 0.5, "{share} of the points at {t}");
        // No crack opens: where the 2× splat covers a pixel with a quarter of a whole pixel's
        // weight (4·exp(−D/10) ≈ 3.6) or more, this one covers it too (outside the three rows at
        // each of the target's poles). The holes it adds lie in the thin margins of the 2×
        // splat's: at the edges of disocclusions, where its quarter-pixel points reach a little
        // further, and near the target's poles, where both splats are patchy.
        let hole = |w: f32| w <= 0.01;
        let more: Vec<usize> = (3 * w..(h - 3) * w)
            .filter(|&k| hole(weights[k]) && !hole(want_weights[k]))
            .collect();
        let cracks = more.iter().filter(|&&k| want_weights[k] > 0.9).count();
        assert_eq!(cracks, 0, "{cracks} cracks at {t}");
        assert!(
            more.len() * 200 <= h * w,
            "{} holes more at {t}",
            more.len()
        );
        // The image where both cover.
        let plane = h * w;
        let (mut sum, mut count) = (0.0f64, 0usize);
        for k in 0..plane {
            if !hole(weights[k]) && !hole(want_weights[k]) {
                for c in 0..3 {
                    let e = f64::from(features[c * plane + k] - want_features[c * plane + k]);
                    sum += e * e;
                }
                count += 3;
            }
        }
        let psnr = 10.0 * (1.0 / (sum / count as f64)).log10();
        assert!(psnr > 35.0, "{psnr:.2} dB at {t}");
    }
}

#[test]
fn an_unmoved_camera_gives_the_source_back() {
    let (source, depth) = room_source(32);
    let options = SplatOptions::default();
    let (stats, features, weights) = run(
        &source,
        &depth,
        DVec3::ZERO,
        options,
        Some(SUPERSAMPLE_SPACING),
    );
    // Neighbours land one pixel apart: no pixel splits.
    assert_eq!(stats.splatted, source.plane_len());
    for (a, b) in features.iter().zip(source.as_slice()) {
        assert!((a - b).abs() < 1e-5, "{a} against {b}");
    }
    // Each pixel weighs as the four points of the 2× splat: 4·exp(−D/10).
    for (w, d) in weights.iter().zip(&depth) {
        assert!((w - 4.0 * (-d / 10.0).exp()).abs() < 1e-4);
    }
}

#[test]
fn bad_pixels_are_counted_once_and_bad_spacings_refused() {
    let (source, mut depth) = room_source(32);
    depth[5] = f32::NAN;
    depth[700] = -1.0;
    let mut source = source.into_vec();
    source[900] = f32::INFINITY;
    let source = FeatureMap::from_vec(source, 3, 32, 64).unwrap();
    let t = DVec3::new(0.3, 0.9, 0.0);
    let (stats, features, _) = run(&source, &depth, t, SplatOptions::default(), Some(0.5));
    assert_eq!((stats.bad_depth, stats.bad_feature), (2, 1));
    assert!(features.iter().all(|x| x.is_finite()));
    for (spacing, error) in [
        (f32::NAN, Error::NonFinite(Param::Spacing)),
        (f32::INFINITY, Error::NonFinite(Param::Spacing)),
        (0.0, Error::OutOfRange(Param::Spacing)),
        (-1.0, Error::OutOfRange(Param::Spacing)),
    ] {
        let mut out = FeatureMap::zeros(3, 32, 64).unwrap();
        let (mut weights, mut zbuf) = (vec![0.0; 2048], vec![0.0; 2048]);
        let o = SplatOutput {
            features: out.view_mut(),
            weights: &mut weights,
            depth: &mut zbuf,
        };
        let got = splat_supersampled(
            source.view(),
            &depth,
            t,
            o,
            SplatOptions::default(),
            spacing,
        );
        assert_eq!(got, Err(error), "{spacing}");
    }
}

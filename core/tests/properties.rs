//! Property tests of the named invariants: coordinate round trips, the warp map, the splat.

mod common;

use common::{column, column_distance, row};
use pnvs_core::{
    Buffer, DVec2, DVec3, Equirect, Error, FeatureMap, FeatureMapRef, Param, SplatOptions,
    SplatOutput, Warp, WeightDepth, ZBuffer, splat,
};
use proptest::prelude::*;

fn grid() -> impl Strategy<Value = Equirect> {
    prop_oneof![
        Just(1u32),
        Just(2),
        Just(3),
        Just(64),
        Just(256),
        Just(512),
        Just(4096)
    ]
    .prop_map(|h| Equirect::with_height(h).unwrap())
}

fn grid_and_uv() -> impl Strategy<Value = (Equirect, DVec2)> {
    grid().prop_flat_map(|g| {
        (Just(g), column(g.width()), row(g.height())).prop_map(|(g, u, v)| (g, DVec2::new(u, v)))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// pixel → sphere → camera point → sphere → pixel returns within 1e-4 px, at the seam and the poles too.
    #[test]
    fn pixel_point_round_trip((g, uv) in grid_and_uv(), r in prop_oneof![1e-3f64..1e3, Just(1.0)]) {
        let p = g.uv_to_point(uv, r).unwrap();
        let (back, dist) = g.point_to_uv(p).unwrap();
        let du = column_distance(back.x, uv.x, f64::from(g.width()));
        prop_assert!(du <= 1e-4 && (back.y - uv.y).abs() <= 1e-4, "{uv:?} → {p:?} → {back:?}");
        prop_assert!((0.0..f64::from(g.width())).contains(&back.x), "u out of [0, W): {back:?}");
        prop_assert!((dist - r).abs() <= 1e-9 * r);
    }

    /// The warp map with t = 0 on one grid is the identity.
    #[test]
    fn warp_with_zero_translation_is_identity((g, uv) in grid_and_uv(), d in 1e-2f64..100.0) {
        let w = Warp::new(g, g, DVec3::ZERO).unwrap().map(uv, d).unwrap();
        prop_assert!(column_distance(w.uv.x, uv.x, f64::from(g.width())) <= 1e-6, "{uv:?} → {w:?}");
        prop_assert!((w.uv.y - uv.y).abs() <= 1e-6);
        prop_assert!((w.distance - d).abs() <= 1e-9 * d);
    }

    /// f(t) then f(−t) returns to the source pixel (onto a target grid of another size and back).
    #[test]
    fn warp_there_and_back(
        (g, uv) in grid_and_uv(),
        target_height in prop_oneof![Just(128u32), Just(256), Just(1024)],
        d in 0.1f64..50.0,
        t in (-2.0f64..2.0, -2.0f64..2.0, -1.0f64..1.0),
    ) {
        let target = Equirect::with_height(target_height).unwrap();
        let t = DVec3::new(t.0, t.1, t.2);
        let warp = Warp::new(g, target, t).unwrap();
        let Some(there) = warp.map(uv, d) else { return Ok(()) };
        let back = warp.inverse().map(there.uv, there.distance).unwrap();
        // Measured on the sphere (radians × H/π px): at the poles a column is no position at all.
        let a = g.uv_to_direction(uv).unwrap();
        let b = g.uv_to_direction(back.uv).unwrap();
        let error_px = a.cross(b).length().atan2(a.dot(b)) * f64::from(g.height()) / std::f64::consts::PI;
        prop_assert!(error_px <= 1e-4, "{uv:?} → {there:?} → {back:?}: {error_px} px");
        prop_assert!((back.distance - d).abs() <= 1e-9 * d.max(1.0));
    }
}

fn splat_case() -> impl Strategy<Value = (usize, usize, Vec<f32>, Vec<f32>)> {
    (
        1usize..=4,
        prop_oneof![Just(1usize), Just(2), Just(5), Just(16)],
    )
        .prop_flat_map(|(c, h)| {
            let n = h * 2 * h;
            (
                Just(c),
                Just(h),
                prop::collection::vec(-10.0f32..10.0, c * n),
                prop::collection::vec(0.2f32..30.0, n),
            )
        })
}

fn run_splat(
    c: usize,
    (sh, th): (usize, usize),
    features: &[f32],
    depth: &[f32],
    t: DVec3,
    options: SplatOptions,
) -> (FeatureMap, Vec<f32>, Vec<f32>) {
    let mut out = FeatureMap::zeros(c, th, 2 * th).unwrap();
    let mut weights = vec![0.0; th * 2 * th];
    let mut zbuf = vec![0.0; th * 2 * th];
    let src = FeatureMapRef::from_slice(features, c, sh, 2 * sh).unwrap();
    let output = SplatOutput {
        features: out.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    splat(src, depth, t, output, options).unwrap();
    (out, weights, zbuf)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// With t = 0 onto the source grid, every z-buffer reproduces the input.
    #[test]
    fn splat_with_zero_translation_reproduces_input(
        (c, h, features, depth) in splat_case(),
        zbuffer in prop_oneof![
            Just(ZBuffer::Soft { d_max: 10.0 }),
            Just(ZBuffer::Softmax { temperature: 0.5 }),
            Just(ZBuffer::Hard),
        ],
    ) {
        let options = SplatOptions { zbuffer, ..Default::default() };
        let (out, weights, zbuf) = run_splat(c, (h, h), &features, &depth, DVec3::ZERO, options);
        for (k, (&a, &b)) in out.as_slice().iter().zip(&features).enumerate() {
            prop_assert!((a - b).abs() <= 1e-5 * b.abs().max(1.0), "element {k}: {a} vs {b}");
        }
        prop_assert!(weights.iter().all(|&w| w > 0.0));
        for (&z, &d) in zbuf.iter().zip(&depth) {
            prop_assert!((z - d).abs() <= 1e-5 * d, "{z} vs {d}");
        }
    }

    /// Σ over the target of Σw equals Σ over the source of exp(−D/d_max), for either depth.
    #[test]
    fn splat_conserves_weight(
        (c, h, features, depth) in splat_case(),
        target_height in prop_oneof![Just(1usize), Just(3), Just(8)],
        t in (-1.0f64..1.0, -1.0f64..1.0, -0.5f64..0.5),
        source_depth in any::<bool>(),
    ) {
        let t = DVec3::new(t.0, t.1, t.2);
        let weight_depth = if source_depth { WeightDepth::Source } else { WeightDepth::Target };
        let options = SplatOptions { weight_depth, ..Default::default() };
        let (_, weights, _) = run_splat(c, (h, target_height), &features, &depth, t, options);
        let src = Equirect::with_height(h as u32).unwrap();
        let warp = Warp::new(src, Equirect::with_height(target_height as u32).unwrap(), t).unwrap();
        let mut expected = 0.0f64;
        for (k, &d) in depth.iter().enumerate() {
            let uv = src.pixel_center((k % (2 * h)) as u32, (k / (2 * h)) as u32);
            if let Some(hit) = warp.map(uv, f64::from(d)) {
                let dz = if source_depth { f64::from(d) } else { hit.distance };
                expected += (-dz / 10.0).exp();
            }
        }
        let total: f64 = weights.iter().map(|&w| f64::from(w)).sum();
        prop_assert!((total - expected).abs() <= 1e-4 * expected, "{total} vs {expected}");
    }
}

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        6 => 0.1f32..20.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-1.0),
        1 => Just(f32::MAX),
        1 => Just(f32::MIN_POSITIVE / 4.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// Bad per-pixel depths and features are skipped and counted; every output stays finite.
    #[test]
    fn splat_skips_and_counts_bad_pixels(
        h in 1usize..6,
        values in prop::collection::vec((any_f32(), any_f32()), 72),
        t in (-3.0f64..3.0, -3.0f64..3.0, -3.0f64..3.0),
        zbuffer in prop_oneof![
            Just(ZBuffer::Soft { d_max: 10.0 }),
            Just(ZBuffer::Softmax { temperature: 1e-3 }),
            Just(ZBuffer::Hard),
        ],
    ) {
        let n = h * 2 * h;
        let depth: Vec<f32> = values.iter().take(n).map(|v| v.0).collect();
        let features: Vec<f32> = values.iter().take(n).map(|v| v.1).collect();
        let t = DVec3::new(t.0, t.1, t.2);
        let mut out = FeatureMap::zeros(1, 4, 8).unwrap();
        let (mut weights, mut zbuf) = (vec![0.0; 32], vec![0.0; 32]);
        let output = SplatOutput { features: out.view_mut(), weights: &mut weights, depth: &mut zbuf };
        let src = FeatureMapRef::from_slice(&features, 1, h, 2 * h).unwrap();
        let stats = splat(src, &depth, t, output, SplatOptions { zbuffer, ..Default::default() }).unwrap();
        prop_assert_eq!(stats.splatted + stats.bad_depth + stats.bad_feature + stats.at_camera, n);
        let bad_depth = depth.iter().filter(|d| !(d.is_finite() && **d > 0.0)).count();
        prop_assert_eq!(stats.bad_depth, bad_depth);
        prop_assert!(out.as_slice().iter().all(|x| x.is_finite()), "{:?}", out.as_slice());
        prop_assert!(weights.iter().all(|w| w.is_finite() && *w >= 0.0));
        prop_assert!(zbuf.iter().all(|z| z.is_finite() && *z >= 0.0));
    }
}

#[test]
fn splat_rejects_wrong_buffers() {
    let src = vec![0.0f32; 2 * 8 * 16];
    let depth = vec![1.0f32; 8 * 16];
    let mut out = FeatureMap::zeros(2, 4, 8).unwrap();
    let (mut weights, mut zbuf) = (vec![0.0; 32], vec![0.0; 31]);
    let src = FeatureMapRef::from_slice(&src, 2, 8, 16).unwrap();
    let output = SplatOutput {
        features: out.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    assert_eq!(
        splat(src, &depth, DVec3::ZERO, output, SplatOptions::default()),
        Err(Error::BufferLength {
            buffer: Buffer::SplatDepth,
            expected: 32,
            actual: 31
        })
    );
    let mut zbuf = vec![0.0; 32];
    let output = SplatOutput {
        features: out.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    assert_eq!(
        splat(
            src,
            &depth[1..],
            DVec3::ZERO,
            output,
            SplatOptions::default()
        ),
        Err(Error::BufferLength {
            buffer: Buffer::SourceDepth,
            expected: 128,
            actual: 127
        })
    );
    let output = SplatOutput {
        features: out.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    assert_eq!(
        splat(
            src,
            &depth,
            DVec3::new(f64::NAN, 0.0, 0.0),
            output,
            SplatOptions::default()
        ),
        Err(Error::NonFinite(Param::Translation))
    );
    let mut one = FeatureMap::zeros(1, 4, 8).unwrap();
    let output = SplatOutput {
        features: one.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    assert_eq!(
        splat(src, &depth, DVec3::ZERO, output, SplatOptions::default()),
        Err(Error::Channels {
            buffer: Buffer::SplatTarget,
            expected: 2,
            actual: 1
        })
    );
    let mut odd = FeatureMap::zeros(2, 4, 9).unwrap();
    let (mut w9, mut z9) = (vec![0.0; 36], vec![0.0; 36]);
    let output = SplatOutput {
        features: odd.view_mut(),
        weights: &mut w9,
        depth: &mut z9,
    };
    assert_eq!(
        splat(src, &depth, DVec3::ZERO, output, SplatOptions::default()),
        Err(Error::Grid {
            width: 9,
            height: 4
        })
    );
}

/// A source wider than one tile (1024 columns) splats like any other: t = 0 reproduces it.
#[test]
fn splat_across_tiles_reproduces_input() {
    let (h, w) = (1024usize, 2048usize);
    let features: Vec<f32> = (0..h * w)
        .map(|k| ((k * 7919) % 997) as f32 / 997.0)
        .collect();
    let depth: Vec<f32> = (0..h * w).map(|k| 1.0 + (k % 13) as f32).collect();
    let (out, weights, _) = run_splat(
        1,
        (h, h),
        &features,
        &depth,
        DVec3::ZERO,
        SplatOptions::default(),
    );
    let worst = out
        .as_slice()
        .iter()
        .zip(&features)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(worst <= 1e-5, "worst difference {worst}");
    assert!(weights.iter().all(|&x| x > 0.0));
}

/// The splat by its definition, point by point in `f64`: where each source pixel lands
/// ([`Warp::map`]), its four neighbours with the seam and pole wraps, the z-buffer weights, then
/// `Σ w·F / (Σ w + ε)`. Returns the features, `Σ w` and the z-buffer depths.
fn splat_by_definition(
    c: usize,
    (sh, th): (usize, usize),
    features: &[f32],
    depth: &[f32],
    t: DVec3,
    zbuffer: ZBuffer,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (sw, tw) = (2 * sh, 2 * th);
    let src = Equirect::with_height(sh as u32).unwrap();
    let warp = Warp::new(src, Equirect::with_height(th as u32).unwrap(), t).unwrap();
    let hits: Vec<_> = (0..sh * sw)
        .map(|k| {
            let uv = src.pixel_center((k % sw) as u32, (k / sw) as u32);
            warp.map(uv, f64::from(depth[k]))
        })
        .collect();
    let nearest = |uv: DVec2| {
        let i = (uv.x.floor() as i64).rem_euclid(tw as i64) as usize;
        let j = (uv.y.floor() as i64).clamp(0, th as i64 - 1) as usize;
        j * tw + i
    };
    let mut zbuf = vec![f64::INFINITY; th * tw];
    for hit in hits.iter().flatten() {
        let z = &mut zbuf[nearest(hit.uv)];
        *z = z.min(f64::from(hit.distance as f32));
    }
    let (mut sum, mut total) = (vec![0.0; c * th * tw], vec![0.0; th * tw]);
    for (k, hit) in hits.iter().enumerate() {
        let Some(hit) = hit else { continue };
        let d = f64::from(hit.distance as f32);
        let (x, y) = (hit.uv.x - 0.5, hit.uv.y - 0.5);
        let (i0, j0) = (x.floor() as i64, y.floor() as i64);
        let (fx, fy) = (x - i0 as f64, y - j0 as f64);
        let mut corners = vec![];
        for (di, dj, b) in [
            (0, 0, (1.0 - fx) * (1.0 - fy)),
            (1, 0, fx * (1.0 - fy)),
            (0, 1, (1.0 - fx) * fy),
            (1, 1, fx * fy),
        ] {
            let (mut i, mut j) = (i0 + di, j0 + dj);
            if j < 0 || j >= th as i64 {
                i += tw as i64 / 2;
                j = if j < 0 { -1 - j } else { 2 * th as i64 - 1 - j };
            }
            corners.push((j as usize * tw + i.rem_euclid(tw as i64) as usize, b));
        }
        if zbuffer == ZBuffer::Hard {
            corners = vec![(nearest(hit.uv), 1.0)];
        }
        for (index, b) in corners {
            let w = b * match zbuffer {
                ZBuffer::Soft { d_max } => (-d / f64::from(d_max)).exp(),
                ZBuffer::Softmax { temperature } => {
                    (-(d - zbuf[index]).max(0.0) / f64::from(temperature)).exp()
                }
                _ => f64::from(u8::from(d <= zbuf[index])),
            };
            total[index] += w;
            for ch in 0..c {
                sum[ch * th * tw + index] += w * f64::from(features[ch * sh * sw + k]);
            }
        }
    }
    for (k, s) in sum.iter_mut().enumerate() {
        *s /= total[k % (th * tw)] + 1e-8;
    }
    let zbuf = zbuf
        .iter()
        .map(|&z| if z.is_finite() { z } else { 0.0 })
        .collect();
    (sum, total, zbuf)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The tiled, grouped splat (channels in lanes of 4 and 8, `Σ w` in a spare lane or alone,
    /// runs of points summed in registers) agrees with its definition, seam and poles included.
    #[test]
    fn splat_matches_its_definition(
        c in prop_oneof![Just(1usize), Just(3), Just(4), Just(5), Just(8), Just(9), Just(12)],
        (sh, th) in prop_oneof![Just((8usize, 4usize)), Just((16, 8)), Just((24, 24)), Just((20, 31))],
        t in (-1.0f64..1.0, -1.0f64..1.0, -0.6f64..0.6),
        zbuffer in prop_oneof![
            Just(ZBuffer::Soft { d_max: 10.0 }),
            Just(ZBuffer::Softmax { temperature: 0.3 }),
            Just(ZBuffer::Hard),
        ],
        seed in any::<u64>(),
    ) {
        let n = sh * 2 * sh;
        let mut state = seed | 1;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        // Walls 1–4 m away with steps, so points overlap and the z-buffer decides.
        let depth: Vec<f32> = (0..n).map(|k| 1.0 + 3.0 * next() * f32::from(u8::from(k % 7 != 0)) + 0.5).collect();
        let features: Vec<f32> = (0..c * n).map(|_| next() * 4.0 - 2.0).collect();
        let t = DVec3::new(t.0, t.1, t.2);
        let options = SplatOptions { zbuffer, ..Default::default() };
        let (out, weights, zbuf) = run_splat(c, (sh, th), &features, &depth, t, options);
        let (want, want_weights, want_zbuf) = splat_by_definition(c, (sh, th), &features, &depth, t, zbuffer);
        for (k, (&got, &want)) in weights.iter().zip(&want_weights).enumerate() {
            prop_assert!((f64::from(got) - want).abs() <= 1e-5 * want.max(1.0), "Σw at {k}: {got} vs {want}");
        }
        for (k, (&got, &want)) in zbuf.iter().zip(&want_zbuf).enumerate() {
            prop_assert!((f64::from(got) - want).abs() <= 1e-6 * want, "z-buffer at {k}: {got} vs {want}");
        }
        for (k, (&got, &want)) in out.as_slice().iter().zip(&want).enumerate() {
            // Where the weights are tiny, the ratio amplifies their rounding.
            let w = want_weights[k % (th * 2 * th)];
            if w > 1e-3 {
                prop_assert!((f64::from(got) - want).abs() <= 1e-4, "channel {} at {}: {got} vs {want}", k / (th * 2 * th), k % (th * 2 * th));
            }
        }
    }
}

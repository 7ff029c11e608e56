//! The splat on small grids with arbitrary depths, features, moves and options: errors only for
//! bad options, otherwise finite outputs, non-negative weights, counts that add up, and values
//! inside the range of the source features; the same for the supersampled splat at any spacing
//! (each pixel one to four points, as heavy as four) and for the ODS splat into either eye; its
//! holes looked up in the source along an arbitrary surface fill with values in the same range.
#![no_main]

use arbitrary::{Arbitrary, Unstructured};
use libfuzzer_sys::fuzz_target;
use pnvs_core::splat::ods::{Eye, splat_ods};
use pnvs_core::splat::{fill_from_source, splat_supersampled};
use pnvs_core::{
    FeatureMap, FeatureMapRef, MAX_FEATURE, SplatOptions, SplatOutput, WeightDepth, ZBuffer, splat,
};
use pnvs_fuzz::{float, grid, vec3};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let (src, dst) = (grid(u, 8)?, grid(u, 8)?);
    let c = u.int_in_range(1usize..=3)?;
    let n = src.pixels();
    let mut features = Vec::with_capacity(c * n);
    for _ in 0..c * n {
        features.push(float(u, 10.0)? as f32);
    }
    let mut depth = Vec::with_capacity(n);
    for _ in 0..n {
        depth.push(float(u, 20.0)? as f32);
    }
    let t = vec3(u, 5.0)?;
    let zbuffer = match u.int_in_range(0u8..=2)? {
        0 => ZBuffer::Soft {
            d_max: float(u, 20.0)? as f32,
        },
        1 => ZBuffer::Softmax {
            temperature: float(u, 1.0)? as f32,
        },
        _ => ZBuffer::Hard,
    };
    let weight_depth = if bool::arbitrary(u)? {
        WeightDepth::Source
    } else {
        WeightDepth::Target
    };
    let epsilon = if bool::arbitrary(u)? {
        1e-8
    } else {
        float(u, 1e-3)? as f32
    };
    let options = SplatOptions {
        zbuffer,
        weight_depth,
        epsilon,
    };

    let (th, tw) = (dst.height() as usize, dst.width() as usize);
    let mut out = FeatureMap::zeros(c, th, tw).unwrap();
    let (mut weights, mut zbuf) = (vec![-1.0f32; th * tw], vec![-1.0f32; th * tw]);
    let source =
        FeatureMapRef::from_slice(&features, c, src.height() as usize, src.width() as usize)
            .unwrap();
    let output = SplatOutput {
        features: out.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    let stats = match splat(source, &depth, t, output, options) {
        Ok(stats) => stats,
        Err(_) => {
            let positive = |x: f32| x.is_finite() && x > 0.0;
            let valid = t.is_finite()
                && epsilon.is_finite()
                && epsilon >= 0.0
                && match zbuffer {
                    ZBuffer::Soft { d_max } => positive(d_max),
                    ZBuffer::Softmax { temperature } => positive(temperature),
                    _ => true,
                };
            assert!(!valid, "valid input refused: {options:?} t={t:?}");
            return Ok(());
        }
    };
    assert_eq!(
        stats.splatted + stats.bad_depth + stats.bad_feature + stats.at_camera,
        n
    );
    assert_eq!(
        stats.bad_depth,
        depth
            .iter()
            .filter(|d| !(d.is_finite() && **d > 0.0))
            .count()
    );
    assert!(
        weights.iter().all(|w| w.is_finite() && *w >= 0.0),
        "{weights:?}"
    );
    assert!(zbuf.iter().all(|z| z.is_finite() && *z >= 0.0), "{zbuf:?}");
    let total: f32 = weights.iter().sum();
    assert!(
        total <= stats.splatted as f32 * (1.0 + 1e-5),
        "Σw {total} for {} points",
        stats.splatted
    );
    let max = features
        .iter()
        .filter(|x| x.abs() <= MAX_FEATURE)
        .fold(0.0f32, |m, x| m.max(x.abs()));
    for x in out.as_slice() {
        assert!(
            x.is_finite() && x.abs() <= max * (1.0 + 1e-5) + f32::MIN_POSITIVE,
            "{x} beyond {max}"
        );
    }
    // Supersampled, at any spacing: refused exactly when it is not finite and positive.
    let spacing = float(u, 4.0)? as f32;
    let output = SplatOutput {
        features: out.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    match splat_supersampled(source, &depth, t, output, options, spacing) {
        Ok(super_stats) => {
            assert!(
                spacing.is_finite() && spacing > 0.0,
                "spacing {spacing} accepted"
            );
            assert_eq!(super_stats.bad_depth, stats.bad_depth);
            // A pixel at the camera with a bad feature is bad here (features are checked per
            // pixel, the camera per point) and at the camera there.
            let (bad, at_camera) = (super_stats.bad_feature, stats.at_camera);
            assert!(bad >= stats.bad_feature && bad <= stats.bad_feature + at_camera);
            let pixels = n - stats.bad_depth - bad;
            let points = super_stats.splatted + super_stats.at_camera;
            assert!(
                points >= pixels && points <= 4 * pixels,
                "{points} points of {pixels}"
            );
            assert!(weights.iter().all(|w| w.is_finite() && *w >= 0.0));
            assert!(zbuf.iter().all(|z| z.is_finite() && *z >= 0.0));
            let total: f32 = weights.iter().sum();
            assert!(total <= 4.0 * pixels as f32 * (1.0 + 1e-5), "Σw {total}");
            for x in out.as_slice() {
                assert!(x.is_finite() && x.abs() <= max * (1.0 + 1e-5) + f32::MIN_POSITIVE);
            }
        }
        Err(_) => assert!(!(spacing.is_finite() && spacing > 0.0), "spacing {spacing}"),
    }
    // The ODS splat of the same source: the same guarantees, for any interpupillary distance.
    let ipd = float(u, 2.0)?;
    let eye = if bool::arbitrary(u)? {
        Eye::Left
    } else {
        Eye::Right
    };
    let output = SplatOutput {
        features: out.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    if let Ok(stats) = splat_ods(source, &depth, ipd, eye, output, options) {
        assert!(ipd > 0.0 && ipd <= 1.0, "ipd {ipd} accepted");
        assert_eq!(
            stats.splatted + stats.bad_depth + stats.bad_feature + stats.at_camera,
            n
        );
        assert!(weights.iter().all(|w| w.is_finite() && *w >= 0.0));
        assert!(zbuf.iter().all(|z| z.is_finite() && *z >= 0.0));
        for x in out.as_slice() {
            assert!(x.is_finite() && x.abs() <= max * (1.0 + 1e-5) + f32::MIN_POSITIVE);
        }
    }
    // Looking the holes up in the source along an arbitrary surface: refused exactly for a bad
    // tolerance or move; a filled pixel was a hole and gets values within the source's range,
    // the rest is left as it was.
    let tolerance = float(u, 1.5)?;
    let mut surface = Vec::with_capacity(th * tw);
    for _ in 0..th * tw {
        surface.push(float(u, 20.0)? as f32);
    }
    let mut holes = Vec::with_capacity(th * tw);
    for _ in 0..th * tw {
        holes.push(bool::arbitrary(u)?);
    }
    let (before, was) = (out.clone(), holes.clone());
    match fill_from_source(
        source,
        &depth,
        &surface,
        t,
        tolerance,
        out.view_mut(),
        &mut holes,
    ) {
        Ok(filled) => {
            assert!((0.0..1.0).contains(&tolerance) && t.is_finite());
            let now = was.iter().zip(&holes).filter(|(w, h)| **w && !**h).count();
            assert_eq!(filled, now);
            assert!(
                was.iter().zip(&holes).all(|(w, h)| *w || !*h),
                "a pixel became a hole"
            );
            for (k, (&a, &b)) in before.as_slice().iter().zip(out.as_slice()).enumerate() {
                let p = k % (th * tw);
                if was[p] && !holes[p] {
                    assert!(
                        b.is_finite() && b.abs() <= max * (1.0 + 1e-5) + f32::MIN_POSITIVE,
                        "{b} beyond {max}"
                    );
                } else {
                    assert!(a == b || (a.is_nan() && b.is_nan()), "pixel {p} changed");
                }
            }
        }
        Err(_) => assert!(!((0.0..1.0).contains(&tolerance) && t.is_finite())),
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});

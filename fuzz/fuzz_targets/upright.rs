//! Upright alignment over arbitrary panoramas, rotations and options: the estimate is a typed
//! error or a finite tilt whose leveling takes its up to Z, and rotating gives finite values
//! within the input's range (bilinear never overshoots), the identity a copy.
#![no_main]

use arbitrary::{Arbitrary, Unstructured};
use libfuzzer_sys::fuzz_target;
use pnvs_core::upright::{self, Rotation, Tilt, UprightOptions};
use pnvs_core::{DVec3, FeatureMap};
use pnvs_fuzz::{finite, float, grid, vec3};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let g = grid(u, 48)?;
    let (h, w) = (g.height() as usize, g.width() as usize);
    let channels = 1 + usize::from(u8::arbitrary(u)? % 3);
    let mut map = FeatureMap::zeros(channels, h, w).unwrap();
    // Blocks of random values, so that some inputs have long straight edges.
    let block = 1 + usize::from(u8::arbitrary(u)? % 16);
    let seed: Vec<f32> = (0..(h / block + 1) * (w / block + 1))
        .map(|_| {
            if u.is_empty() {
                Ok(0.5)
            } else if u8::arbitrary(u)? < 8 {
                float(u, 2.0).map(|x| x as f32)
            } else {
                finite(u, 1.0).map(|x| x as f32)
            }
        })
        .collect::<arbitrary::Result<_>>()?;
    let data = map.as_mut_slice();
    for c in 0..channels {
        for j in 0..h {
            for i in 0..w {
                data[c * h * w + j * w + i] = seed[(j / block) * (w / block + 1) + i / block];
            }
        }
    }
    let options = UprightOptions {
        max_tilt: if bool::arbitrary(u)? {
            float(u, 2.0)?
        } else {
            0.5
        },
        height: usize::from(u16::arbitrary(u)? % 600),
    };
    if let Ok(found) = upright::estimate(map.view(), &options) {
        let up = found.tilt.up();
        assert!(up.is_finite() && (up.length() - 1.0).abs() < 1e-9);
        assert!((found.tilt.leveling().apply(up) - DVec3::Z).length() < 1e-9);
        assert!(found.share.is_finite() && (0.0..=1.0 + 1e-9).contains(&found.share));
    }
    let rotation = match Rotation::about_axis(vec3(u, 2.0)?, float(u, 10.0)?) {
        Ok(r) => r,
        Err(_) => Tilt::new(float(u, 2.0)?, float(u, 4.0)?)
            .map(Tilt::leveling)
            .unwrap_or(Rotation::IDENTITY),
    };
    let out_grid = if bool::arbitrary(u)? { grid(u, 48)? } else { g };
    let (oh, ow) = (out_grid.height() as usize, out_grid.width() as usize);
    let mut out = FeatureMap::zeros(channels, oh, ow).unwrap();
    upright::rotate(map.view(), out.view_mut(), &rotation).unwrap();
    let finite = map.as_slice().iter().filter(|x| x.is_finite());
    let (lo, hi) = finite.fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| {
        (a.min(x), b.max(x))
    });
    if map.as_slice().iter().all(|x| x.abs() < 1e30) {
        // Four f32 weights sum to 1 within a few ulp, so a flat map of large values comes back
        // off by that much of its magnitude: the slack is relative to both spread and size.
        let slack = 1e-3 * (hi - lo).abs().max(1.0) + 1e-6 * lo.abs().max(hi.abs());
        assert!(
            out.as_slice()
                .iter()
                .all(|x| *x >= lo - slack && *x <= hi + slack)
        );
    }
    if rotation.is_identity() && out_grid == g {
        let bits = |m: &FeatureMap| m.as_slice().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&out), bits(&map));
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});

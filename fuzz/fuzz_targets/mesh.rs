//! The walk viewer's mesh over arbitrary depths, layout depths and edge thresholds: a typed
//! error, or finite vertices, texture coordinates in `[0, 1 + ½/W]`, indices in range, and every
//! triangle of the grid either kept or counted as cut. Then the mesh fills arbitrary holes of a
//! view from an arbitrary move (`fill_holes`, both modes), its indices sometimes broken: a typed
//! error, or only holes filled (and, seeing through, covered pixels taken by a nearer hit), each
//! with a convex mix of the texture and a positive finite distance.
#![no_main]

use arbitrary::{Arbitrary, Unstructured};
use libfuzzer_sys::fuzz_target;
use pnvs_core::{FeatureMap, mesh};
use pnvs_fuzz::{float, grid};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let g = grid(u, 12)?;
    let (h, w) = (g.height() as usize, g.width() as usize);
    let mut maps = [0.0f64, 0.0].map(|_| FeatureMap::zeros(1, h, w).unwrap());
    for map in &mut maps {
        for x in map.as_mut_slice() {
            *x = if u.is_empty() {
                2.0
            } else {
                float(u, 20.0)? as f32
            };
        }
    }
    let cut = if bool::arbitrary(u)? {
        mesh::Cut {
            edge: float(u, 2.0)? as f32,
            strong: float(u, 2.0)? as f32,
        }
    } else {
        mesh::Cut {
            edge: 0.1,
            strong: 0.5,
        }
    };
    let Ok(m) = mesh::depth_mesh(maps[0].view(), maps[1].view(), cut) else {
        return Ok(());
    };
    let vertices = (h + 2) * (w + 1);
    assert_eq!(m.positions.len(), 3 * vertices);
    assert_eq!(m.uvs.len(), 2 * vertices);
    assert!(m.positions.iter().all(|x| x.is_finite()));
    // The seam column's u, 1 + ½/W, rounded to f32.
    let widest = 1.0 + 0.5 / w as f32 + 1e-6;
    assert!(
        m.uvs.iter().all(|x| (0.0..=widest).contains(x)),
        "{:?}",
        m.uvs
    );
    assert!(m.indices.iter().all(|&k| (k as usize) < vertices));
    assert_eq!(m.indices.len() / 3 + m.cut, 2 * (h + 1) * w);
    fill(u, m, g)
}

fn fill(
    u: &mut Unstructured<'_>,
    mut m: mesh::Mesh,
    g: pnvs_core::Equirect,
) -> arbitrary::Result<()> {
    let target = grid(u, 12)?;
    let (h, w) = (g.height() as usize, g.width() as usize);
    let texture: Vec<f32> = (0..h * w)
        .map(|_| float(u, 1.0).map(|x| if x.abs() < 1e6 { x as f32 } else { 0.5 }))
        .collect::<Result<_, _>>()?;
    let texture = FeatureMap::from_vec(texture, 1, h, w).unwrap();
    let pixels = target.pixels();
    let mut holes: Vec<bool> = (0..pixels)
        .map(|_| bool::arbitrary(u))
        .collect::<Result<_, _>>()?;
    let translation = pnvs_core::DVec3::new(float(u, 3.0)?, float(u, 3.0)?, float(u, 3.0)?);
    if bool::arbitrary(u)? && !m.indices.is_empty() {
        let at = usize::arbitrary(u)? % m.indices.len();
        m.indices[at] = u32::arbitrary(u)?;
    }
    let mut image =
        FeatureMap::zeros(1, target.height() as usize, target.width() as usize).unwrap();
    image.as_mut_slice().fill(-1.0);
    // Covered pixels at some distance, so that a see-through fill may take them.
    let mut zbuffer: Vec<f32> = (0..pixels)
        .map(|_| float(u, 4.0).map(|x| x as f32))
        .collect::<Result<_, _>>()?;
    let see_through = bool::arbitrary(u)?;
    let mode = if see_through {
        mesh::FillMode::SeeThrough
    } else {
        mesh::FillMode::Holes
    };
    let (image_before, zbuffer_before) = (image.as_slice().to_vec(), zbuffer.clone());
    let before = holes.clone();
    let Ok(filled) = mesh::fill_holes(
        &m,
        texture.view(),
        translation,
        image.view_mut(),
        &mut holes,
        &mut zbuffer,
        mode,
    ) else {
        assert_eq!(holes, before, "a refused fill changes nothing");
        return Ok(());
    };
    let (lo, hi) = texture
        .as_slice()
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    let mut count = 0;
    for k in 0..pixels {
        let taken = if before[k] {
            !holes[k]
        } else {
            assert!(!holes[k], "a covered pixel stays covered");
            image.as_slice()[k].to_bits() != image_before[k].to_bits()
                || zbuffer[k].to_bits() != zbuffer_before[k].to_bits()
        };
        if taken {
            count += 1;
            let x = image.as_slice()[k];
            assert!(x >= lo - 1e-4 && x <= hi + 1e-4, "{x} outside [{lo}, {hi}]");
            assert!(zbuffer[k].is_finite() && zbuffer[k] > 0.0, "{}", zbuffer[k]);
            if !before[k] {
                assert!(see_through, "only a see-through fill takes covered pixels");
                assert!(zbuffer[k] < zbuffer_before[k], "and only with a nearer hit");
            }
        } else {
            assert_eq!(holes[k], before[k]);
            assert_eq!(image.as_slice()[k].to_bits(), image_before[k].to_bits());
            assert_eq!(zbuffer[k].to_bits(), zbuffer_before[k].to_bits());
        }
    }
    assert_eq!(count, filled);
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});

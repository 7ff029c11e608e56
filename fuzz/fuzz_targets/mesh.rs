//! The walk viewer's mesh over arbitrary depths, layout depths and edge thresholds: a typed
//! error, or finite vertices, texture coordinates in `[0, 1 + ½/W]`, indices in range, and every
//! triangle of the grid either kept or counted as cut.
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
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});

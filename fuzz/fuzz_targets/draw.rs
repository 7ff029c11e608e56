//! Boundary and corner maps on small grids: values in [0, 1], visible corners lit.
#![no_main]

use arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use pnvs_core::{FeatureMap, MAX_CORNERS, ProjectedCorner, Sigma, draw_boundaries, draw_corners};
use pnvs_fuzz::{float, grid, room, vec3};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let source = room(u)?;
    let view = source.moved(vec3(u, 2.0)?).unwrap_or(source);
    // Small grids and mostly small σ keep an execution in the tens of microseconds.
    let g = grid(u, 8)?;
    let s = float(u, 1.5)?;
    let Ok(sigma) = Sigma::new(s) else {
        assert!(!(s > 0.0 && s <= Sigma::MAX));
        return Ok(());
    };
    let (h, w) = (g.height() as usize, g.width() as usize);
    let mut b = FeatureMap::zeros(3, h, w).unwrap();
    let mut c = FeatureMap::zeros(1, h, w).unwrap();
    draw_boundaries(&view, b.view_mut(), sigma).unwrap();
    draw_corners(&view, c.view_mut(), sigma).unwrap();
    assert!(
        b.as_slice()
            .iter()
            .chain(c.as_slice())
            .all(|x| (0.0..=1.0).contains(x))
    );
    // Every column carries the ceiling and floor curves when σ is at least a pixel.
    if s >= 1.0 {
        let floor = (-0.5f64 / (2.0 * s * s)).exp() as f32 * 0.999;
        for channel in [1, 2] {
            let plane = b.view().plane(channel).unwrap();
            for i in 0..w {
                let best = (0..h).map(|j| plane[j * w + i]).fold(0.0f32, f32::max);
                assert!(
                    best >= floor || h < 4,
                    "column {i} channel {channel}: {best}"
                );
            }
        }
        let mut corners = [ProjectedCorner::default(); MAX_CORNERS];
        let n = view.project_corners(g, &mut corners).unwrap();
        for p in corners[..n].iter().filter(|p| p.visible) {
            let k = (p.floor.y.floor() as usize).min(h - 1) * w
                + (p.floor.x.floor() as usize).min(w - 1);
            assert!(
                c.as_slice()[k] >= floor,
                "corner {p:?}, σ {s}, {w}×{h}: {:?}",
                c.as_slice()
            );
        }
    }
    let mut wrong = FeatureMap::zeros(2, h, w).unwrap();
    assert!(draw_boundaries(&view, wrong.view_mut(), sigma).is_err());
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});

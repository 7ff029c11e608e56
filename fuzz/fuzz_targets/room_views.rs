//! A room seen from a moved camera: corners, columns, spans and depth are finite and as documented.
#![no_main]

use arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use pnvs_core::{FeatureMap, MAX_CORNERS, ProjectedCorner, VisibleSpan};
use pnvs_fuzz::{float, grid, room, vec3};
use std::f64::consts::{PI, TAU};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let source = room(u)?;
    let t = vec3(u, 3.0)?;
    let view = match source.moved(t) {
        Ok(moved) => {
            assert!(source.contains(t));
            moved
        }
        Err(_) => {
            assert!(!source.contains(t));
            source.clone()
        }
    };
    let g = grid(u, 512)?;
    let (w, h) = (f64::from(g.width()), f64::from(g.height()));
    let n = view.corners().len();

    let mut corners = [ProjectedCorner::default(); MAX_CORNERS];
    assert_eq!(view.project_corners(g, &mut corners).unwrap(), n);
    for c in &corners[..n] {
        assert!(
            (0.0..w).contains(&c.floor.x) && c.floor.x == c.ceiling.x,
            "{c:?}"
        );
        assert!(
            c.ceiling.y >= 0.0 && c.ceiling.y < 0.5 * h && c.floor.y > 0.5 * h && c.floor.y <= h,
            "{c:?}"
        );
        assert!(c.distance.is_finite() && c.distance > 0.0);
    }
    assert!(
        corners[..n].iter().any(|c| c.visible),
        "no corner visible from inside: {view:?}"
    );
    assert!(view.project_corners(g, &mut corners[..n - 1]).is_err());

    let i = u.int_in_range(0..=g.width() + 1)?;
    match view.column(g, i) {
        Ok(col) => {
            assert!(i < g.width());
            assert!(
                col.hit.wall < n && col.hit.distance.is_finite() && col.hit.distance > 0.0,
                "{col:?}"
            );
            assert!(col.ceiling_v < 0.5 * h && col.floor_v > 0.5 * h, "{col:?}");
        }
        Err(_) => assert!(i >= g.width()),
    }
    let lon = float(u, 4.0)?;
    assert_eq!(view.nearest_wall(lon).is_ok(), lon.is_finite());

    let mut spans = [VisibleSpan::default(); MAX_CORNERS];
    let count = view.visible_spans(&mut spans).unwrap();
    assert!((1..=n).contains(&count));
    let spans = &spans[..count];
    assert!((-PI..PI).contains(&spans[0].start), "{spans:?}");
    assert!(
        spans
            .windows(2)
            .all(|p| p[0].end == p[1].start && p[0].start < p[0].end),
        "{spans:?}"
    );
    let total: f64 = spans.iter().map(|s| s.end - s.start).sum();
    assert!((total - TAU).abs() < 1e-9, "{spans:?}");

    let dh = u.int_in_range(1usize..=16)?;
    let mut depth = FeatureMap::zeros(1, dh, 2 * dh).unwrap();
    view.layout_depth(depth.view_mut()).unwrap();
    assert!(
        depth.as_slice().iter().all(|d| d.is_finite() && *d > 0.0),
        "{:?}",
        depth.as_slice()
    );
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});

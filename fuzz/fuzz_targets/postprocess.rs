//! Layout post-processing on arbitrary maps (and on drawn maps of valid rooms, perturbed): a typed
//! error or a valid room with finite geometry and a confidence in [0, 1]; the consensus of the
//! maps and their mirror the same.
#![no_main]

use arbitrary::{Arbitrary, Unstructured};
use libfuzzer_sys::fuzz_target;
use pnvs_core::{
    CameraHeight, FeatureMap, FitOptions, Sigma, WallsFrom, draw_boundaries, draw_corners,
    fit_layout, fit_layout_views,
};
use pnvs_fuzz::{float, grid, room};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let g = grid(u, 12)?;
    let (h, w) = (g.height() as usize, g.width() as usize);
    let mut b = FeatureMap::zeros(3, h, w).unwrap();
    let mut c = FeatureMap::zeros(1, h, w).unwrap();
    if bool::arbitrary(u)? {
        let r = room(u)?;
        draw_boundaries(&r, b.view_mut(), Sigma::default()).unwrap();
        draw_corners(&r, c.view_mut(), Sigma::default()).unwrap();
        for _ in 0..u.int_in_range(0u8..=16)? {
            let k = u.choose_index(3 * h * w)?;
            b.as_mut_slice()[k] = float(u, 1.0)? as f32;
        }
    } else {
        for x in b.as_mut_slice().iter_mut().chain(c.as_mut_slice()) {
            *x = if u.is_empty() {
                0.0
            } else {
                float(u, 1.0)? as f32
            };
        }
    }
    let hc = float(u, 2.0)?;
    let Ok(height) = CameraHeight::new(hc) else {
        return Ok(());
    };
    let options = FitOptions {
        min_boundary: float(u, 0.5)? as f32,
        min_corner: float(u, 1.0)? as f32,
        nms_radius: std::num::NonZeroUsize::new(u.int_in_range(0usize..=8)?),
        margin: u.int_in_range(0usize..=4)?,
        merge_distance: float(u, 0.3)?,
        walls_from: *u.choose(&[WallsFrom::Floor, WallsFrom::Ceiling, WallsFrom::Both])?,
        min_candidate: float(u, 1.0)? as f32,
        corner_cost: float(u, 0.05)?,
        boundary_jump: float(u, 8.0)? as f32,
        refine: u.arbitrary()?,
    };
    if let Ok(fit) = fit_layout(b.view(), c.view(), height, options) {
        assert!((0.0..=1.0).contains(&fit.confidence), "{}", fit.confidence);
        assert!(fit.room.corners().iter().all(|p| p.is_finite()) && fit.room.area() > 0.0);
        assert!(fit.room.ceiling_z().is_finite() && fit.room.ceiling_z() > 0.0);
        assert_eq!(fit.room.camera_height(), height);
    }
    // The consensus of two views: the same maps and their mirror.
    let mut mb = b.clone();
    let w = b.width();
    for (o, i) in mb.as_mut_slice().chunks_mut(w).zip(b.as_slice().chunks(w)) {
        o.iter_mut().zip(i.iter().rev()).for_each(|(o, &i)| *o = i);
    }
    if let Ok(fit) = fit_layout_views(
        &[(b.view(), c.view()), (mb.view(), c.view())],
        height,
        options,
    ) {
        assert!(fit.room.corners().iter().all(|p| p.is_finite()) && fit.room.area() > 0.0);
        if let Some(a) = fit.agreement {
            assert!((0.0..=1.0).contains(&a), "{a}");
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});

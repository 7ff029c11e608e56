//! Rooms from arbitrary corner lists: a typed error or a finite room that rebuilds from its own
//! layout.
#![no_main]

use arbitrary::{Arbitrary, Unstructured};
use libfuzzer_sys::fuzz_target;
use pnvs_core::{CameraHeight, CornerOptions, DVec2, Error, LayoutFault, Room};
use pnvs_fuzz::{float, grid, room, uv};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let g = grid(u, 1024)?;
    let h = float(u, 3.0)?;
    let tolerance = float(u, 0.05)?;
    let mut points: Vec<DVec2> = Vec::new();
    if bool::arbitrary(u)? {
        // A real layout, then a few points broken.
        let truth = room(u)?;
        points.resize(2 * truth.corners().len(), DVec2::ZERO);
        truth.layout_points(g, &mut points).unwrap();
        for _ in 0..u.int_in_range(0u8..=2)? {
            let k = u.choose_index(points.len())?;
            points[k] = uv(u, g)?;
        }
    } else {
        for _ in 0..u.int_in_range(0usize..=140)? {
            points.push(uv(u, g)?);
        }
    }
    let Ok(height) = CameraHeight::new(h) else {
        assert!(!h.is_finite() || h <= 0.0);
        return Ok(());
    };
    let options = CornerOptions {
        column_tolerance: tolerance,
    };
    let room = match Room::from_corners(g, &points, height, options) {
        Ok(room) => room,
        Err(e) => {
            assert!(!e.to_string().is_empty());
            return Ok(());
        }
    };
    assert!(points.len() % 2 == 0 && points.iter().all(|p| p.is_finite()));
    assert!(room.corners().iter().all(|c| c.is_finite()), "{room:?}");
    assert!(
        room.ceiling_z().is_finite() && room.ceiling_z() > 0.0 && room.area() > 0.0,
        "{room:?}"
    );
    assert_eq!(room.camera_height(), height);

    let mut again = vec![DVec2::ZERO; points.len()];
    room.layout_points(g, &mut again).unwrap();
    match Room::from_corners(g, &again, height, CornerOptions::default()) {
        Ok(rebuilt) => {
            for (a, b) in rebuilt.corners().iter().zip(room.corners()) {
                assert!(
                    (*a - *b).length() <= 1e-6 * b.length().max(1.0),
                    "{a} vs {b}"
                );
            }
            let c = room.ceiling_z();
            assert!(
                (rebuilt.ceiling_z() - c).abs() <= 1e-6 * c.max(1.0),
                "{} vs {c}",
                rebuilt.ceiling_z()
            );
        }
        // A room on the edge of validity may fall off it by rounding; only geometric reasons.
        Err(Error::Layout(
            LayoutFault::SelfIntersecting { .. }
            | LayoutFault::ZeroArea
            | LayoutFault::DegenerateWall { .. },
        ))
        | Err(Error::CameraOutsideRoom) => {}
        Err(e) => panic!("a valid room's own layout was refused: {e} ({room:?})"),
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});

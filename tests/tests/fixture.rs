//! End to end on the real panorama in `tests/fixtures/` (HorizonNet's demo bedroom): the
//! geometric warp, its layout, and cycle consistency.

use pnvs_core::{CameraHeight, DVec2, DVec3, FeatureMap, ProjectedCorner};
use pnvs_tools::warp::{WarpInput, WarpSettings, warp};
use pnvs_tools::{files, image_io};

use pnvs_tests::fixture;

fn load() -> (FeatureMap, Vec<DVec2>) {
    let image = image_io::read_panorama(&fixture("bedroom.png")).unwrap();
    let layout =
        files::read_layout(&fixture("bedroom.layout.json"), image.grid().unwrap()).unwrap();
    (image, layout.points)
}

fn run(image: &FeatureMap, layout: &[DVec2], t: DVec3) -> pnvs_tools::warp::WarpOutput {
    let input = WarpInput {
        image,
        depth: None,
        layout,
        camera_height: CameraHeight::new(1.6).unwrap(),
        translation: t,
    };
    warp(input, &WarpSettings::default()).unwrap()
}

#[test]
fn bedroom_layout_makes_a_room_whose_corners_reproject() {
    let (image, layout) = load();
    let grid = image.grid().unwrap();
    let out = run(&image, &layout, DVec3::ZERO);
    let room = &out.room;
    assert_eq!(room.corners().len(), 8);
    let mut corners = vec![ProjectedCorner::default(); 8];
    room.project_corners(grid, &mut corners).unwrap();
    for (k, c) in corners.iter().enumerate() {
        // Floor corners reproject exactly; ceiling corners within the spread of the ceiling estimate.
        assert!(
            (c.floor - layout[2 * k + 1]).length() < 1e-6,
            "floor corner {k}: {:?} vs {:?}",
            c.floor,
            layout[2 * k + 1]
        );
        assert!(
            (c.ceiling.y - layout[2 * k].y).abs() < 8.0,
            "ceiling corner {k}: {:?} vs {:?}",
            c.ceiling,
            layout[2 * k]
        );
    }
}

#[test]
fn moves_up_to_one_and_a_half_metres_look_like_the_room() {
    let (image, layout) = load();
    for t in [
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::new(0.0, -1.5, 0.0),
        DVec3::new(0.6, 0.6, 0.3),
    ] {
        let out = run(&image, &layout, t);
        let holes = out.hole_fraction();
        assert!(
            holes > 0.0 && holes < 0.15,
            "{t}: {:.1}% holes",
            100.0 * holes
        );
        assert_eq!(
            out.stats.splatted,
            4 * image.width() * image.height(),
            "{t}"
        );
        let mean: f32 =
            out.image.as_slice().iter().sum::<f32>() / out.image.as_slice().len() as f32;
        let src_mean: f32 = image.as_slice().iter().sum::<f32>() / image.as_slice().len() as f32;
        assert!(
            (mean - src_mean).abs() < 0.1,
            "{t}: mean {mean} vs {src_mean}"
        );
    }
}

/// Warp there and back (t, then −t from the warped image with the moved layout's depth): on pixels
/// visible both ways the result matches the source.
#[test]
fn there_and_back_is_consistent() {
    let (image, layout) = load();
    let grid = image.grid().unwrap();
    let t = DVec3::new(0.0, 0.5, 0.0);
    let there = run(&image, &layout, t);
    let moved = there.room.moved(t).unwrap();
    let mut back_layout = vec![DVec2::ZERO; 2 * moved.corners().len()];
    moved.layout_points(grid, &mut back_layout).unwrap();
    let back = run(&there.image, &back_layout, -t);
    let plane = grid.pixels();
    let (mut sq, mut n) = (0.0f64, 0usize);
    for k in (0..plane).filter(|&k| !back.holes[k]) {
        for c in 0..3 {
            let d =
                f64::from(back.image.as_slice()[c * plane + k] - image.as_slice()[c * plane + k]);
            sq += d * d;
            n += 1;
        }
    }
    let psnr = 10.0 * (1.0 / (sq / n as f64)).log10();
    eprintln!(
        "cycle PSNR over {:.1}% of the pixels: {psnr:.2} dB",
        100.0 * n as f64 / (3 * plane) as f64
    );
    assert!(psnr > 22.0, "cycle PSNR {psnr:.2} dB");
}

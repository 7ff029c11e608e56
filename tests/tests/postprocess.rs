//! Layout post-processing on the real bedroom's layout and on the synthetic dataset's layouts:
//! maps drawn by the core from the known room, written to PNG and read back, fitted again.

use std::path::PathBuf;

use pnvs_core::layout_metrics::{corner_errors, layout_iou};
use pnvs_core::{
    CameraHeight, CornerOptions, DVec2, Equirect, FeatureMap, FitOptions, Room, Sigma,
    draw_boundaries, draw_corners, fit_layout,
};
use pnvs_tools::{files, image_io, samples};

use pnvs_tests::fixture;

/// The boundary and corner maps of `room` on `grid`.
fn draw_maps(room: &Room, grid: Equirect) -> (FeatureMap, FeatureMap) {
    let (hh, ww) = (grid.height() as usize, grid.width() as usize);
    let (mut b, mut c) = (
        FeatureMap::zeros(3, hh, ww).unwrap(),
        FeatureMap::zeros(1, hh, ww).unwrap(),
    );
    draw_boundaries(room, b.view_mut(), Sigma::default()).unwrap();
    draw_corners(room, c.view_mut(), Sigma::default()).unwrap();
    (b, c)
}

/// Draws B and C of `room`, writes them as 16-bit PNGs, reads them back and fits a room.
fn refit(room: &Room, grid: Equirect, h: f64, tag: &str) -> Room {
    let (hh, ww) = (grid.height() as usize, grid.width() as usize);
    let (b, c) = draw_maps(room, grid);
    let dir = std::env::temp_dir().join(format!("pnvs-fit-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let q = |x: f32| (x.clamp(0.0, 1.0) * 65535.0).round() as u16;
    let plane = hh * ww;
    let rgb: Vec<u16> = (0..plane)
        .flat_map(|k| {
            [
                q(b.as_slice()[k]),
                q(b.as_slice()[plane + k]),
                q(b.as_slice()[2 * plane + k]),
            ]
        })
        .collect();
    image::ImageBuffer::<image::Rgb<u16>, Vec<u16>>::from_raw(grid.width(), grid.height(), rgb)
        .unwrap()
        .save(dir.join("b.png"))
        .unwrap();
    let grey: Vec<u16> = c.as_slice().iter().map(|&x| q(x)).collect();
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(grid.width(), grid.height(), grey)
        .unwrap()
        .save(dir.join("c.png"))
        .unwrap();
    let b2 = image_io::read_map(&dir.join("b.png"), 3).unwrap();
    let c2 = image_io::read_map(&dir.join("c.png"), 1).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    fit_layout(
        b2.view(),
        c2.view(),
        CameraHeight::new(h).unwrap(),
        FitOptions::default(),
    )
    .unwrap()
    .room
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

#[test]
fn bedroom_layout_survives_drawing_and_fitting() {
    let grid = Equirect::new(1024, 512).unwrap();
    let layout = files::read_layout(&fixture("bedroom.layout.json"), grid).unwrap();
    let room = Room::from_corners(
        grid,
        &layout.points,
        CameraHeight::new(1.6).unwrap(),
        CornerOptions::default(),
    )
    .unwrap();
    let fit = refit(&room, grid, 1.6, "bedroom");
    let errors = corner_errors(&room, &fit, grid).unwrap();
    let (iou2, iou3) = layout_iou(&room, &fit, 400).unwrap();
    eprintln!(
        "bedroom: {} → {} corners, median corner error {:.3} px (max {:.3}), 2D IoU {iou2:.4}, 3D IoU {iou3:.4}",
        room.corners().len(),
        fit.corners().len(),
        median(errors.clone()),
        errors.iter().fold(0.0f64, |a, &b| a.max(b))
    );
    assert!(median(errors) <= 1.0 && iou3 >= 0.95, "{iou3}");
}

#[test]
fn synthetic_layouts_survive_drawing_and_fitting() {
    let mut ious = Vec::new();
    let mut errors = Vec::new();
    for set in ["easy", "hard"] {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("data/pnvs")
            .join(set);
        for entry in files::read_split(&dir, "train")
            .unwrap()
            .into_iter()
            .chain(files::read_split(&dir, "val").unwrap())
            .filter(|e| e.index == 0)
        {
            let sample = samples::read_sample(&dir, &entry.source(), entry.index).unwrap();
            // The sample is 128×256; draw and fit at 256×512 like the network's maps.
            let grid = Equirect::new(512, 256).unwrap();
            let points: Vec<DVec2> = sample.source_layout.iter().map(|p| *p * 2.0).collect();
            let h = sample.camera_height();
            let room = Room::from_corners(
                grid,
                &points,
                CameraHeight::new(h).unwrap(),
                CornerOptions::default(),
            )
            .unwrap();
            let fit = refit(&room, grid, h, &entry.source());
            errors.extend(corner_errors(&room, &fit, grid).unwrap());
            ious.push(layout_iou(&room, &fit, 300).unwrap().1);
        }
    }
    let (e, iou) = (median(errors), median(ious.clone()));
    eprintln!(
        "synthetic sample: {} rooms, median corner error {e:.3} px, median 3D IoU {iou:.4}, min {:.4}",
        ious.len(),
        ious.iter().fold(1.0f64, |a, &b| a.min(b))
    );
    assert!(e <= 1.0 && iou >= 0.95);
}

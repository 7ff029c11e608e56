//! The synthetic dataset is physically right: layouts transform exactly, the ground-truth-depth
//! splat reproduces the rendered target, and every file written reads back.

use std::path::PathBuf;

use pnvs_core::{CameraHeight, CornerOptions, DVec2, Equirect, FeatureMap, ProjectedCorner, Room};
use pnvs_formats::dataset::Axes;
use pnvs_synth::render;
use pnvs_tools::dataset::{self, DatasetSpec, Set};
use pnvs_tools::warp::{WarpSettings, splat_view};
use pnvs_tools::{files, image_io, samples};

const TWO: std::num::NonZeroU32 = std::num::NonZeroU32::new(2).unwrap();

fn sample_dir(set: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data/pnvs")
        .join(set)
}

fn spec(out: PathBuf, set: Set, grid: Equirect, scenes: usize) -> DatasetSpec {
    DatasetSpec {
        out,
        set,
        scenes,
        seed: 77,
        grid,
        shard: pnvs_tools::shard::Shard::ALL,
        val_fraction: 0.5,
        samples: TWO,
        threads: 2,
        first_scene: 0,
        furnishing: pnvs_synth::Furnishing::WithKitchens,
        mirrors: false,
        hdr: false,
    }
}

/// Source layout + camera height, moved by the camera translation, lands on the target's rendered
/// layout: checked in memory at 512×1024 and through the files of the committed sample.
#[test]
fn layouts_transform_onto_the_rendered_targets() {
    let grid = Equirect::new(1024, 512).unwrap();
    let mut worst = 0.0f64;
    for set in [Set::Easy, Set::Hard] {
        let s = spec(PathBuf::new(), set, grid, 4);
        for index in 0..4 {
            let plan = dataset::plan(&s, index).unwrap();
            let source = plan.scene_data.room_from(plan.source).unwrap();
            let mut layout = vec![DVec2::ZERO; 2 * source.corners().len()];
            source.layout_points(grid, &mut layout).unwrap();
            let built = Room::from_corners(
                grid,
                &layout,
                CameraHeight::new(plan.source.z).unwrap(),
                CornerOptions::default(),
            )
            .unwrap();
            for &target in &plan.targets {
                let moved = built.moved(target - plan.source).unwrap();
                let truth = plan.scene_data.room_from(target).unwrap();
                let n = truth.corners().len();
                let (mut a, mut b) = (
                    vec![ProjectedCorner::default(); n],
                    vec![ProjectedCorner::default(); n],
                );
                moved.project_corners(grid, &mut a).unwrap();
                truth.project_corners(grid, &mut b).unwrap();
                for (p, q) in a.iter().zip(&b).filter(|(_, q)| q.visible) {
                    worst = worst
                        .max((p.floor - q.floor).length())
                        .max((p.ceiling - q.ceiling).length());
                }
            }
        }
    }
    eprintln!("worst visible corner error {worst:.2e} px");
    assert!(worst <= 0.01, "worst visible corner error {worst} px");

    // Through the committed files (layout.txt rounded to 1e-4 px, camera to 0.1 mm).
    for set in ["easy", "hard"] {
        let dir = sample_dir(set);
        for entry in files::read_split(&dir, "train")
            .unwrap()
            .into_iter()
            .chain(files::read_split(&dir, "val").unwrap())
        {
            let sample = samples::read_sample(&dir, &entry.source(), entry.index).unwrap();
            let grid = sample.source.grid().unwrap();
            let room = Room::from_corners(
                grid,
                &sample.source_layout,
                CameraHeight::new(sample.camera_height()).unwrap(),
                CornerOptions::default(),
            )
            .unwrap();
            let moved = room.moved(sample.translation(&Axes::IDENTITY)).unwrap();
            let mut points = vec![DVec2::ZERO; 2 * moved.corners().len()];
            moved.layout_points(grid, &mut points).unwrap();
            let target = pnvs_tools::files::read_layout(
                &dir.join(format!("target_layout/{}.txt", sample.name)),
                grid,
            )
            .unwrap()
            .points;
            let visible =
                std::fs::read_to_string(dir.join(format!("target_visibility/{}.txt", sample.name)))
                    .unwrap();
            for ((p, q), v) in points.chunks(2).zip(target.chunks(2)).zip(visible.lines()) {
                if v == "1" {
                    let e = (p[0] - q[0]).length().max((p[1] - q[1]).length());
                    assert!(e <= 0.01, "{}: corner off by {e} px", sample.name);
                }
            }
        }
    }
}

/// Splatting the source with its ground-truth depth reproduces the rendered target where both
/// see the same surface: PSNR ≥ 30 dB at 512×1024.
#[test]
fn ground_truth_splat_reproduces_the_target() {
    let grid = Equirect::new(1024, 512).unwrap();
    for (set, index) in [(Set::Easy, 0), (Set::Hard, 1)] {
        let s = spec(PathBuf::new(), set, grid, 2);
        let mut plan = dataset::plan(&s, index).unwrap();
        // Geometry only: matte surfaces and a noise-free camera, so nothing depends on the
        // viewpoint but what the camera sees.
        for m in &mut plan.scene_data.materials {
            m.gloss = 0.0;
        }
        plan.scene_data.camera.noise = 0.0;
        let source = render(&plan.scene_data, plan.source, grid, TWO, 2).unwrap();
        let target_camera = plan.targets[0];
        let target = render(&plan.scene_data, target_camera, grid, TWO, 2).unwrap();
        let t = target_camera - plan.source;
        let settings = WarpSettings::default();
        let splatted = splat_view(&source.image, &source.depth, t, &settings).unwrap();
        // Visible in both: the source distance splatted onto the target pixel matches the source
        // distance of the point the target camera sees there (a depth test).
        let source_distance = FeatureMap::from_vec(source.depth.clone(), 1, 512, 1024).unwrap();
        let splatted_distance = splat_view(&source_distance, &source.depth, t, &settings).unwrap();
        let plane = grid.pixels();
        let (mut sq, mut n) = (0.0f64, 0usize);
        for k in 0..plane {
            if splatted.holes[k] {
                continue;
            }
            let uv = grid.pixel_center((k % 1024) as u32, (k / 1024) as u32);
            let seen = (grid.uv_to_point(uv, f64::from(target.depth[k])).unwrap() + t).length();
            if (seen - f64::from(splatted_distance.image.as_slice()[k])).abs() > 0.02 * seen {
                continue;
            }
            for c in 0..3 {
                let d = f64::from(
                    splatted.image.as_slice()[c * plane + k]
                        - target.image.as_slice()[c * plane + k],
                );
                sq += d * d;
            }
            n += 3;
        }
        let psnr = 10.0 * (1.0 / (sq / n as f64)).log10();
        let coverage = n as f64 / (3 * plane) as f64;
        eprintln!(
            "{set:?}: PSNR {psnr:.2} dB over {:.1}% of the pixels",
            100.0 * coverage
        );
        assert!(
            psnr >= 30.0 && coverage > 0.5,
            "{set:?}: {psnr:.2} dB over {coverage:.3}"
        );
    }
}

/// Every file written reads back as what was rendered.
#[test]
fn written_files_read_back() {
    let dir = std::env::temp_dir().join(format!("pnvs-roundtrip-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let grid = Equirect::new(128, 64).unwrap();
    let s = spec(dir.clone(), Set::Hard, grid, 2);
    dataset::write(&s).unwrap();
    let entries: Vec<_> = files::read_split(&dir, "train")
        .unwrap()
        .into_iter()
        .chain(files::read_split(&dir, "val").unwrap())
        .collect();
    assert_eq!(entries.len(), 2 * dataset::TARGETS);
    for entry in entries {
        let sample = samples::read_sample(&dir, &entry.source(), entry.index).unwrap();
        let scene_index: usize = entry.scene[6..11].parse().unwrap();
        let plan = dataset::plan(&s, scene_index).unwrap();
        let view = render(&plan.scene_data, plan.source, grid, TWO, 2).unwrap();
        // What was stored: the render after the camera's JPEG compression, if it has one.
        let mut rgb = image_io::to_rgb8(view.image.view()).unwrap();
        if let Some(quality) = plan.scene_data.camera.jpeg_quality {
            rgb = image_io::jpeg_round_trip(&rgb, quality).unwrap();
        }
        let stored = pnvs_pipeline::scene::panorama_from_bytes(rgb.as_raw(), 3, 128, 64).unwrap();
        let worst = |a: &[f32], b: &[f32]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0f32, f32::max)
        };
        assert!(worst(sample.source.as_slice(), stored.as_slice()) <= 1e-6);
        assert!(worst(&sample.source_depth, &view.depth) <= 0.0005 + 1e-6);
        assert!((sample.source_camera - plan.source).length() < 1e-4);
        assert!((sample.target_camera - plan.targets[entry.index]).length() < 1e-4);
        for (a, b) in sample.source_layout.iter().zip(&view.layout) {
            assert!((*a - *b).length() <= 1e-4, "{a} vs {b}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// With mirrors every room, camera, depth map and layout is the one it is without them, and
/// the panoramas show their glass.
#[test]
fn mirrors_change_the_pictures_and_nothing_else() {
    let grid = Equirect::new(128, 64).unwrap();
    let (plain, mirrored) = (
        spec(PathBuf::new(), Set::Easy, grid, 3),
        DatasetSpec {
            mirrors: true,
            ..spec(PathBuf::new(), Set::Easy, grid, 3)
        },
    );
    let mut changed = 0;
    for index in 0..3 {
        let (a, b) = (
            dataset::plan(&plain, index).unwrap(),
            dataset::plan(&mirrored, index).unwrap(),
        );
        assert_eq!((a.source, &a.targets), (b.source, &b.targets));
        assert_eq!(a.scene_data.boxes, b.scene_data.boxes);
        let mirrors = b.scene_data.openings.len() - a.scene_data.openings.len();
        assert!(
            (1..=3).contains(&mirrors),
            "scene {index}: {mirrors} mirrors"
        );
        let (u, v) = (
            render(&a.scene_data, a.source, grid, TWO, 2).unwrap(),
            render(&b.scene_data, b.source, grid, TWO, 2).unwrap(),
        );
        assert_eq!(u.depth, v.depth);
        assert_eq!(u.layout, v.layout);
        changed += u
            .image
            .as_slice()
            .iter()
            .zip(v.image.as_slice())
            .filter(|(x, y)| (*x - *y).abs() > 0.02)
            .count();
    }
    // Three rooms with one to three mirrors each: hundreds of the 3 × 8 192 values change.
    assert!(changed >= 300, "{changed} values changed");
}

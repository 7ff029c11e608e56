//! `pnvs render-path`'s work on the real bedroom: the frames of a short path are written, a
//! rerun skips them (resume), frames differ as the camera moves, a perspective frame looks where
//! its pose looks, and a path that leaves the room is refused before anything is rendered.

use pnvs_core::perspective::{Pinhole, render};
use pnvs_core::{CameraHeight, DVec3, FeatureMap, Limits};
use pnvs_formats::path::sample;
use pnvs_pipeline::{Models, SceneLayout};
use pnvs_tests::fixture;
use pnvs_tools::render_path::{self, Projection, frame_path};
use pnvs_tools::{batch, files, image_io};

/// A fresh folder of this test's own under the system's temporary folder.
fn scratch(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("pnvs-render-path-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn scene() -> (Models, pnvs_pipeline::Scene) {
    let models = Models::shipped().unwrap();
    let full = image_io::read_panorama(&fixture("bedroom.png")).unwrap();
    // Half size: the test is about the frames, not the resolution.
    let full = pnvs_core::resample::fit(&full, 256).unwrap();
    let layout = files::read_layout(&fixture("bedroom.layout.json"), full.grid().unwrap()).unwrap();
    let height = CameraHeight::new(1.6).unwrap();
    let scene = batch::scene(
        &models,
        &full,
        SceneLayout::Points(&layout.points),
        None,
        height,
    )
    .unwrap();
    (models, scene)
}

#[test]
fn frames_are_written_resumed_and_follow_the_path() {
    let (models, scene) = scene();
    let path = pnvs_formats::path::parse(b"0 0 0 0\n0 0.3 0 20\n", &Limits::DEFAULT).unwrap();
    let poses = sample(&path, 10.0, 0.5).unwrap();
    assert_eq!(
        poses.len(),
        7,
        "0.3 m at 0.5 m/s and 10 fps: 6 frames and the last pose"
    );
    let out = scratch("frames");
    let projection = Projection::Perspective {
        width: 64,
        height: 36,
        fov_y: 1.2,
    };
    let report = render_path::render(&scene, &models, &poses, projection, 10.0, &out, 2).unwrap();
    assert_eq!((report.frames, report.written, report.existing), (7, 7, 0));
    std::fs::remove_file(frame_path(&out, 3)).unwrap();
    let again = render_path::render(&scene, &models, &poses, projection, 10.0, &out, 2).unwrap();
    assert_eq!(
        (again.written, again.existing),
        (1, 6),
        "a rerun renders only the missing frame"
    );
    let first = image_io::read_panorama(&frame_path(&out, 0));
    // Perspective frames are not 2:1: read them as images.
    assert!(first.is_err(), "a 64×36 frame is not a panorama");
    let read = |k| image::open(frame_path(&out, k)).unwrap().to_rgb8();
    let (a, b) = (read(0), read(6));
    assert_eq!(a.dimensions(), (64, 36));
    let differ = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    assert!(
        differ > 64 * 36 / 2,
        "the moved, turned camera sees something else ({differ} pixels differ)"
    );
    // Frame 0 is the view at the source looking along +Y: the perspective of the composite there.
    let view = scene.view(&models, DVec3::ZERO).unwrap().composite.image;
    let mut expected = FeatureMap::zeros(3, 36, 64).unwrap();
    render(
        view.view(),
        expected.view_mut(),
        Pinhole::new(0.0, 0.0, 1.2).unwrap(),
    )
    .unwrap();
    let expected = image_io::to_rgb8(expected.view()).unwrap();
    assert_eq!(expected, a);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_path_out_of_the_room_is_refused_naming_the_frame() {
    let (models, scene) = scene();
    let path = pnvs_formats::path::parse(b"0 0 0\n0 30 0\n", &Limits::DEFAULT).unwrap();
    let poses = sample(&path, 30.0, 0.5).unwrap();
    let out = scratch("outside");
    let e = render_path::render(&scene, &models, &poses, Projection::Equirect, 30.0, &out, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("leaves the room at frame"), "{e}");
    assert!(!out.exists(), "nothing rendered");
}

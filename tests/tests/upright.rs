//! Upright alignment on the real bedroom and the page's example rooms, tilted by known
//! rotations (pitch and roll within ±20°, any heading): the vertical is found within 0.3° at the
//! median and 1° at worst, and the untilted panoramas read as level (≤ 0.2°), so they are left
//! as they are.

use pnvs_core::DVec3;
use pnvs_tests::fixture;
use pnvs_tools::{image_io, upright};

#[test]
fn tilted_copies_of_the_fixtures_are_straightened_within_a_third_of_a_degree() {
    let cases = upright::cases(5, 6, 20.0);
    let mut errors = Vec::new();
    for name in [
        "bedroom.png",
        "synthetic_90000_627665.png",
        "synthetic_90001_053730.png",
        "synthetic_90002_995688.png",
    ] {
        let image = image_io::read_panorama(&fixture(name)).unwrap();
        let own = upright::straighten(image.clone()).unwrap();
        let tilt = own.estimate.tilt.angle().to_degrees();
        assert!(tilt <= 0.2, "{name} reads {tilt:.3}° from level");
        // Level, so nothing is resampled.
        assert!(own.rotation.is_identity());
        assert_eq!(own.image.as_slice(), image.as_slice());
        for case in &cases {
            let error = upright::case_error(&image, case).unwrap();
            errors.push(error.unwrap_or_else(|| panic!("{name}: no estimate for {case:?}")));
        }
    }
    let [median, _, max] = upright::summary(&errors);
    assert!(
        median <= 0.3 && max <= 1.0,
        "median {median:.3}°, max {max:.3}°: {errors:?}"
    );
}

#[test]
fn the_real_tilted_capture_straightens_to_the_aligned_bedroom() {
    // HorizonNet's alignment of this capture is `bedroom.png`; it finds pitch −30.10°, roll
    // −0.04°. The two straightenings agree to about 40 dB.
    let tilted = image_io::read_panorama(&fixture("bedroom_tilted.png")).unwrap();
    let aligned = image_io::read_panorama(&fixture("bedroom.png")).unwrap();
    let s = upright::straighten(tilted).unwrap();
    let (pitch, roll) = (
        s.estimate.tilt.pitch_degrees(),
        s.estimate.tilt.roll_degrees(),
    );
    assert!(
        (pitch + 30.1).abs() < 0.5 && roll.abs() < 0.5,
        "pitch {pitch}, roll {roll}"
    );
    let psnr = pnvs_tools::metrics::psnr(s.image.view(), aligned.view()).unwrap();
    assert!(psnr > 36.0, "{psnr:.2} dB");
}

#[test]
fn a_case_tilts_the_vertical_by_its_pitch_and_roll() {
    // The tilted camera sees the world's up at the tilt's `up`, whatever its heading.
    for case in upright::cases(9, 20, 20.0) {
        let up = case.rotation().apply(DVec3::Z);
        assert!((up - case.tilt.up()).length() < 1e-12);
    }
}

/// The source view of room `scene` of the benchmark's 50 (`docs/benchmarks.md`, "Upright
/// alignment": `pnvs dataset --set hard --seed 2512`), rendered level at 1024×512 with 2
/// samples a pixel.
fn benchmark_room(scene: usize) -> pnvs_core::FeatureMap {
    let dir =
        std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("upright-{scene}"));
    std::fs::create_dir_all(&dir).unwrap();
    let grid = pnvs_core::Equirect::new(1024, 512).unwrap();
    let spec = pnvs_tools::dataset::DatasetSpec {
        out: dir.clone(),
        set: pnvs_tools::dataset::Set::Hard,
        scenes: 1,
        seed: 2512,
        grid,
        shard: pnvs_tools::shard::Shard::ALL,
        val_fraction: 0.0,
        samples: std::num::NonZeroU32::new(2).unwrap(),
        threads: 2,
        first_scene: scene,
        furnishing: pnvs_synth::Furnishing::WithKitchens,
        mirrors: false,
        hdr: false,
    };
    let plan = pnvs_tools::dataset::plan(&spec, scene).unwrap();
    let view = pnvs_synth::render(&plan.scene_data, plan.source, grid, spec.samples, 2).unwrap();
    let mut rgb = image_io::to_rgb8(view.image.view()).unwrap();
    if let Some(quality) = plan.scene_data.camera.jpeg_quality {
        rgb = image_io::jpeg_round_trip(&rgb, quality).unwrap();
    }
    let path = dir.join("source.png");
    image_io::save(&rgb.into(), &path).unwrap();
    image_io::read_panorama(&path).unwrap()
}

#[test]
fn a_room_with_few_vertical_edges_is_found_when_half_the_rows_lose_them() {
    // Scene 95026: pale walls and few vertical edges. Tilted by this case (23° in all), its
    // first look at half the rows found a vertical 45° off, and the straightened panorama then
    // showed no frame at all.
    let image = benchmark_room(95026);
    let case = upright::cases(1, 4, 20.0)[1];
    let error = upright::case_error(&image, &case).unwrap();
    assert!(error.is_some_and(|e| e < 1.0), "{case:?}: error {error:?}°");
}

#[test]
fn a_level_room_whose_first_look_is_off_by_degrees_reads_level() {
    // Scene 95020's first look at half the rows finds a vertical 2° off, so its second look is
    // at a copy turned by that and resampled, which reads 0.22°. Found within 1° of level
    // there, the panorama is looked at once more as it is.
    let image = benchmark_room(95020);
    let own = upright::straighten(image.clone()).unwrap();
    let tilt = own.estimate.tilt.angle().to_degrees();
    assert!(tilt <= 0.2, "reads {tilt:.3}° from level");
    assert!(own.rotation.is_identity());
    assert_eq!(own.image.as_slice(), image.as_slice());
}

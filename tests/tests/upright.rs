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
fn a_case_tilts_the_vertical_by_its_pitch_and_roll() {
    // The tilted camera sees the world's up at the tilt's `up`, whatever its heading.
    for case in upright::cases(9, 20, 20.0) {
        let up = case.rotation().apply(DVec3::Z);
        assert!((up - case.tilt.up()).length() < 1e-12);
    }
}

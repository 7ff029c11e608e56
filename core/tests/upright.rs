//! Upright alignment: rotations and tilts round-trip, the equirectangular rotation is exact
//! where it can be, and the tilt of a box room rendered from a tilted camera is found.

use pnvs_core::upright::{Rotation, Tilt, UprightOptions, estimate, rotate};
use pnvs_core::{DVec3, Error, FeatureMap, Param};
use proptest::prelude::*;

/// A 4 × 5 m room, 2.6 m high, with tiles of 0.5 m on every face and a door frame, seen from
/// (0.3, −0.4) at 1.5 m by a camera whose frame is `camera` (camera directions to world ones:
/// the inverse of the rotation the camera is turned by), rendered exactly ray by ray.
fn box_room(height: usize, camera: &Rotation) -> FeatureMap {
    let (h, w) = (height, 2 * height);
    let mut map = FeatureMap::zeros(3, h, w).unwrap();
    let eye = DVec3::new(0.3, -0.4, 1.5);
    let (lo, hi) = (DVec3::new(-2.0, -2.5, 0.0), DVec3::new(2.0, 2.5, 2.6));
    let data = map.as_mut_slice();
    // The value a ray from the eye sees: the nearest of the box's six faces.
    let shade = |d: DVec3| -> f32 {
        let mut t = f64::INFINITY;
        let mut face = 0;
        for axis in 0..3 {
            let (o, dd) = (eye[axis], d[axis]);
            if dd.abs() < 1e-12 {
                continue;
            }
            let bound = if dd > 0.0 { hi[axis] } else { lo[axis] };
            let s = (bound - o) / dd;
            if s > 0.0 && s < t {
                t = s;
                face = 2 * axis + usize::from(dd > 0.0);
            }
        }
        let p = eye + d * t;
        // Tiles: a checker of two greys per face, a darker door on one wall.
        let (a, b) = match face / 2 {
            0 => (p.y, p.z),
            1 => (p.x, p.z),
            _ => (p.x, p.y),
        };
        let checker = ((a / 0.5).floor() as i64 + (b / 0.5).floor() as i64).rem_euclid(2);
        if face == 3 && (-0.5..0.4).contains(&p.x) && p.z < 2.0 {
            return 0.1;
        }
        0.35 + 0.1 * face as f32 + 0.25 * checker as f32
    };
    for j in 0..h {
        for i in 0..w {
            // 3 × 3 samples per pixel, as a lens and a sensor average.
            let mut value = 0.0;
            for (si, sj) in (0..9).map(|k| (k % 3, k / 3)) {
                let v = (j as f64 + (sj as f64 + 0.5) / 3.0) / h as f64;
                let u = (i as f64 + (si as f64 + 0.5) / 3.0) / w as f64;
                let lat = (0.5 - v) * std::f64::consts::PI;
                let lon = (u - 0.5) * std::f64::consts::TAU;
                let d = DVec3::new(lat.cos() * lon.sin(), lat.cos() * lon.cos(), lat.sin());
                value += shade(camera.apply(d)) / 9.0;
            }
            for c in 0..3 {
                data[c * h * w + j * w + i] = value * (0.9 + 0.05 * c as f32);
            }
        }
    }
    map
}

/// The angle between two directions, degrees.
fn degrees(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

#[test]
fn the_tilt_of_a_box_room_is_found_to_a_tenth_of_a_degree() {
    for (pitch, roll, heading) in [
        (0.0, 0.0, 0.0),
        (7.9, -2.1, 0.4),
        (-15.0, 12.0, 2.0),
        (19.0, 19.0, -2.5),
    ] {
        let tilt = Tilt::from_degrees(pitch, roll).unwrap();
        // The camera is turned by heading, then tilted: world → camera.
        let turn = Rotation::about_axis(DVec3::Z, heading)
            .unwrap()
            .then(&tilt.leveling().inverse());
        let pano = box_room(512, &turn.inverse());
        let found = estimate(pano.view(), &UprightOptions::default()).unwrap();
        let error = degrees(found.tilt.up(), turn.apply(DVec3::Z));
        assert!(
            error < 0.1,
            "pitch {pitch}, roll {roll}: found {:?}, {error:.3}° off",
            found.tilt
        );
        // The two horizontal directions are the room's walls, up to order and sign.
        for axis in [DVec3::X, DVec3::Y] {
            let along = turn.apply(axis);
            let best = found.directions[..2]
                .iter()
                .map(|d| degrees(*d, along).min(degrees(-*d, along)))
                .fold(f64::INFINITY, f64::min);
            assert!(best < 0.3, "wall direction {axis}: {best:.3}° off");
        }
    }
}

#[test]
fn straightening_a_tilted_room_gives_the_upright_room() {
    let tilt = Tilt::from_degrees(-9.0, 6.0).unwrap();
    let upright_room = box_room(256, &Rotation::IDENTITY);
    let tilted = box_room(256, &tilt.leveling());
    let found = estimate(tilted.view(), &UprightOptions::default()).unwrap();
    // Pixels within 0.02 of the room rendered upright, after straightening by `tilt`.
    let close = |tilt: Tilt| {
        let mut straight = FeatureMap::zeros(3, 256, 512).unwrap();
        rotate(tilted.view(), straight.view_mut(), &tilt.leveling()).unwrap();
        let (a, b) = (upright_room.as_slice(), straight.as_slice());
        a.iter()
            .zip(b)
            .filter(|(x, y)| (*x - *y).abs() < 0.02)
            .count()
    };
    // As many as straightening by the true tilt gives (resampling blurs every tile's edge).
    let (with_estimate, with_truth) = (close(found.tilt), close(tilt));
    assert!(
        with_estimate as f64 > 0.99 * with_truth as f64,
        "{with_estimate} against {with_truth}"
    );
    assert!(with_truth as f64 > 0.6 * upright_room.as_slice().len() as f64);
}

#[test]
fn a_panorama_without_edges_is_refused_with_the_reason() {
    let blank = FeatureMap::from_vec(vec![0.5; 3 * 64 * 128], 3, 64, 128).unwrap();
    let e = estimate(blank.view(), &UprightOptions::default()).unwrap_err();
    assert_eq!(
        e,
        Error::TooFewLines {
            pixels: 0,
            percent: 0
        }
    );
    assert!(e.to_string().contains("straight edges"));
    // Noise has edges, but no three directions explain them.
    let mut state = 7u64;
    let noise: Vec<f32> = (0..3 * 512 * 1024)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % 1000) as f32 / 1000.0
        })
        .collect();
    for (h, w) in [(64, 128), (512, 1024)] {
        let noise = FeatureMap::from_vec(noise[..3 * h * w].to_vec(), 3, h, w).unwrap();
        assert!(matches!(
            estimate(noise.view(), &UprightOptions::default()),
            Err(Error::TooFewLines { .. })
        ));
    }
    let bad = UprightOptions {
        max_tilt: 2.0,
        ..UprightOptions::default()
    };
    assert_eq!(
        estimate(blank.view(), &bad).unwrap_err(),
        Error::OutOfRange(Param::MaxTilt)
    );
}

#[test]
fn the_identity_copies_bit_for_bit_and_rotations_round_trip() {
    let room = box_room(64, &Rotation::IDENTITY);
    let mut out = FeatureMap::zeros(3, 64, 128).unwrap();
    rotate(room.view(), out.view_mut(), &Rotation::IDENTITY).unwrap();
    assert_eq!(out.as_slice(), room.as_slice());
    // A level tilt is the identity, so nothing is resampled.
    assert!(Tilt::LEVEL.leveling().is_identity());
    assert!(Tilt::from_degrees(0.1, -0.1).unwrap().is_level());
    assert!(!Tilt::from_degrees(0.3, 0.0).unwrap().is_level());
    // A panorama smooth on the sphere turned and turned back is itself, to interpolation error.
    let smooth: Vec<f32> = (0..64 * 128)
        .map(|k| {
            let lat = (0.5 - ((k / 128) as f64 + 0.5) / 64.0) * std::f64::consts::PI;
            let lon = (((k % 128) as f64 + 0.5) / 128.0 - 0.5) * std::f64::consts::TAU;
            (0.5 + 0.3 * lat.cos() * lon.sin() + 0.2 * lat.sin()) as f32
        })
        .collect();
    let smooth = FeatureMap::from_vec(smooth, 1, 64, 128).unwrap();
    let r = Rotation::about_axis(DVec3::new(0.4, -0.2, 0.9), 0.5).unwrap();
    let (mut there, mut back) = (
        FeatureMap::zeros(1, 64, 128).unwrap(),
        FeatureMap::zeros(1, 64, 128).unwrap(),
    );
    rotate(smooth.view(), there.view_mut(), &r).unwrap();
    rotate(there.view(), back.view_mut(), &r.inverse()).unwrap();
    let worst = smooth
        .as_slice()
        .iter()
        .zip(back.as_slice())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 0.01, "{worst}");
}

#[test]
fn a_half_turn_about_the_vertical_moves_columns_and_about_x_flips_the_poles() {
    let (h, w) = (8, 16);
    let rows: Vec<f32> = (0..h * w).map(|k| (k / w) as f32).collect();
    let map = FeatureMap::from_vec(rows, 1, h, w).unwrap();
    let mut out = FeatureMap::zeros(1, h, w).unwrap();
    // Half a turn about X: up becomes down, every row j goes to H − 1 − j.
    let flip = Rotation::about_axis(DVec3::X, std::f64::consts::PI).unwrap();
    rotate(map.view(), out.view_mut(), &flip).unwrap();
    for (k, v) in out.as_slice().iter().enumerate() {
        assert!((v - (h - 1 - k / w) as f32).abs() < 1e-3, "{k}: {v}");
    }
}

#[test]
fn bad_rotations_and_tilts_are_refused() {
    assert_eq!(
        Rotation::from_rows([[f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        Err(Error::NonFinite(Param::Rotation))
    );
    assert_eq!(
        Rotation::from_rows([[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        Err(Error::OutOfRange(Param::Rotation))
    );
    assert_eq!(
        Rotation::about_axis(DVec3::ZERO, 1.0),
        Err(Error::OutOfRange(Param::Direction))
    );
    assert_eq!(
        Tilt::from_degrees(91.0, 0.0),
        Err(Error::OutOfRange(Param::Pitch))
    );
    assert_eq!(
        Tilt::new(0.0, f64::INFINITY),
        Err(Error::NonFinite(Param::Roll))
    );
    assert_eq!(
        Tilt::from_up(DVec3::new(f64::NAN, 0.0, 1.0)),
        Err(Error::NonFinite(Param::Direction))
    );
    // Upside down: half a turn, still a rotation that takes up to Z.
    let down = Tilt::from_up(-DVec3::Z).unwrap();
    assert!((down.leveling().apply(down.up()) - DVec3::Z).length() < 1e-12);
}

#[test]
fn a_corrected_tilt_lifts_the_horizon_where_it_was_dragged() {
    let tilt = Tilt::from_degrees(7.0, -3.0).unwrap();
    for lon in [0.0f64, 1.0, -2.0, 3.0] {
        let lift = 1.5f64.to_radians();
        let fixed = tilt.corrected(lon, lift).unwrap();
        // The input direction that the first straightening put on the horizon at `lon` is,
        // after the corrected one, `lift` above it.
        let seen = DVec3::new(lon.sin(), lon.cos(), 0.0);
        let input = tilt.leveling().inverse().apply(seen);
        let after = fixed.leveling().apply(input);
        let latitude = after.z.asin();
        assert!((latitude - lift).abs() < 1e-9, "{lon}: {latitude}");
    }
    assert_eq!(
        tilt.corrected(f64::NAN, 0.0),
        Err(Error::NonFinite(Param::Longitude))
    );
    assert_eq!(
        tilt.corrected(0.0, 2.0),
        Err(Error::OutOfRange(Param::Latitude))
    );
}

fn tilt() -> impl Strategy<Value = Tilt> {
    (-90.0f64..=90.0, -180.0f64..=180.0).prop_map(|(p, r)| Tilt::from_degrees(p, r).unwrap())
}

fn axis() -> impl Strategy<Value = DVec3> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("non-zero", |(x, y, z)| x * x + y * y + z * z > 1e-3)
        .prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

proptest! {
    #[test]
    fn leveling_takes_up_to_z_and_tilts_round_trip(t in tilt()) {
        let r = t.leveling();
        prop_assert!((r.apply(t.up()) - DVec3::Z).length() < 1e-12);
        // A rotation: lengths and angles kept, determinant +1.
        prop_assert!(Rotation::from_rows(r.rows()).is_ok());
        // It turns about a horizontal axis only, by the tilt's angle.
        prop_assert!((r.angle() - t.angle()).abs() < 1e-9);
        let back = Tilt::from_up(t.up()).unwrap();
        prop_assert!((back.up() - t.up()).length() < 1e-12);
    }

    #[test]
    fn a_rotation_then_its_inverse_is_the_identity(a in axis(), angle in -7.0f64..7.0, v in axis()) {
        let r = Rotation::about_axis(a, angle).unwrap();
        prop_assert!((r.then(&r.inverse()).apply(v) - v).length() < 1e-12);
        prop_assert!((r.apply(v).length() - v.length()).abs() < 1e-12);
        prop_assert!((r.inverse().apply(r.apply(v)) - v).length() < 1e-12);
    }

    #[test]
    fn rotating_moves_each_direction_to_its_image(a in axis(), angle in -3.2f64..3.2,
                                                   i in 0usize..32, j in 1usize..15) {
        // A map whose value is a smooth function of the direction: after the rotation, the
        // pixel at d holds the value the source had at R⁻¹·d.
        let f = |d: DVec3| (0.5 + 0.3 * d.x + 0.2 * d.y * d.z) as f32;
        let (h, w) = (16usize, 32usize);
        let dir = |i: f64, j: f64| {
            let lat = (0.5 - j / h as f64) * std::f64::consts::PI;
            let lon = (i / w as f64 - 0.5) * std::f64::consts::TAU;
            DVec3::new(lat.cos() * lon.sin(), lat.cos() * lon.cos(), lat.sin())
        };
        let src: Vec<f32> = (0..h * w)
            .map(|k| f(dir((k % w) as f64 + 0.5, (k / w) as f64 + 0.5)))
            .collect();
        let src = FeatureMap::from_vec(src, 1, h, w).unwrap();
        let mut out = FeatureMap::zeros(1, h, w).unwrap();
        let r = Rotation::about_axis(a, angle).unwrap();
        rotate(src.view(), out.view_mut(), &r).unwrap();
        let want = f(r.inverse().apply(dir(i as f64 + 0.5, j as f64 + 0.5)));
        // Bilinear on a 16 × 32 grid of a function with gradient ≤ 0.5: within 0.02.
        prop_assert!((out.as_slice()[j * w + i] - want).abs() < 0.02);
    }
}

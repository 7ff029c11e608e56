//! Golden boundary and corner maps of a cuboid and an L-shaped room, each seen from two camera
//! positions, at 256×512.
//!
//! The PNGs in `tests/golden/` are compared with a tolerance of 2/255 per value (8-bit files).
//! Regenerate them only on purpose: `PNVS_BLESS=1 cargo test -p pnvs-tests --test golden`.

use std::path::PathBuf;

use pnvs_core::{DVec2, DVec3, FeatureMap, Room, Sigma, draw_boundaries, draw_corners};

const H: usize = 256;
const W: usize = 512;
const TOLERANCE: f32 = 2.0 / 255.0;

fn rooms() -> Vec<(&'static str, Room)> {
    let p = DVec2::new;
    let cuboid = [p(-2.0, -1.5), p(3.0, -1.5), p(3.0, 2.5), p(-2.0, 2.5)];
    let l = [
        p(-1.0, -1.0),
        p(4.0, -1.0),
        p(4.0, 1.0),
        p(1.0, 1.0),
        p(1.0, 4.0),
        p(-1.0, 4.0),
    ];
    vec![
        ("cuboid", Room::new(&cuboid, -1.6, 1.2).unwrap()),
        ("l_shape", Room::new(&l, -1.5, 1.3).unwrap()),
    ]
}

fn views() -> [(&'static str, DVec3); 2] {
    [
        ("source", DVec3::ZERO),
        ("moved", DVec3::new(0.7, 0.4, 0.1)),
    ]
}

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("golden")
}

fn quantize(x: f32) -> u8 {
    (x.clamp(0.0, 1.0) * 255.0).round() as u8
}

fn check(name: &str, map: &FeatureMap) {
    let path = golden_dir().join(format!("{name}.png"));
    let plane = H * W;
    let data = map.as_slice();
    if pnvs_tests::bless() {
        let image: image::DynamicImage = if map.channels() == 3 {
            image::RgbImage::from_fn(W as u32, H as u32, |i, j| {
                let k = j as usize * W + i as usize;
                image::Rgb([
                    quantize(data[k]),
                    quantize(data[plane + k]),
                    quantize(data[2 * plane + k]),
                ])
            })
            .into()
        } else {
            image::GrayImage::from_fn(W as u32, H as u32, |i, j| {
                image::Luma([quantize(data[j as usize * W + i as usize])])
            })
            .into()
        };
        image.save(&path).unwrap();
        return;
    }
    let golden = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (bless with PNVS_BLESS=1)", path.display()));
    assert_eq!(
        (golden.width() as usize, golden.height() as usize),
        (W, H),
        "{name}"
    );
    let channels = map.channels();
    let bytes = if channels == 3 {
        golden.into_rgb8().into_raw()
    } else {
        golden.into_luma8().into_raw()
    };
    let mut worst = (0.0f32, 0usize, 0usize);
    for k in 0..plane {
        for c in 0..channels {
            let diff = (f32::from(bytes[k * channels + c]) / 255.0 - data[c * plane + k]).abs();
            if diff > worst.0 {
                worst = (diff, k, c);
            }
        }
    }
    let (diff, k, c) = worst;
    assert!(
        diff <= TOLERANCE,
        "{name}: pixel ({}, {}) channel {c} differs by {diff}",
        k % W,
        k / W
    );
}

#[test]
fn layout_maps_match_the_golden_files() {
    for (room_name, room) in rooms() {
        for (view, t) in views() {
            let seen = room.moved(t).unwrap();
            let mut boundary = FeatureMap::zeros(3, H, W).unwrap();
            let mut corners = FeatureMap::zeros(1, H, W).unwrap();
            draw_boundaries(&seen, boundary.view_mut(), Sigma::default()).unwrap();
            draw_corners(&seen, corners.view_mut(), Sigma::default()).unwrap();
            check(&format!("{room_name}_{view}_boundary"), &boundary);
            check(&format!("{room_name}_{view}_corner"), &corners);
        }
    }
}

#[test]
fn golden_files_differ_between_views() {
    // The comparison can fail: the two views of one room are far apart.
    let (_, room) = &rooms()[1];
    let mut a = FeatureMap::zeros(3, H, W).unwrap();
    let mut b = FeatureMap::zeros(3, H, W).unwrap();
    draw_boundaries(room, a.view_mut(), Sigma::default()).unwrap();
    draw_boundaries(
        &room.moved(views()[1].1).unwrap(),
        b.view_mut(),
        Sigma::default(),
    )
    .unwrap();
    let worst = a
        .as_slice()
        .iter()
        .zip(b.as_slice())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max);
    assert!(worst > 0.5);
}

//! The panorama files the command line reads: WebP as PNG, a 16-bit PNG at its full precision,
//! an EXIF-rotated JPEG turned as it is shown, and a cropped panorama placed in its sphere.

use pnvs_tests::fixture;
use pnvs_tools::image_io;

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("pnvs-image-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn a_lossless_webp_reads_as_its_png() {
    let png = fixture("bedroom.png");
    let rgb = image::open(&png).unwrap().into_rgb8();
    let webp = scratch("bedroom.webp");
    let mut bytes = Vec::new();
    image::codecs::webp::WebPEncoder::new_lossless(&mut bytes)
        .encode(
            rgb.as_raw(),
            rgb.width(),
            rgb.height(),
            image::ExtendedColorType::Rgb8,
        )
        .unwrap();
    std::fs::write(&webp, bytes).unwrap();
    let (a, b) = (
        image_io::read_panorama(&png).unwrap(),
        image_io::read_panorama(&webp).unwrap(),
    );
    assert_eq!(a.as_slice(), b.as_slice());
}

#[test]
fn a_16_bit_png_keeps_its_precision() {
    // A grey of 1000/65535 everywhere: eight bits would make it 4/255 (3 % off).
    let path = scratch("grey16.png");
    image::ImageBuffer::<image::Rgb<u16>, Vec<u16>>::from_pixel(
        64,
        32,
        image::Rgb([1000, 1000, 1000]),
    )
    .save(&path)
    .unwrap();
    let map = image_io::read_panorama(&path).unwrap();
    let want = 1000.0 / 65535.0;
    assert!(
        map.as_slice().iter().all(|x| (x - want).abs() < 1e-6),
        "{}",
        map.as_slice()[0]
    );
}

#[test]
fn an_exif_rotated_jpeg_is_turned_as_it_is_shown() {
    // A 32 × 64 JPEG stored on its side (columns top to bottom), EXIF orientation 6: shown
    // turned 90° clockwise, it is the 64 × 32 panorama.
    let stored = image::RgbImage::from_fn(32, 64, |x, y| {
        if y < 8 {
            image::Rgb([250, 20, 20])
        } else {
            image::Rgb([20, 20, 20 + x as u8])
        }
    });
    let mut jpeg = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 95)
        .encode_image(&stored)
        .unwrap();
    // APP1 Exif after SOI: big-endian TIFF, one entry, orientation (SHORT) = 6.
    let tiff: [u8; 26] = [
        b'M', b'M', 0, 42, 0, 0, 0, 8, 0, 1, 0x01, 0x12, 0, 3, 0, 0, 0, 1, 0, 6, 0, 0, 0, 0, 0, 0,
    ];
    let len = (2 + 6 + tiff.len()) as u16;
    let mut file = vec![0xFF, 0xD8, 0xFF, 0xE1];
    file.extend(len.to_be_bytes());
    file.extend(b"Exif\0\0");
    file.extend(tiff);
    file.extend(&jpeg[2..]);
    let path = scratch("rotated.jpg");
    std::fs::write(&path, file).unwrap();
    let map = image_io::read_panorama(&path).unwrap();
    assert_eq!((map.width(), map.height()), (64, 32));
    // The stored top rows (red) are the shown right-hand columns after a clockwise turn.
    let red = |i: usize, j: usize| map.as_slice()[j * 64 + i];
    assert!(
        red(60, 16) > 0.8 && red(4, 16) < 0.2,
        "{} {}",
        red(60, 16),
        red(4, 16)
    );
}

#[test]
fn a_cropped_panorama_is_placed_in_its_sphere_and_whole_ones_only_are_taken_elsewhere() {
    let path = fixture("bedroom_cropped_gpano.jpg");
    let e = image_io::read_panorama(&path).unwrap_err();
    assert!(
        format!("{e:#}").contains("covers only part of a 1024×512 sphere"),
        "{e:#}"
    );
    // Placed: the whole sphere, the 342 rows it covers known, the rest filled.
    let placed = image_io::read_placed(&path).unwrap();
    let (map, known) = (placed.image, placed.known.unwrap());
    assert_eq!((map.width(), map.height()), (1024, 512));
    assert_eq!(known.iter().filter(|k| **k).count(), 1024 * 342);
    assert!(known[85 * 1024] && !known[84 * 1024] && known[426 * 1024 + 5] && !known[427 * 1024]);
    assert!(
        map.as_slice()
            .iter()
            .all(|x| x.is_finite() && (0.0..=1.0).contains(x))
    );
    let (map, metadata) =
        image_io::read_panorama_with_metadata(&fixture("bedroom_tilted_gpano.jpg")).unwrap();
    assert_eq!((map.width(), map.height()), (1024, 512));
    let g = metadata.gpano.unwrap();
    assert_eq!((g.pitch, g.roll), (Some(-30.1), Some(0.0)));
}

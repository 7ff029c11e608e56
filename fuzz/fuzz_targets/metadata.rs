//! Image metadata over arbitrary bytes (as a JPEG, PNG or WebP container, or raw XMP and TIFF):
//! a typed error or fields within their documented ranges, and a cropped area that, when the
//! fields give one, lies inside a 2:1 full panorama and has the image's size.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pnvs_formats::metadata::{self, GPano, MAX_XMP_BYTES};

fn check(g: &GPano, data: &[u8]) {
    assert!(g.pitch.is_none_or(|p| (-90.0..=90.0).contains(&p)));
    assert!(g.roll.is_none_or(|r| (-180.0..=180.0).contains(&r)));
    assert!(g.heading.is_none_or(|h| (0.0..=360.0).contains(&h)));
    // Sizes from the data itself, so that some agree with the fields and some lie.
    let size = |k: usize| {
        data.get(k..k + 2)
            .map_or(1, |b| u32::from(u16::from_le_bytes([b[0], b[1]])))
    };
    for (w, h) in [(size(0), size(2)), g.size.unwrap_or((1, 1))] {
        if let Ok(Some(area)) = g.cropped_area(w, h) {
            assert_eq!((area.width, area.height), (w, h));
            assert_eq!(u64::from(area.full_width), 2 * u64::from(area.full_height));
            assert!(u64::from(area.left) + u64::from(w) <= u64::from(area.full_width));
            assert!(u64::from(area.top) + u64::from(h) <= u64::from(area.full_height));
        }
    }
}

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = metadata::read(data) {
        if let Some(g) = m.gpano {
            check(&g, data);
        }
        assert!(m.orientation.is_none_or(|o| (1..=8).contains(&o)));
    }
    if data.len() <= MAX_XMP_BYTES {
        if let Ok(Some(g)) = metadata::parse_gpano(data) {
            check(&g, data);
        }
    }
    if let Ok(Some(o)) = metadata::exif_orientation(data) {
        assert!((1..=8).contains(&o));
    }
});

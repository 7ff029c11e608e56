//! HorizonNet JSON parser on arbitrary text: an error, or finite points inside the image.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pnvs_core::{Equirect, Limits, MAX_CORNERS};
use pnvs_formats::layout::parse_json;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let grid = Equirect::new(1024, 512).unwrap();
    match parse_json(text, grid, &Limits::DEFAULT) {
        Ok(layout) => {
            assert!(layout.points.len() <= 2 * MAX_CORNERS);
            for p in &layout.points {
                assert!(
                    (0.0..=1024.0).contains(&p.x) && (0.0..=512.0).contains(&p.y),
                    "{p}"
                );
            }
            if let Some(r) = layout.ceiling_ratio {
                assert!(r.is_finite() && r > 0.0);
            }
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});

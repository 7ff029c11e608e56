//! layout.txt parser on arbitrary text: an error naming the line, or points that survive a write
//! and re-read.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pnvs_core::MAX_CORNERS;
use pnvs_fuzz::layout_file::{format_txt, parse_txt};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match parse_txt(text) {
        Ok(layout) => {
            assert!(layout.points.len() <= 2 * MAX_CORNERS);
            assert!(layout.points.iter().all(|p| p.is_finite()));
            let again = parse_txt(&format_txt(&layout.points)).expect("written layouts read back");
            assert_eq!(again.points.len(), layout.points.len());
            for (a, b) in again.points.iter().zip(&layout.points) {
                assert!(
                    (*a - *b).abs().max_element() <= 1e-4 + 1e-12 * b.abs().max_element(),
                    "{a} vs {b}"
                );
            }
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});

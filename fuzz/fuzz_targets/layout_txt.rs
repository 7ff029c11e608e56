//! layout.txt parser on arbitrary text: an error that names a line which really is malformed (or
//! the corner limit, when there really are too many points), or points that survive a write and
//! re-read.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pnvs_core::{LimitExceeded, Limits, MAX_CORNERS};
use pnvs_formats::FormatError;
use pnvs_formats::layout::{format_txt, parse_txt};

/// Whether a line is two finite numbers or blank, decided without the parser.
fn line_ok(line: &str) -> bool {
    let fields: Vec<&str> = line.split_whitespace().collect();
    fields.is_empty()
        || (fields.len() == 2
            && fields
                .iter()
                .all(|f| f.parse::<f64>().is_ok_and(f64::is_finite)))
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match parse_txt(text, &Limits::DEFAULT) {
        Ok(layout) => {
            assert!(layout.points.len() <= 2 * MAX_CORNERS);
            assert!(layout.points.iter().all(|p| p.is_finite()));
            let again = parse_txt(&format_txt(&layout.points), &Limits::DEFAULT)
                .expect("written layouts read back");
            assert_eq!(again.points.len(), layout.points.len());
            for (a, b) in again.points.iter().zip(&layout.points) {
                assert!(
                    (*a - *b).abs().max_element() <= 1e-4 + 1e-12 * b.abs().max_element(),
                    "{a} vs {b}"
                );
            }
        }
        Err(FormatError::Line { line, .. }) => {
            let lines: Vec<&str> = text.lines().collect();
            assert!(
                !line_ok(lines[line - 1]),
                "line {line} is fine: {:?}",
                lines[line - 1]
            );
            assert!(
                lines[..line - 1].iter().all(|l| line_ok(l)),
                "an earlier line is bad"
            );
        }
        Err(FormatError::Limit(LimitExceeded::Corners { corners, max })) => {
            assert_eq!(max, MAX_CORNERS);
            assert_eq!(corners, MAX_CORNERS + 1);
            let points = text.lines().filter(|l| !l.trim().is_empty()).count();
            assert!(points > 2 * MAX_CORNERS, "{points} points");
        }
        Err(e) => panic!("layout.txt text gave {e}"),
    }
});

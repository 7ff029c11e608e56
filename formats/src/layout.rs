//! Layout files: Structured3D/HorizonNet `layout.txt` and HorizonNet's JSON.
//!
//! `layout.txt`: one corner point per line, `x y` in pixels, even lines ceiling and odd lines floor,
//! corners in polygon order. Coordinates are taken as continuous image coordinates `(u, v) = (x, y)`
//! (Structured3D's projection has no half-pixel offset; HorizonNet's own reader adds 0.5 px, a
//! difference this reader does not hide but documents).
//!
//! HorizonNet JSON: `{"z0": …, "z1": …, "uv": [[u, v], …]}` with `uv` normalized to `[0, 1]`
//! (`u = uv₀·W`, `v = uv₁·H`), the same point order, and `z0`, `z1` the ceiling and floor heights
//! relative to the camera in arbitrary units (`z0 / −z1` is ceiling-to-camera over camera-to-floor).
//!
//! Files are read with [`Limits`]: at most `text_bytes` bytes and `2·corners` points.

use pnvs_core::{DVec2, Equirect, Limits};

use crate::{FileKind, FormatError, LineFault, line_error, number, text};

/// A layout as read from a file.
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutFile {
    /// Corner points in continuous image coordinates of the grid it was read for, file order.
    pub points: Vec<DVec2>,
    /// `z0 / −z1` from a HorizonNet JSON: ceiling-to-camera over camera-to-floor height.
    pub ceiling_ratio: Option<f64>,
}

fn check_points(points: usize, limits: &Limits) -> Result<(), FormatError> {
    // A corner is two points; an odd count is the room's fault, found when the room is built.
    Ok(limits.check_corners(points.div_ceil(2))?)
}

/// Parses `layout.txt` text: blank lines are ignored, every other line is `x y`.
///
/// # Errors
/// [`FormatError::Line`] with the line number for a line that is not two finite numbers,
/// [`FormatError::Limit`] past `2·limits.corners` points.
///
/// # Examples
/// ```
/// use pnvs_core::Limits;
/// let layout = pnvs_formats::layout::parse_txt("10 100\n10 400\n", &Limits::DEFAULT).unwrap();
/// assert_eq!(layout.points.len(), 2);
/// assert_eq!(layout.points[1], pnvs_core::DVec2::new(10.0, 400.0));
/// assert!(pnvs_formats::layout::parse_txt("10 nan\n", &Limits::DEFAULT).is_err());
/// ```
pub fn parse_txt(text: &str, limits: &Limits) -> Result<LayoutFile, FormatError> {
    let mut points = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let bad = line_error(FileKind::LayoutTxt, index + 1);
        let fields: Vec<&str> = line.split_whitespace().take(3).collect();
        let [x, y] = fields.as_slice() else {
            if fields.is_empty() {
                continue;
            }
            return Err(bad(LineFault::FieldCount {
                expected: 2,
                found: line.split_whitespace().count(),
            }));
        };
        check_points(points.len() + 1, limits)?;
        points.push(DVec2::new(number(x).map_err(bad)?, number(y).map_err(bad)?));
    }
    Ok(LayoutFile {
        points,
        ceiling_ratio: None,
    })
}

#[derive(serde::Deserialize)]
struct HorizonNetJson {
    z0: Option<f64>,
    z1: Option<f64>,
    uv: Vec<[f64; 2]>,
}

/// Parses HorizonNet JSON for a `grid` (normalized `uv` are scaled to its pixels).
///
/// # Errors
/// [`FormatError::Json`] for malformed JSON or a missing `uv`, [`FormatError::UvOutOfRange`],
/// [`FormatError::BadHeights`], [`FormatError::Limit`] past `2·limits.corners` points.
///
/// # Examples
/// ```
/// let grid = pnvs_core::Equirect::new(1024, 512).unwrap();
/// let json = r#"{"z0": 50, "z1": -100, "uv": [[0.25, 0.25], [0.25, 0.75]]}"#;
/// let layout = pnvs_formats::layout::parse_json(json, grid, &pnvs_core::Limits::DEFAULT).unwrap();
/// assert_eq!(layout.points[0], pnvs_core::DVec2::new(256.0, 128.0));
/// assert_eq!(layout.ceiling_ratio, Some(0.5));
/// ```
pub fn parse_json(text: &str, grid: Equirect, limits: &Limits) -> Result<LayoutFile, FormatError> {
    let json: HorizonNetJson = serde_json::from_str(text).map_err(FormatError::Json)?;
    check_points(json.uv.len(), limits)?;
    let (w, h) = (f64::from(grid.width()), f64::from(grid.height()));
    let mut points = Vec::with_capacity(json.uv.len());
    for (k, [u, v]) in json.uv.iter().copied().enumerate() {
        if !(u.is_finite() && v.is_finite() && (0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v))
        {
            return Err(FormatError::UvOutOfRange { index: k });
        }
        points.push(DVec2::new(u * w, v * h));
    }
    let ceiling_ratio = match (json.z0, json.z1) {
        (Some(z0), Some(z1))
            if z0.is_finite()
                && z1.is_finite()
                && z0 > 0.0
                && z1 < 0.0
                && (z0 / -z1).is_normal() =>
        {
            Some(z0 / -z1)
        }
        (None, None) => None,
        _ => return Err(FormatError::BadHeights),
    };
    Ok(LayoutFile {
        points,
        ceiling_ratio,
    })
}

/// Parses a layout file's bytes: JSON when it starts with `{` (after whitespace), `layout.txt`
/// otherwise.
///
/// # Errors
/// [`FormatError::Limit`] for more than `limits.text_bytes` bytes (before anything else),
/// [`FormatError::NotText`], then the parser's errors.
///
/// # Examples
/// ```
/// use pnvs_core::{Equirect, Limits};
/// let grid = Equirect::new(1024, 512).unwrap();
/// let txt = pnvs_formats::layout::parse(b"1 2\n1 3\n", grid, &Limits::DEFAULT).unwrap();
/// let json = pnvs_formats::layout::parse(b" {\"uv\": [[0.5, 0.5]]}", grid, &Limits::DEFAULT).unwrap();
/// assert_eq!((txt.points.len(), json.points.len()), (2, 1));
/// assert!(pnvs_formats::layout::parse(&[0xff, 0xfe], grid, &Limits::DEFAULT).is_err());
/// ```
pub fn parse(bytes: &[u8], grid: Equirect, limits: &Limits) -> Result<LayoutFile, FormatError> {
    let text = text(bytes, FileKind::LayoutTxt, limits)?;
    if text.trim_start().starts_with('{') {
        parse_json(text, grid, limits)
    } else {
        parse_txt(text, limits)
    }
}

/// Formats points as `layout.txt` (`x y` per line, rounded to 1e-4 px).
///
/// # Examples
/// ```
/// let text = pnvs_formats::layout::format_txt(&[pnvs_core::DVec2::new(1.5, 2.0)]);
/// assert_eq!(text, "1.5000 2.0000\n");
/// ```
#[must_use]
pub fn format_txt(points: &[DVec2]) -> String {
    points
        .iter()
        .map(|p| format!("{:.4} {:.4}\n", p.x, p.y))
        .collect()
}

/// Formats points as HorizonNet JSON: `uv` normalized by the grid, `z0 = 50` and
/// `z1 = −50 / ceiling_ratio` (`ceiling_ratio` = ceiling-to-camera over camera-to-floor height).
///
/// # Examples
/// ```
/// use pnvs_formats::layout::{format_json, parse_json};
/// let grid = pnvs_core::Equirect::new(1024, 512).unwrap();
/// let json = format_json(&[pnvs_core::DVec2::new(256.0, 128.0)], grid, 0.5);
/// let back = parse_json(&json, grid, &pnvs_core::Limits::DEFAULT).unwrap();
/// assert_eq!(back.points[0], pnvs_core::DVec2::new(256.0, 128.0));
/// assert!((back.ceiling_ratio.unwrap() - 0.5).abs() < 1e-9);
/// ```
#[must_use]
pub fn format_json(points: &[DVec2], grid: Equirect, ceiling_ratio: f64) -> String {
    let (w, h) = (f64::from(grid.width()), f64::from(grid.height()));
    let uv: Vec<String> = points
        .iter()
        .map(|p| format!("[{}, {}]", p.x / w, p.y / h))
        .collect();
    format!(
        "{{\"z0\": 50.0, \"z1\": {}, \"uv\": [{}]}}\n",
        -50.0 / ceiling_ratio,
        uv.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use pnvs_core::{LimitExceeded, MAX_CORNERS};

    const L: Limits = Limits::DEFAULT;

    fn line_fault(text: &str) -> (usize, LineFault) {
        match parse_txt(text, &L) {
            Err(FormatError::Line { line, fault, .. }) => (line, fault),
            other => panic!("{text:?}: {other:?}"),
        }
    }

    #[test]
    fn txt_errors_name_the_line() {
        let count = |expected, found| LineFault::FieldCount { expected, found };
        assert_eq!(line_fault("1 2\n\n3\n"), (3, count(2, 1)));
        assert_eq!(line_fault("1 2 3\n"), (1, count(2, 3)));
        assert_eq!(line_fault("1 inf\n"), (1, LineFault::NotFinite));
        let many = "1 2\n".repeat(2 * MAX_CORNERS + 1);
        assert!(matches!(
            parse_txt(&many, &L),
            Err(FormatError::Limit(LimitExceeded::Corners {
                corners: 65,
                max: 64
            }))
        ));
        let few = Limits { corners: 4, ..L };
        assert!(parse_txt(&"1 2\n".repeat(8), &few).is_ok());
        assert!(parse_txt(&"1 2\n".repeat(9), &few).is_err());
    }

    #[test]
    fn json_errors_are_reported() {
        let g = Equirect::new(8, 4).unwrap();
        let json = |t| parse_json(t, g, &L);
        for bad in ["", "{", r#"{"uv": 3}"#] {
            assert!(matches!(json(bad), Err(FormatError::Json(_))), "{bad}");
        }
        assert!(matches!(
            json(r#"{"uv": [[0.5, 0.5], [0.5, 1.5]]}"#),
            Err(FormatError::UvOutOfRange { index: 1 })
        ));
        for bad in [
            r#"{"z0": 1, "uv": []}"#,
            r#"{"z0": -1, "z1": -1, "uv": []}"#,
            // Found by fuzzing: a ratio that overflows or underflows.
            r#"{"z0": 1e308, "z1": -1e-308, "uv": []}"#,
            r#"{"z0": 1e-308, "z1": -1e308, "uv": []}"#,
        ] {
            assert!(matches!(json(bad), Err(FormatError::BadHeights)), "{bad}");
        }
        assert!(json(r#"{"uv": [[0.5, 0.5]]}"#).is_ok());
    }

    #[test]
    fn files_meet_the_limits_first() {
        let g = Equirect::new(8, 4).unwrap();
        let small = Limits { text_bytes: 4, ..L };
        assert!(matches!(
            parse(b"1 2\n3 4\n", g, &small),
            Err(FormatError::Limit(LimitExceeded::FileBytes {
                bytes: 8,
                max: 4
            }))
        ));
        assert!(matches!(
            parse(b"\xff 2\n", g, &L),
            Err(FormatError::NotText(FileKind::LayoutTxt))
        ));
    }

    #[test]
    fn format_then_parse_round_trips() {
        let points = vec![DVec2::new(12.25, 100.5), DVec2::new(12.25, 400.125)];
        assert_eq!(parse_txt(&format_txt(&points), &L).unwrap().points, points);
    }
}

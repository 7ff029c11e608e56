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
//! Files are read with limits: at most [`MAX_FILE_BYTES`] bytes and `2·MAX_CORNERS` points.

use std::fmt;
use std::path::Path;

use pnvs_core::{DVec2, Equirect, MAX_CORNERS};

/// Largest layout file read, bytes.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// A layout as read from a file.
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutFile {
    /// Corner points in continuous image coordinates of the grid it was read for, file order.
    pub points: Vec<DVec2>,
    /// `z0 / −z1` from a HorizonNet JSON: ceiling-to-camera over camera-to-floor height.
    pub ceiling_ratio: Option<f64>,
}

/// Why a layout file could not be read.
#[derive(Debug)]
#[non_exhaustive]
pub enum LayoutFileError {
    /// The file could not be opened or read.
    Io(std::io::Error),
    /// The file is larger than [`MAX_FILE_BYTES`].
    TooLarge {
        /// Its size in bytes.
        bytes: u64,
    },
    /// The file is not UTF-8 text.
    NotText,
    /// A `layout.txt` line is not two finite numbers.
    BadLine {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// The JSON is malformed or lacks a field.
    Json(serde_json::Error),
    /// A `uv` pair is not finite or not within `[0, 1]`.
    UvOutOfRange {
        /// Index of the pair.
        index: usize,
    },
    /// `z0`, `z1` are not both present with `z0 > 0 > z1` and a finite, non-zero ratio.
    BadHeights,
    /// More points than a room may have.
    TooManyPoints {
        /// Points found.
        points: usize,
    },
}

impl fmt::Display for LayoutFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(e) => write!(f, "cannot read the layout file: {e}"),
            Self::TooLarge { bytes } => write!(
                f,
                "layout file is {bytes} bytes, more than the {MAX_FILE_BYTES} allowed"
            ),
            Self::NotText => write!(f, "layout file is not UTF-8 text"),
            Self::BadLine { line, reason } => write!(f, "layout.txt line {line}: {reason}"),
            Self::Json(e) => write!(f, "layout JSON: {e}"),
            Self::UvOutOfRange { index } => {
                write!(f, "layout JSON: uv[{index}] is not within [0, 1]")
            }
            Self::BadHeights => write!(
                f,
                "layout JSON: need z0 > 0 > z1 with a finite, non-zero ratio z0/−z1"
            ),
            Self::TooManyPoints { points } => {
                write!(
                    f,
                    "layout has {points} points, more than the {} a room may have",
                    2 * MAX_CORNERS
                )
            }
        }
    }
}

impl std::error::Error for LayoutFileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io(e) => Some(e),
            Self::Json(e) => Some(e),
            _ => None,
        }
    }
}

/// Parses `layout.txt` text: blank lines are ignored, every other line is `x y`.
///
/// # Errors
/// [`LayoutFileError::BadLine`] with the line number for a line that is not two finite numbers,
/// [`LayoutFileError::TooManyPoints`] past `2·MAX_CORNERS` points.
///
/// # Examples
/// ```
/// let layout = pnvs_cli::layout_file::parse_txt("10 100\n10 400\n").unwrap();
/// assert_eq!(layout.points.len(), 2);
/// assert_eq!(layout.points[1], pnvs_core::DVec2::new(10.0, 400.0));
/// assert!(pnvs_cli::layout_file::parse_txt("10 nan\n").is_err());
/// ```
pub fn parse_txt(text: &str) -> Result<LayoutFile, LayoutFileError> {
    let mut points = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let line_no = index + 1;
        let mut fields = line.split_whitespace();
        let Some(x) = fields.next() else { continue };
        let bad = |reason| LayoutFileError::BadLine {
            line: line_no,
            reason,
        };
        let y = fields.next().ok_or(bad("expected two numbers `x y`"))?;
        if fields.next().is_some() {
            return Err(bad("more than two numbers"));
        }
        let parse = |s: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or(bad("not a finite number"))
        };
        if points.len() == 2 * MAX_CORNERS {
            return Err(LayoutFileError::TooManyPoints {
                points: points.len() + 1,
            });
        }
        points.push(DVec2::new(parse(x)?, parse(y)?));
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
/// [`LayoutFileError::Json`] for malformed JSON or a missing `uv`,
/// [`LayoutFileError::UvOutOfRange`], [`LayoutFileError::BadHeights`],
/// [`LayoutFileError::TooManyPoints`].
///
/// # Examples
/// ```
/// let grid = pnvs_core::Equirect::new(1024, 512).unwrap();
/// let json = r#"{"z0": 50, "z1": -100, "uv": [[0.25, 0.25], [0.25, 0.75]]}"#;
/// let layout = pnvs_cli::layout_file::parse_json(json, grid).unwrap();
/// assert_eq!(layout.points[0], pnvs_core::DVec2::new(256.0, 128.0));
/// assert_eq!(layout.ceiling_ratio, Some(0.5));
/// ```
pub fn parse_json(text: &str, grid: Equirect) -> Result<LayoutFile, LayoutFileError> {
    let json: HorizonNetJson = serde_json::from_str(text).map_err(LayoutFileError::Json)?;
    if json.uv.len() > 2 * MAX_CORNERS {
        return Err(LayoutFileError::TooManyPoints {
            points: json.uv.len(),
        });
    }
    let (w, h) = (f64::from(grid.width()), f64::from(grid.height()));
    let mut points = Vec::with_capacity(json.uv.len());
    for (k, [u, v]) in json.uv.iter().copied().enumerate() {
        if !(u.is_finite() && v.is_finite() && (0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v))
        {
            return Err(LayoutFileError::UvOutOfRange { index: k });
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
        _ => return Err(LayoutFileError::BadHeights),
    };
    Ok(LayoutFile {
        points,
        ceiling_ratio,
    })
}

/// Reads a layout file: JSON when it starts with `{` (after whitespace), `layout.txt` otherwise.
///
/// # Errors
/// [`LayoutFileError::Io`], [`LayoutFileError::TooLarge`] (checked before reading),
/// [`LayoutFileError::NotText`], then the parser's errors.
pub fn read(path: &Path, grid: Equirect) -> Result<LayoutFile, LayoutFileError> {
    let bytes = std::fs::metadata(path).map_err(LayoutFileError::Io)?.len();
    if bytes > MAX_FILE_BYTES {
        return Err(LayoutFileError::TooLarge { bytes });
    }
    let data = std::fs::read(path).map_err(LayoutFileError::Io)?;
    if data.len() as u64 > MAX_FILE_BYTES {
        return Err(LayoutFileError::TooLarge {
            bytes: data.len() as u64,
        });
    }
    let text = std::str::from_utf8(&data).map_err(|_| LayoutFileError::NotText)?;
    if text.trim_start().starts_with('{') {
        parse_json(text, grid)
    } else {
        parse_txt(text)
    }
}

/// Formats points as `layout.txt` (`x y` per line, rounded to 1e-4 px).
///
/// # Examples
/// ```
/// let text = pnvs_cli::layout_file::format_txt(&[pnvs_core::DVec2::new(1.5, 2.0)]);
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
/// let grid = pnvs_core::Equirect::new(1024, 512).unwrap();
/// let json = pnvs_cli::layout_file::format_json(&[pnvs_core::DVec2::new(256.0, 128.0)], grid, 0.5);
/// let back = pnvs_cli::layout_file::parse_json(&json, grid).unwrap();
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

    #[test]
    fn txt_errors_name_the_line() {
        let e = parse_txt("1 2\n\n3\n").unwrap_err();
        assert!(matches!(e, LayoutFileError::BadLine { line: 3, .. }), "{e}");
        assert!(matches!(
            parse_txt("1 2 3\n"),
            Err(LayoutFileError::BadLine { line: 1, .. })
        ));
        assert!(matches!(
            parse_txt("1 inf\n"),
            Err(LayoutFileError::BadLine { line: 1, .. })
        ));
        let many = "1 2\n".repeat(2 * MAX_CORNERS + 1);
        assert!(matches!(
            parse_txt(&many),
            Err(LayoutFileError::TooManyPoints { .. })
        ));
    }

    #[test]
    fn json_errors_are_reported() {
        let g = Equirect::new(8, 4).unwrap();
        for bad in [
            "",
            "{",
            r#"{"uv": 3}"#,
            r#"{"uv": [[0.5, 1.5]]}"#,
            r#"{"z0": 1, "uv": []}"#,
            r#"{"z0": -1, "z1": -1, "uv": []}"#,
        ] {
            assert!(parse_json(bad, g).is_err(), "{bad}");
        }
        assert!(parse_json(r#"{"uv": [[0.5, 0.5]]}"#, g).is_ok());
        // Found by fuzzing: a ratio that overflows or underflows.
        assert!(parse_json(r#"{"z0": 1e308, "z1": -1e-308, "uv": []}"#, g).is_err());
        assert!(parse_json(r#"{"z0": 1e-308, "z1": -1e308, "uv": []}"#, g).is_err());
    }

    #[test]
    fn format_then_parse_round_trips() {
        let points = vec![DVec2::new(12.25, 100.5), DVec2::new(12.25, 400.125)];
        assert_eq!(parse_txt(&format_txt(&points)).unwrap().points, points);
    }
}

//! Camera path files: the keyframes of a walk through a panorama's room, for
//! `pnvs render-path` (and what the page's fly-through records).
//!
//! ```text
//! # one keyframe per line: x y z [yaw [pitch]]
//! # metres in the source camera frame (X right, Y forward, Z up); degrees, yaw 0 looks
//! # along +Y and 90 along +X, pitch up positive, both 0 when left out
//! 0 0 0
//! 0 1 0 0 -10
//! closed
//! ```
//!
//! `#` starts a comment, blank lines are ignored, and a line `closed` (anywhere) joins the last
//! keyframe back to the first. A path has at least two keyframes; the file's size meets
//! [`Limits::text_bytes`](pnvs_core::Limits) before it is read, which bounds their number.

use pnvs_core::{DVec3, Limits};

use crate::{FileKind, FormatError, LineFault, line_error, number, text};

/// One keyframe: where the camera is and where it looks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Keyframe {
    /// Position, metres, source camera frame.
    pub position: DVec3,
    /// Heading, degrees: 0 looks along +Y, 90 along +X.
    pub yaw: f64,
    /// Elevation, degrees in `[−90, 90]`, up positive.
    pub pitch: f64,
}

/// A parsed path file.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraPath {
    /// The keyframes, at least two.
    pub keyframes: Vec<Keyframe>,
    /// Whether the path returns from the last keyframe to the first.
    pub closed: bool,
}

/// Parses a path file.
///
/// # Errors
/// [`FormatError::Limit`] / [`FormatError::NotText`]; [`FormatError::Line`] naming the line for
/// a line with fewer than 3 or more than 5 fields, a field that is not a finite number, or a
/// pitch outside `[−90, 90]`; [`FormatError::PathKeyframes`] for fewer than two keyframes.
///
/// # Examples
/// ```
/// use pnvs_formats::{FileKind, FormatError, LineFault, path};
/// let limits = pnvs_core::Limits::DEFAULT;
/// let p = path::parse(b"# there and back\n0 0 0\n0 1 0 90 -10\nclosed\n", &limits).unwrap();
/// assert_eq!(p.keyframes.len(), 2);
/// assert!(p.closed && p.keyframes[1].yaw == 90.0 && p.keyframes[1].pitch == -10.0);
/// let e = path::parse(b"0 0 0\n0 1\n", &limits).unwrap_err();
/// assert!(matches!(e, FormatError::Line { file: FileKind::CameraPath, line: 2,
///     fault: LineFault::FieldCount { expected: 3, found: 2 } }));
/// assert!(matches!(path::parse(b"0 0 0\n1 0 0 0 95\n", &limits),
///     Err(FormatError::Line { line: 2, fault: LineFault::OutOfRange, .. })));
/// assert!(matches!(path::parse(b"0 0 0\n", &limits), Err(FormatError::PathKeyframes { found: 1 })));
/// ```
pub fn parse(bytes: &[u8], limits: &Limits) -> Result<CameraPath, FormatError> {
    let text = text(bytes, FileKind::CameraPath, limits)?;
    let mut keyframes = Vec::new();
    let mut closed = false;
    for (n, line) in text.lines().enumerate() {
        let bad = line_error(FileKind::CameraPath, n + 1);
        let content = line.split('#').next().unwrap_or("");
        let fields: Vec<&str> = content.split_whitespace().collect();
        match fields.as_slice() {
            [] => continue,
            ["closed"] => closed = true,
            [x, y, z, rest @ ..] if rest.len() <= 2 => {
                let v = |s: &str| number(s).map_err(bad);
                let yaw = rest.first().map_or(Ok(0.0), |s| v(s))?;
                let pitch = rest.get(1).map_or(Ok(0.0), |s| v(s))?;
                if !(-90.0..=90.0).contains(&pitch) {
                    return Err(bad(LineFault::OutOfRange));
                }
                keyframes.push(Keyframe {
                    position: DVec3::new(v(x)?, v(y)?, v(z)?),
                    yaw,
                    pitch,
                });
            }
            _ => {
                return Err(bad(LineFault::FieldCount {
                    expected: if fields.len() < 3 { 3 } else { 5 },
                    found: fields.len(),
                }));
            }
        }
    }
    if keyframes.len() < 2 {
        return Err(FormatError::PathKeyframes {
            found: keyframes.len(),
        });
    }
    Ok(CameraPath { keyframes, closed })
}

/// Writes a path file that [`parse`] reads back.
///
/// # Examples
/// ```
/// use pnvs_formats::path::{CameraPath, Keyframe, format, parse};
/// let p = CameraPath { closed: true, keyframes: vec![
///     Keyframe { position: pnvs_core::DVec3::ZERO, yaw: 0.0, pitch: 0.0 },
///     Keyframe { position: pnvs_core::DVec3::new(0.25, 1.0, -0.5), yaw: 45.0, pitch: -5.0 },
/// ] };
/// assert_eq!(parse(format(&p).as_bytes(), &pnvs_core::Limits::DEFAULT).unwrap(), p);
/// ```
#[must_use]
pub fn format(path: &CameraPath) -> String {
    let mut out = String::from("# x y z yaw pitch: metres (X right, Y forward, Z up), degrees\n");
    for k in &path.keyframes {
        let p = k.position;
        out.push_str(&format!("{} {} {} {} {}\n", p.x, p.y, p.z, k.yaw, k.pitch));
    }
    if path.closed {
        out.push_str("closed\n");
    }
    out
}

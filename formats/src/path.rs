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
//!
//! [`sample`] turns the keyframes into the poses of a video's frames, for `pnvs render-path` and
//! the page's fly-through alike: Catmull–Rom through the keyframes' positions and angles (the yaw
//! unwrapped, so the camera turns the short way), each leg as long in time as it is in space at
//! the walking speed, a leg that only turns one second.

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

/// Writes a path file that [`parse`] reads back, exactly.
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

/// `path` with its positions rounded to 0.1 mm and its angles to 0.001°, for a file a person
/// reads ([`format()`] writes every digit). A value too large for the rounding to change keeps
/// its own.
///
/// # Examples
/// ```
/// use pnvs_formats::path::{CameraPath, Keyframe, format, rounded};
/// let p = CameraPath { closed: false, keyframes: vec![
///     Keyframe { position: pnvs_core::DVec3::new(0.1 + 0.2, 1.0, -1e-9), yaw: 90.00004, pitch: -5.72958 },
///     Keyframe { position: pnvs_core::DVec3::ZERO, yaw: 0.0, pitch: 0.0 },
/// ] };
/// assert!(format(&rounded(&p)).contains("\n0.3 1 0 90 -5.73\n"));
/// ```
#[must_use]
pub fn rounded(path: &CameraPath) -> CameraPath {
    // Beyond 2^52 units of the rounding a float has no fraction left to round; `+ 0.0` turns
    // a rounded −0 into 0.
    let round = |v: f64, scale: f64| {
        if (v * scale).abs() < 4.5e15 {
            (v * scale).round() / scale + 0.0
        } else {
            v
        }
    };
    CameraPath {
        closed: path.closed,
        keyframes: path
            .keyframes
            .iter()
            .map(|k| Keyframe {
                position: DVec3::from_array(k.position.to_array().map(|v| round(v, 1e4))),
                yaw: round(k.yaw, 1e3),
                pitch: round(k.pitch, 1e3),
            })
            .collect(),
    }
}

/// The most frames [`sample`] makes: an hour at 60 frames a second.
pub const MAX_FRAMES: usize = 216_000;

/// Where the camera is and where it looks, radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Position, metres, source camera frame.
    pub position: DVec3,
    /// Heading, radians: 0 looks along +Y, π/2 along +X.
    pub yaw: f64,
    /// Elevation, radians, up positive.
    pub pitch: f64,
}

/// The poses of every frame of `path` at `fps` frames per second and `speed` metres per second
/// (module docs), the last keyframe included.
///
/// # Errors
/// [`FormatError::PathFrames`] when `fps` or `speed` is not a positive finite number, or the
/// path would take more than [`MAX_FRAMES`] frames (counted before any is made);
/// [`FormatError::PathKeyframes`] for a path of fewer than two keyframes.
///
/// # Examples
/// ```
/// use pnvs_formats::{FormatError, path};
/// let p = path::parse(b"0 0 0\n0 1 0\n0 0 0\n", &pnvs_core::Limits::DEFAULT).unwrap();
/// let frames = path::sample(&p, 30.0, 0.5).unwrap();
/// // Two 1 m legs at 0.5 m/s: 2 × 60 frames and the last pose.
/// assert_eq!(frames.len(), 121);
/// assert!((frames[60].position.y - 1.0).abs() < 1e-12 && frames[120].position.y == 0.0);
/// let far = path::parse(b"0 0 0\n1e300 0 0\n", &pnvs_core::Limits::DEFAULT).unwrap();
/// assert!(matches!(path::sample(&far, 30.0, 0.5), Err(FormatError::PathFrames { .. })));
/// assert!(matches!(path::sample(&p, 0.0, 0.5), Err(FormatError::PathFrames { frames: 0 })));
/// ```
pub fn sample(path: &CameraPath, fps: f64, speed: f64) -> Result<Vec<Pose>, FormatError> {
    use core::f64::consts::PI;
    if !(fps.is_finite() && fps > 0.0 && speed.is_finite() && speed > 0.0) {
        return Err(FormatError::PathFrames { frames: 0 });
    }
    let n = path.keyframes.len();
    if n < 2 {
        return Err(FormatError::PathKeyframes { found: n });
    }
    let mut points: Vec<[f64; 5]> = path
        .keyframes
        .iter()
        .map(|k| {
            let p = k.position;
            [p.x, p.y, p.z, k.yaw.to_radians(), k.pitch.to_radians()]
        })
        .collect();
    for k in 1..n {
        let d = (points[k][3] - points[k - 1][3] + 3.0 * PI).rem_euclid(2.0 * PI) - PI;
        points[k][3] = points[k - 1][3] + d;
    }
    let at = |k: isize| -> [f64; 5] {
        if path.closed {
            points[k.rem_euclid(n as isize) as usize]
        } else {
            points[k.clamp(0, n as isize - 1) as usize]
        }
    };
    let legs = if path.closed { n } else { n - 1 };
    // Each leg's frame count, all of them counted before any frame is made.
    let counts: Vec<f64> = (0..legs as isize)
        .map(|s| {
            let (p1, p2) = (at(s), at(s + 1));
            let length =
                ((p2[0] - p1[0]).powi(2) + (p2[1] - p1[1]).powi(2) + (p2[2] - p1[2]).powi(2))
                    .sqrt();
            let seconds = if length > 1e-6 { length / speed } else { 1.0 };
            (seconds * fps).round().max(1.0)
        })
        .collect();
    let total = counts.iter().sum::<f64>() + 1.0;
    if total.is_nan() || total > MAX_FRAMES as f64 {
        // `as` saturates; a NaN total counts as the most there is.
        let frames = if total.is_nan() {
            u64::MAX
        } else {
            total as u64
        };
        return Err(FormatError::PathFrames { frames });
    }
    let pose = |v: [f64; 5]| Pose {
        position: DVec3::new(v[0], v[1], v[2]),
        yaw: v[3],
        pitch: v[4],
    };
    let mut frames = Vec::with_capacity(total as usize);
    for (s, &count) in counts.iter().enumerate() {
        let s = s as isize;
        let (p0, p1, p2, p3) = (at(s - 1), at(s), at(s + 1), at(s + 2));
        let count = count as usize;
        for f in 0..count {
            let u = f as f64 / count as f64;
            frames.push(pose(core::array::from_fn(|i| {
                catmull_rom(p0[i], p1[i], p2[i], p3[i], u)
            })));
        }
    }
    frames.push(pose(if path.closed {
        points[0]
    } else {
        points[n - 1]
    }));
    Ok(frames)
}

fn catmull_rom(p0: f64, p1: f64, p2: f64, p3: f64, u: f64) -> f64 {
    let (u2, u3) = (u * u, u * u * u);
    0.5 * (2.0 * p1
        + (p2 - p0) * u
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u2
        + (3.0 * p1 - p0 - 3.0 * p2 + p3) * u3)
}

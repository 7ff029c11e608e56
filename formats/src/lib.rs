//! pnvs-formats: every file format pnvs reads or writes that is not an image codec.
//!
//! - [`layout`]: Structured3D/HorizonNet `layout.txt` and HorizonNet's JSON, read and written;
//! - [`dataset`]: the PNVS dataset's split files (`train.txt`, `val.txt`), camera files, corner
//!   visibility files, and the world-to-camera [`Axes`](dataset::Axes) mapping;
//! - [`model`]: `model.json`, what the exported networks expect;
//! - [`path`]: camera path files, the keyframes of a walk;
//! - [`metadata`]: a panorama's GPano XMP (its cropped area, the camera's pose) and EXIF
//!   orientation, read from JPEG, PNG and WebP files;
//! - [`depth`]: the 16-bit millimetre depth encoding (over `u16` samples; PNG decoding stays with
//!   the image codec of the caller).
//!
//! Parsers take bytes or text, never paths, so the same code reads a file on disk (the command
//! line) and a file a person dropped on the web page. Untrusted sizes meet
//! [`Limits`](pnvs_core::Limits) before anything is allocated from them. Every fault is a
//! [`FormatError`] naming the file kind and, for line-based files, the line.

pub mod dataset;
pub mod depth;
pub mod layout;
pub mod metadata;
pub mod model;
pub mod path;
pub mod radiance;

/// The crate README's example, run as a doctest so it stays true.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

use core::fmt;

use pnvs_core::LimitExceeded;

/// The kind of file a [`FormatError`] is about.
///
/// # Examples
/// ```
/// use pnvs_formats::{FileKind, FormatError, dataset};
/// let e = dataset::parse_camera("1 2").unwrap_err();
/// assert!(matches!(e, FormatError::Line { file: FileKind::Camera, line: 1, .. }));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FileKind {
    /// A `layout.txt`.
    LayoutTxt,
    /// A PNVS camera file.
    Camera,
    /// A PNVS split file.
    Split,
    /// A corner visibility file.
    Visibility,
    /// An axis mapping such as `-y,x,z`.
    Axes,
    /// A camera path file ([`path`]).
    CameraPath,
}

/// What is wrong with one line (or one field list) of a line-based file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum LineFault {
    /// The line has the wrong number of fields.
    FieldCount {
        /// Fields the format wants (at least this many for camera lines).
        expected: usize,
        /// Fields found.
        found: usize,
    },
    /// A field is not a finite number.
    NotFinite,
    /// A field is not a whole number (an index, a 0/1 flag).
    NotAnInteger,
    /// An axis name is not `±x`, `±y` or `±z`, or one repeats.
    BadAxis,
    /// A number is outside the range the field allows (a pitch beyond ±90°).
    OutOfRange,
}

/// Why a file could not be read.
#[derive(Debug)]
#[non_exhaustive]
pub enum FormatError {
    /// The file is over a [`Limits`](pnvs_core::Limits) (size, corners) (limit).
    Limit(LimitExceeded),
    /// The file is not UTF-8 text (bad input).
    NotText(FileKind),
    /// A line is malformed (bad input).
    Line {
        /// Which kind of file.
        file: FileKind,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        fault: LineFault,
    },
    /// The JSON is malformed or lacks a field (bad input).
    Json(serde_json::Error),
    /// A layout JSON `uv` pair is not finite or not within `[0, 1]` (bad input).
    UvOutOfRange {
        /// Index of the pair.
        index: usize,
    },
    /// A layout JSON's `z0`, `z1` are not both present with `z0 > 0 > z1` and a finite, non-zero
    /// ratio (bad input).
    BadHeights,
    /// A `model.json` is malformed, or disagrees with the network files beside it.
    Model(model::ModelFault),
    /// A camera path has fewer than two keyframes (bad input).
    PathKeyframes {
        /// Keyframes found.
        found: usize,
    },
    /// A camera path would take more than [`path::MAX_FRAMES`] frames at the rate and speed
    /// asked, or the rate or speed is not a positive finite number (bad input).
    PathFrames {
        /// Frames it would take (saturated; 0 for a bad rate or speed).
        frames: u64,
    },
    /// An image file's metadata is malformed or contradicts itself (bad input); see
    /// [`metadata::MetadataFault`].
    Metadata(metadata::MetadataFault),
    /// An HDR panorama file cannot be read or written (bad input); see
    /// [`radiance::RadianceFault`].
    Radiance(radiance::RadianceFault),
    /// A buffer's length does not match (the caller's fault).
    Length {
        /// Length required.
        expected: usize,
        /// Length given.
        actual: usize,
    },
}

impl FileKind {
    /// What a line of this kind of file holds, in words.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_formats::FileKind::Split.line_form(), "scene room index");
    /// ```
    #[must_use]
    pub const fn line_form(self) -> &'static str {
        match self {
            Self::LayoutTxt => "x y",
            Self::Camera => "x y z, millimetres",
            Self::Split => "scene room index",
            Self::Visibility => "0 or 1",
            Self::Axes => "±x,±y,±z such as -y,x,z",
            Self::CameraPath => "x y z [yaw [pitch]], metres and degrees, or closed",
        }
    }
}

impl fmt::Display for FileKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::LayoutTxt => "layout.txt",
            Self::Camera => "camera file",
            Self::Split => "split file",
            Self::Visibility => "visibility file",
            Self::Axes => "axes",
            Self::CameraPath => "camera path",
        })
    }
}

impl fmt::Display for LineFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::FieldCount { expected, found } => {
                write!(f, "{found} fields, expected {expected}")
            }
            Self::NotFinite => write!(f, "not a finite number"),
            Self::NotAnInteger => write!(f, "not a whole number"),
            Self::BadAxis => write!(f, "each of x, y, z must appear once, optionally negated"),
            Self::OutOfRange => write!(f, "out of range (a pitch is within ±90°)"),
        }
    }
}

impl fmt::Display for FormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Limit(limit) => write!(f, "{limit}"),
            Self::NotText(file) => write!(f, "{file}: not UTF-8 text"),
            Self::Line { file, line, fault } => write!(
                f,
                "{file} line {line}: {fault} (lines are \"{}\")",
                file.line_form()
            ),
            Self::Json(e) => write!(f, "layout JSON: {e}"),
            Self::UvOutOfRange { index } => {
                write!(f, "layout JSON: uv[{index}] is not within [0, 1]")
            }
            Self::BadHeights => write!(
                f,
                "layout JSON: need z0 > 0 > z1 with a finite, non-zero ratio z0/−z1"
            ),
            Self::Model(fault) => write!(f, "model.json: {fault}"),
            Self::Metadata(fault) => write!(f, "image metadata: {fault}"),
            Self::Radiance(fault) => write!(f, "{fault}"),
            Self::PathKeyframes { found } => {
                write!(
                    f,
                    "camera path: {found} keyframes, a path needs at least two"
                )
            }
            Self::PathFrames { frames: 0 } => write!(
                f,
                "camera path: the frame rate and the speed must be positive, finite numbers"
            ),
            Self::PathFrames { frames } => write!(
                f,
                "camera path: {frames} frames at this speed and frame rate, at most {}",
                path::MAX_FRAMES
            ),
            Self::Length { expected, actual } => {
                write!(f, "buffer of {actual} values, expected {expected}")
            }
        }
    }
}

impl std::error::Error for FormatError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Json(e) => Some(e),
            Self::Limit(e) => Some(e),
            Self::Model(e) => Some(e),
            Self::Metadata(e) => Some(e),
            Self::Radiance(e) => Some(e),
            _ => None,
        }
    }
}

impl From<LimitExceeded> for FormatError {
    fn from(limit: LimitExceeded) -> Self {
        Self::Limit(limit)
    }
}

/// Checks a text file's size against the limits and decodes it as UTF-8.
pub(crate) fn text<'a>(
    bytes: &'a [u8],
    file: FileKind,
    limits: &pnvs_core::Limits,
) -> Result<&'a str, FormatError> {
    limits.check_text(bytes.len() as u64)?;
    core::str::from_utf8(bytes).map_err(|_| FormatError::NotText(file))
}

/// The error for a fault on line `line` (1-based) of a `file`.
pub(crate) fn line_error(file: FileKind, line: usize) -> impl Fn(LineFault) -> FormatError + Copy {
    move |fault| FormatError::Line { file, line, fault }
}

/// A finite number, or the line fault.
pub(crate) fn number(field: &str) -> Result<f64, LineFault> {
    field
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or(LineFault::NotFinite)
}

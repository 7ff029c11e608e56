//! Errors of the core, by fault domain.

use core::fmt;

/// Everything a core function can reject.
///
/// Every variant is the caller's input fault unless its doc says otherwise; none is a bug.
///
/// # Examples
/// ```
/// use pnvs_core::{Equirect, Error};
/// let e = Equirect::new(100, 40).unwrap_err();
/// assert_eq!(e, Error::Grid { width: 100, height: 40 });
/// assert!(e.to_string().contains("2·height"));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A grid size is zero, not `W = 2H`, or larger than [`Equirect::MAX_HEIGHT`](crate::Equirect::MAX_HEIGHT)
    /// (bad input or a limit).
    Grid {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
    },
    /// A buffer's length does not match the shape it is used with (bad input).
    BufferLength {
        /// What the buffer is for.
        what: &'static str,
        /// Length the shape requires.
        expected: usize,
        /// Length that was given.
        actual: usize,
    },
    /// A shape's element count overflows `usize` (limit).
    ShapeOverflow,
    /// Two buffers that must share a shape do not (bad input).
    ShapeMismatch {
        /// What was compared.
        what: &'static str,
    },
    /// A scalar or vector argument is NaN or infinite (bad input).
    NonFinite {
        /// Which argument.
        what: &'static str,
    },
    /// A scalar argument is finite but outside its allowed range (bad input).
    OutOfRange {
        /// Which argument.
        what: &'static str,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A layout corner list or room polygon is invalid (bad input); see [`LayoutFault`].
    Layout(LayoutFault),
    /// A camera position is not strictly inside the room (bad input).
    CameraOutsideRoom,
}

/// Why a corner list or room polygon was rejected.
///
/// # Examples
/// ```
/// use pnvs_core::{CameraHeight, CornerOptions, Equirect, Error, LayoutFault, Room};
/// let grid = Equirect::new(1024, 512).unwrap();
/// let odd = [glam::DVec2::new(1.0, 100.0); 7];
/// let e = Room::from_corners(grid, &odd, CameraHeight::new(1.6).unwrap(), CornerOptions::default());
/// assert_eq!(e.unwrap_err(), Error::Layout(LayoutFault::OddCornerCount { points: 7 }));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum LayoutFault {
    /// The corner list has an odd number of points: corners come in (ceiling, floor) pairs.
    OddCornerCount {
        /// Number of points given.
        points: usize,
    },
    /// Fewer than 3 walls (6 points) or more than [`MAX_CORNERS`](crate::MAX_CORNERS) walls.
    WallCount {
        /// Number of walls given.
        walls: usize,
    },
    /// A corner coordinate is NaN or infinite.
    NonFiniteCorner {
        /// Index of the point in the list.
        index: usize,
    },
    /// A corner lies outside the image (`v` outside `[0, H]`).
    CornerOutsideImage {
        /// Index of the point in the list.
        index: usize,
    },
    /// A ceiling corner is not above the horizon (`v ≥ H/2`).
    CeilingNotAboveHorizon {
        /// Index of the wall corner (pair index).
        corner: usize,
    },
    /// A floor corner is not below the horizon (`v ≤ H/2`).
    FloorNotBelowHorizon {
        /// Index of the wall corner (pair index).
        corner: usize,
    },
    /// The ceiling and floor points of a corner are not in the same column within the tolerance.
    UnpairedColumns {
        /// Index of the wall corner (pair index).
        corner: usize,
    },
    /// Two consecutive corners coincide, so a wall has zero length.
    DegenerateWall {
        /// Index of the wall (it runs from corner `wall` to corner `wall + 1`).
        wall: usize,
    },
    /// Two walls that do not share a corner intersect: the floor polygon is not simple.
    SelfIntersecting {
        /// First wall index.
        first: usize,
        /// Second wall index.
        second: usize,
    },
    /// The floor polygon has (nearly) zero area.
    ZeroArea,
    /// The ceiling is not above the floor (or the camera is not between them).
    CeilingBelowFloor,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Grid { width, height } => write!(
                f,
                "invalid equirectangular grid {width}×{height}: need width = 2·height, 0 < height ≤ {}",
                crate::Equirect::MAX_HEIGHT
            ),
            Self::BufferLength {
                what,
                expected,
                actual,
            } => {
                write!(
                    f,
                    "{what}: buffer has {actual} elements, the shape needs {expected}"
                )
            }
            Self::ShapeOverflow => write!(f, "buffer shape overflows the address space"),
            Self::ShapeMismatch { what } => write!(f, "shape mismatch: {what}"),
            Self::NonFinite { what } => write!(f, "{what} is not finite"),
            Self::OutOfRange { what, allowed } => {
                write!(f, "{what} out of range: must be {allowed}")
            }
            Self::Layout(fault) => write!(f, "invalid layout: {fault}"),
            Self::CameraOutsideRoom => write!(f, "camera is not strictly inside the room"),
        }
    }
}

impl fmt::Display for LayoutFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::OddCornerCount { points } => {
                write!(
                    f,
                    "{points} points: corners come in (ceiling, floor) pairs, the count must be even"
                )
            }
            Self::WallCount { walls } => {
                write!(
                    f,
                    "{walls} walls: need between 3 and {}",
                    crate::MAX_CORNERS
                )
            }
            Self::NonFiniteCorner { index } => write!(f, "point {index} is not finite"),
            Self::CornerOutsideImage { index } => write!(f, "point {index} is outside the image"),
            Self::CeilingNotAboveHorizon { corner } => {
                write!(
                    f,
                    "ceiling point of corner {corner} is not above the horizon"
                )
            }
            Self::FloorNotBelowHorizon { corner } => {
                write!(f, "floor point of corner {corner} is not below the horizon")
            }
            Self::UnpairedColumns { corner } => write!(
                f,
                "ceiling and floor points of corner {corner} are not in the same column"
            ),
            Self::DegenerateWall { wall } => write!(f, "wall {wall} has zero length"),
            Self::SelfIntersecting { first, second } => {
                write!(
                    f,
                    "walls {first} and {second} cross: the floor polygon is not simple"
                )
            }
            Self::ZeroArea => write!(f, "the floor polygon has zero area"),
            Self::CeilingBelowFloor => write!(
                f,
                "the ceiling is not above the camera and the floor below it"
            ),
        }
    }
}

impl core::error::Error for Error {}
impl core::error::Error for LayoutFault {}

impl From<LayoutFault> for Error {
    fn from(fault: LayoutFault) -> Self {
        Self::Layout(fault)
    }
}

/// Checks that `x` is finite, naming it in the error.
pub(crate) fn finite(x: f64, what: &'static str) -> Result<f64, Error> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::NonFinite { what })
    }
}

//! Errors of the core, by fault domain, in the manner of image-rs's `ImageError`: one enum whose
//! variants say what kind of fault it is, with typed detail a caller can match on.

use core::fmt;

/// Everything a core function can reject.
///
/// Every variant is the caller's input fault unless its doc says it is a limit; none is a bug.
/// The same fault is the same variant everywhere: a map with the wrong number of channels is
/// [`Error::Channels`] whichever function receives it.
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
    /// A grid size is zero, not `W = 2H`, or taller than
    /// [`Equirect::MAX_HEIGHT`](crate::Equirect::MAX_HEIGHT) (bad input or a limit). The size is
    /// the one asked for, exactly.
    Grid {
        /// Requested width in pixels.
        width: u64,
        /// Requested height in pixels.
        height: u64,
    },
    /// A map shape has a zero dimension (bad input).
    EmptyShape,
    /// A shape's element count overflows `usize` (limit).
    ShapeOverflow,
    /// A buffer's length does not match the shape it is used with (bad input).
    BufferLength {
        /// Which buffer.
        buffer: Buffer,
        /// Length the shape requires.
        expected: usize,
        /// Length that was given.
        actual: usize,
    },
    /// A map has the wrong number of channels (bad input).
    Channels {
        /// Which map.
        buffer: Buffer,
        /// Channels it must have.
        expected: usize,
        /// Channels it has.
        actual: usize,
    },
    /// A map's `height × width` is not the one its use requires (bad input).
    Size {
        /// Which map.
        buffer: Buffer,
        /// Required `[height, width]`.
        expected: [usize; 2],
        /// Given `[height, width]`.
        actual: [usize; 2],
    },
    /// A scalar or vector argument is NaN or infinite (bad input).
    NonFinite(Param),
    /// A finite argument is outside its allowed range, [`Param::allowed`] (bad input).
    OutOfRange(Param),
    /// A size over one of the core's [`Limits`](crate::Limits) or fixed capacities (limit).
    Limit(LimitExceeded),
    /// A layout corner list or room polygon is invalid (bad input); see [`LayoutFault`].
    Layout(LayoutFault),
    /// A camera position is not strictly inside the room (bad input).
    CameraOutsideRoom,
    /// A horizontal ray from the camera met no wall. A camera strictly inside a simple polygon
    /// always meets one, so this only happens to rooms at the edge of floating-point precision
    /// (walls nanometres from the camera, say).
    NoWallHit,
    /// No room could be fitted to layout maps (bad input: maps that show no room); see
    /// [`FitFault`].
    Fit(FitFault),
    /// A panorama shows too few straight edges to find which way is up
    /// ([`crate::upright::estimate`]): a blank or blurred image, or one without man-made
    /// structure (bad input).
    TooFewLines {
        /// Length of the edges that agree with one set of three orthogonal directions, pixels
        /// (at least [`MIN_EDGE_PIXELS`](crate::upright::MIN_EDGE_PIXELS) are needed).
        pixels: u32,
        /// Their share of all the straight edges found, percent (at least
        /// [`MIN_SHARE`](crate::upright::MIN_SHARE) is needed).
        percent: u32,
    },
}

/// The buffer or map an [`Error`] is about.
///
/// # Examples
/// ```
/// use pnvs_core::{Buffer, Error, FeatureMapMut, Room, DVec2};
/// let square = [DVec2::new(-1.0, -1.0), DVec2::new(1.0, -1.0), DVec2::new(1.0, 1.0), DVec2::new(-1.0, 1.0)];
/// let room = Room::new(&square, -1.5, 1.0).unwrap();
/// let mut two = vec![0.0f32; 2 * 4 * 8];
/// let e = room.layout_depth(FeatureMapMut::from_slice(&mut two, 2, 4, 8).unwrap()).unwrap_err();
/// assert_eq!(e, Error::Channels { buffer: Buffer::LayoutDepth, expected: 1, actual: 2 });
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Buffer {
    /// A feature map's data.
    FeatureMap,
    /// The splat's source depth (one value per source pixel).
    SourceDepth,
    /// The splat's target features.
    SplatTarget,
    /// The splat's summed weights (one per target pixel).
    SplatWeights,
    /// The splat's z-buffer (one per target pixel).
    SplatDepth,
    /// The output of 2× upsampling.
    Upsampled,
    /// The output of a downsampling.
    Downsampled,
    /// A boundary map B.
    BoundaryMap,
    /// A corner map C.
    CornerMap,
    /// A layout depth map.
    LayoutDepth,
    /// A depth map being downsampled.
    Depth,
    /// Output slots for projected corners.
    ProjectedCorners,
    /// Output slots for layout points.
    LayoutPoints,
    /// Output slots for visible wall spans.
    VisibleSpans,
    /// A target view's depth (one value per target pixel).
    TargetDepth,
    /// The output of [`crate::splat::seen_by_source`] (one flag per target pixel).
    Visibility,
    /// The hole mask of [`crate::fill::push_pull`].
    HoleMask,
    /// A free-floor mask ([`crate::free_floor`]).
    FreeFloorMask,
    /// Per-column free-floor rows ([`crate::free_floor`]).
    FreeFloorRows,
    /// The depth map a mesh is made from ([`crate::mesh`]).
    MeshDepth,
    /// The layout depth map beside it ([`crate::mesh`]).
    MeshLayout,
    /// A mesh's vertex arrays ([`crate::mesh::Mesh`]): three positions and two uvs per vertex.
    MeshVertices,
    /// A mesh's triangle indices ([`crate::mesh::Mesh`]): three per triangle.
    MeshIndices,
    /// The output of a tone map or of its inverse ([`crate::tonemap`]).
    ToneMapped,
}

/// The argument an [`Error::NonFinite`] or [`Error::OutOfRange`] is about. Each has one rule,
/// [`Param::allowed`].
///
/// # Examples
/// ```
/// use pnvs_core::{CameraHeight, Error, Param};
/// assert_eq!(CameraHeight::new(-1.0).unwrap_err(), Error::OutOfRange(Param::CameraHeight));
/// assert_eq!(CameraHeight::new(f64::NAN).unwrap_err(), Error::NonFinite(Param::CameraHeight));
/// assert_eq!(Param::CameraHeight.allowed(), "positive");
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Param {
    /// A longitude, radians.
    Longitude,
    /// A latitude, radians.
    Latitude,
    /// A direction vector.
    Direction,
    /// Image coordinates `(u, v)`.
    ImagePoint,
    /// An image row coordinate `v`.
    ImageRow,
    /// A pixel column index.
    Column,
    /// A distance from the camera, metres.
    Distance,
    /// A camera translation, metres.
    Translation,
    /// The camera height above the floor, metres.
    CameraHeight,
    /// The floor plane's height `z`, metres.
    FloorHeight,
    /// The ceiling plane's height `z`, metres.
    CeilingHeight,
    /// The column tolerance of corner pairs, pixels.
    ColumnTolerance,
    /// σ of drawn curves, pixels.
    Sigma,
    /// `d_max` of the soft z-buffer, metres.
    DMax,
    /// Temperature of the softmax z-buffer, metres.
    Temperature,
    /// The splat's ε.
    Epsilon,
    /// The supersampled splat's largest point spacing, target pixels.
    Spacing,
    /// The layout fit's merge distance, metres.
    MergeDistance,
    /// The layout fit's cost of a corner, a fraction of the columns.
    CornerCost,
    /// The layout fit's peak thresholds.
    FitThreshold,
    /// The layout fit's cost of a jump in a boundary's path.
    BoundaryJump,
    /// The layout fit's non-maximum suppression radius, columns.
    NmsRadius,
    /// A downsampling factor.
    Factor,
    /// The sampling resolution of a layout IoU.
    Resolution,
    /// The relative depth tolerance of [`crate::splat::seen_by_source`].
    SeenTolerance,
    /// A camera's [`crate::Clearance`] from walls, floor or ceiling, metres.
    Clearance,
    /// A pinhole camera's vertical field of view, radians ([`crate::perspective`]).
    FieldOfView,
    /// The relative depth jump at which [`crate::mesh::depth_mesh`] cuts a triangle.
    MeshEdge,
    /// The relative depth jump at which [`crate::mesh::depth_mesh`] always cuts.
    MeshStrong,
    /// A vertex index of a mesh's triangle ([`crate::mesh::Mesh`]).
    MeshIndex,
    /// The window radius of [`crate::resample::open_far_islands`], pixels.
    IslandRadius,
    /// A rotation matrix ([`crate::upright::Rotation`]).
    Rotation,
    /// A camera's pitch, radians: its forward direction's angle above the horizon.
    Pitch,
    /// A camera's roll, radians: its turn about the forward direction.
    Roll,
    /// The largest tilt [`crate::upright::estimate`] looks for, radians.
    MaxTilt,
    /// A tone map's exposure ([`crate::tonemap::ToneMap`]).
    Exposure,
    /// A pixel's linear radiance ([`crate::tonemap`]).
    Radiance,
}

impl Param {
    /// What the argument must be, in words.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_core::Param::Latitude.allowed(), "within [−π/2, π/2]");
    /// ```
    #[must_use]
    pub const fn allowed(self) -> &'static str {
        match self {
            Self::Longitude | Self::Translation | Self::ImagePoint | Self::FloorHeight => "finite",
            Self::CeilingHeight | Self::FitThreshold => "finite",
            Self::Latitude => "within [−π/2, π/2]",
            Self::Direction => "finite and non-zero",
            Self::ImageRow => "within [0, H]",
            Self::Column => "below the grid width",
            Self::Distance
            | Self::ColumnTolerance
            | Self::Epsilon
            | Self::MergeDistance
            | Self::CornerCost
            | Self::BoundaryJump => "non-negative",
            Self::CameraHeight | Self::DMax | Self::Temperature | Self::Spacing => "positive",
            Self::Sigma => "within (0, 64] pixels",
            Self::NmsRadius => "at least 1 column",
            Self::Factor => "a whole number ≥ 1 that divides the size, at most 16 for depth",
            Self::Resolution => "within [8, 4096]",
            Self::SeenTolerance => "within [0, 1)",
            Self::Clearance => "within [0, 10] metres",
            Self::FieldOfView => "within (0, π) radians",
            Self::MeshEdge => "positive",
            Self::MeshStrong => "a number at least the mesh edge threshold",
            Self::MeshIndex => "below the mesh's number of vertices",
            Self::IslandRadius => "at most 64 pixels",
            Self::Rotation => "orthonormal with determinant +1 (to 1e-6)",
            Self::Pitch => "within [−π/2, π/2]",
            Self::Roll => "within [−π, π]",
            Self::MaxTilt => "within (0, π/3] radians",
            Self::Exposure => "positive",
            Self::Radiance => "non-negative",
        }
    }

    /// The argument's name, in words.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_core::Param::DMax.name(), "d_max");
    /// ```
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Longitude => "longitude",
            Self::Latitude => "latitude",
            Self::Direction => "direction vector",
            Self::ImagePoint => "image coordinates",
            Self::ImageRow => "image row v",
            Self::Column => "column",
            Self::Distance => "distance",
            Self::Translation => "camera translation",
            Self::CameraHeight => "camera height",
            Self::FloorHeight => "floor height",
            Self::CeilingHeight => "ceiling height",
            Self::ColumnTolerance => "column tolerance",
            Self::Sigma => "sigma",
            Self::DMax => "d_max",
            Self::Temperature => "temperature",
            Self::Epsilon => "epsilon",
            Self::Spacing => "point spacing",
            Self::MergeDistance => "merge distance",
            Self::CornerCost => "corner cost",
            Self::FitThreshold => "fit threshold",
            Self::BoundaryJump => "boundary jump cost",
            Self::NmsRadius => "non-maximum suppression radius",
            Self::Factor => "downsampling factor",
            Self::Resolution => "IoU resolution",
            Self::SeenTolerance => "visibility tolerance",
            Self::FieldOfView => "field of view",
            Self::MeshEdge => "mesh edge threshold",
            Self::MeshStrong => "mesh strong-edge threshold",
            Self::MeshIndex => "mesh vertex index",
            Self::IslandRadius => "island radius",
            Self::Rotation => "rotation",
            Self::Pitch => "pitch",
            Self::Roll => "roll",
            Self::MaxTilt => "largest tilt",
            Self::Exposure => "exposure",
            Self::Radiance => "radiance",
            Self::Clearance => "camera clearance",
        }
    }
}

/// Which limit an [`Error::Limit`] exceeded, with the value and the limit.
///
/// # Examples
/// ```
/// use pnvs_core::{Error, LimitExceeded, Limits};
/// let e = Limits::default().check_image(30_000, 15_000).unwrap_err();
/// assert!(matches!(e, LimitExceeded::ImagePixels { pixels: 450_000_000, .. }));
/// assert!(matches!(Error::from(e), Error::Limit(_)));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum LimitExceeded {
    /// An image has more pixels than [`Limits::image_pixels`](crate::Limits::image_pixels).
    ImagePixels {
        /// Pixels of the image.
        pixels: u64,
        /// The limit.
        max: u64,
    },
    /// A file is larger than the limit for its kind.
    FileBytes {
        /// Size of the file.
        bytes: u64,
        /// The limit.
        max: u64,
    },
    /// More layout corners than [`Limits::corners`](crate::Limits::corners).
    Corners {
        /// Corners given.
        corners: usize,
        /// The limit.
        max: usize,
    },
    /// A network input taller than [`Limits::network_height`](crate::Limits::network_height).
    NetworkHeight {
        /// Height given.
        height: u64,
        /// The limit.
        max: u64,
    },
    /// An owned feature map larger than [`FeatureMap::MAX_ELEMENTS`](crate::FeatureMap).
    MapElements {
        /// Elements asked for.
        elements: usize,
        /// The limit.
        max: usize,
    },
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
    /// A coordinate lies beyond [`MAX_EXTENT`](crate::MAX_EXTENT) of the camera (a floor corner at
    /// the horizon, say).
    TooLarge,
}

/// Why layout maps gave no room.
///
/// # Examples
/// ```
/// use pnvs_core::{CameraHeight, Error, FeatureMap, FitFault, FitOptions, fit_layout};
/// let (b, c) = (FeatureMap::zeros(3, 64, 128).unwrap(), FeatureMap::zeros(1, 64, 128).unwrap());
/// let e = fit_layout(b.view(), c.view(), CameraHeight::new(1.6).unwrap(), FitOptions::default());
/// assert_eq!(e.unwrap_err(), Error::Fit(FitFault::FloorBoundary { columns: 0, needed: 16 }));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FitFault {
    /// Too few columns show a floor–wall boundary above the threshold.
    FloorBoundary {
        /// Columns that show one.
        columns: usize,
        /// Columns needed.
        needed: usize,
    },
    /// The general fit failed and the floor boundary is not seen in all four directions, so the
    /// cuboid fallback has no walls to place.
    NoCuboid,
    /// [`crate::fit_layout_views`] was given no maps.
    NoViews,
}

impl fmt::Display for Buffer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::FeatureMap => "feature map",
            Self::SourceDepth => "source depth",
            Self::SplatTarget => "splat target",
            Self::SplatWeights => "splat weights",
            Self::SplatDepth => "splat z-buffer",
            Self::Upsampled => "upsampled map",
            Self::Downsampled => "downsampled map",
            Self::BoundaryMap => "boundary map",
            Self::CornerMap => "corner map",
            Self::LayoutDepth => "layout depth",
            Self::Depth => "depth map",
            Self::ProjectedCorners => "projected corners",
            Self::LayoutPoints => "layout points",
            Self::VisibleSpans => "visible spans",
            Self::TargetDepth => "target depth",
            Self::Visibility => "visibility mask",
            Self::HoleMask => "hole mask",
            Self::FreeFloorMask => "free-floor mask",
            Self::FreeFloorRows => "free-floor rows",
            Self::MeshDepth => "mesh depth",
            Self::MeshLayout => "mesh layout depth",
            Self::MeshVertices => "mesh vertices",
            Self::MeshIndices => "mesh triangle indices",
            Self::ToneMapped => "tone-mapped map",
        })
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Grid { width, height } => write!(
                f,
                "invalid equirectangular grid {width}×{height}: need width = 2·height, 0 < height ≤ {}",
                crate::Equirect::MAX_HEIGHT
            ),
            Self::EmptyShape => write!(f, "a map shape has a zero dimension"),
            Self::ShapeOverflow => write!(f, "buffer shape overflows the address space"),
            Self::BufferLength {
                buffer,
                expected,
                actual,
            } => write!(
                f,
                "{buffer}: buffer has {actual} elements, the shape needs {expected}"
            ),
            Self::Channels {
                buffer,
                expected,
                actual,
            } => write!(f, "{buffer} has {actual} channels, needs {expected}"),
            Self::Size {
                buffer,
                expected: [eh, ew],
                actual: [ah, aw],
            } => write!(f, "{buffer} is {aw}×{ah}, needs {ew}×{eh}"),
            Self::NonFinite(param) => write!(f, "{param} is not finite"),
            Self::OutOfRange(param) => {
                write!(f, "{param} out of range: must be {}", param.allowed())
            }
            Self::Limit(limit) => write!(f, "{limit}"),
            Self::Layout(fault) => write!(f, "invalid layout: {fault}"),
            Self::CameraOutsideRoom => write!(f, "camera is not strictly inside the room"),
            Self::NoWallHit => write!(
                f,
                "a ray from the camera met no wall (the room is too close to the camera for f64)"
            ),
            Self::Fit(fault) => write!(f, "no room fits the layout maps: {fault}"),
            Self::TooFewLines { pixels, percent } => write!(
                f,
                "too few straight edges to find the vertical: {pixels} px of edges ({percent} % of \
                 those found) agree with three orthogonal directions; a room's walls, doors and \
                 corners give thousands, at least {} px and {} % are needed",
                MIN_EDGE_PIXELS,
                100.0 * MIN_SHARE
            ),
        }
    }
}

impl fmt::Display for LimitExceeded {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::ImagePixels { pixels, max } => {
                write!(f, "image has {pixels} pixels, more than the {max} allowed")
            }
            Self::FileBytes { bytes, max } => {
                write!(f, "file is {bytes} bytes, more than the {max} allowed")
            }
            Self::Corners { corners, max } => {
                write!(f, "{corners} corners, more than the {max} allowed")
            }
            Self::NetworkHeight { height, max } => {
                write!(f, "network height {height}, more than the {max} allowed")
            }
            Self::MapElements { elements, max } => write!(
                f,
                "feature map of {elements} elements, more than the {max} allowed"
            ),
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
            Self::TooLarge => write!(
                f,
                "the room reaches beyond ±10⁶ m of the camera (a floor corner at the horizon?)"
            ),
        }
    }
}

impl fmt::Display for FitFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::FloorBoundary { columns, needed } => write!(
                f,
                "the floor boundary shows in {columns} columns, at least {needed} are needed"
            ),
            Self::NoCuboid => write!(
                f,
                "the floor boundary is not seen in all four directions, so not even a cuboid fits"
            ),
            Self::NoViews => write!(f, "no layout maps to fit"),
        }
    }
}

impl core::error::Error for Error {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            Self::Layout(fault) => Some(fault),
            Self::Fit(fault) => Some(fault),
            Self::Limit(limit) => Some(limit),
            _ => None,
        }
    }
}
impl core::error::Error for LayoutFault {}
impl core::error::Error for FitFault {}
impl core::error::Error for LimitExceeded {}

impl From<LayoutFault> for Error {
    fn from(fault: LayoutFault) -> Self {
        Self::Layout(fault)
    }
}

impl From<FitFault> for Error {
    fn from(fault: FitFault) -> Self {
        Self::Fit(fault)
    }
}

impl From<LimitExceeded> for Error {
    fn from(limit: LimitExceeded) -> Self {
        Self::Limit(limit)
    }
}

/// The edges' length that [`Error::TooFewLines`] asks for (`upright::MIN_EDGE_PIXELS`, defined
/// here so that the message builds without `alloc`, where `upright` is absent).
pub(crate) const MIN_EDGE_PIXELS: f64 = 300.0;
/// Their share that it asks for (`upright::MIN_SHARE`).
pub(crate) const MIN_SHARE: f64 = 0.3;

/// Checks that `x` is finite, naming it in the error.
pub(crate) fn finite(x: f64, param: Param) -> Result<f64, Error> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::NonFinite(param))
    }
}

/// Checks that a map has `expected` channels.
pub(crate) fn channels(buffer: Buffer, actual: usize, expected: usize) -> Result<(), Error> {
    if actual == expected {
        Ok(())
    } else {
        Err(Error::Channels {
            buffer,
            expected,
            actual,
        })
    }
}

/// Checks that a buffer has `expected` elements.
pub(crate) fn length(buffer: Buffer, actual: usize, expected: usize) -> Result<(), Error> {
    if actual == expected {
        Ok(())
    } else {
        Err(Error::BufferLength {
            buffer,
            expected,
            actual,
        })
    }
}

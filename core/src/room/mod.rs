//! Rooms: a floor polygon between a floor plane and a ceiling plane, in the frame of the camera
//! that views them.
//!
//! The frame is the camera frame of `coords` (X right, Y forward, Z up, metres) with the camera at
//! the origin: the floor is the plane `z = floor_z < 0` (so the camera height is `−floor_z`), the
//! ceiling `z = ceiling_z > 0`, and the walls are the vertical faces over the polygon's edges. Wall
//! `k` runs from corner `k` to corner `k + 1` (mod N). Moving the camera by `t` is
//! [`Room::moved`]: the same room, re-expressed around the new camera.
//!
//! A layout (docs/architecture.md, Conventions) is the room's corners in polygon order, each a (ceiling, floor) pair of
//! image points in one column. [`Room::from_corners`] builds the room from a layout and the camera
//! height: a floor corner at `(φ, θ < 0)` lies at horizontal distance `ρ = h / tan(−θ)`; the
//! ceiling height is the median over corners of `ρ·tan θ_ceiling`. Corner depths never come from a
//! depth map, since corners may be occluded. What the camera sees of a room (walls per column,
//! corners with visibility, layout depth) lives in the `view` submodule's half of `impl Room`.

mod plan;
mod view;
#[cfg(feature = "alloc")]
pub(crate) use view::ray_hit;

pub use plan::FloorPlan;

use glam::{DVec2, DVec3};

use crate::coords::LonLat;
use crate::error::finite;
use crate::{Equirect, Error, LayoutFault, Param, math};

/// Most wall corners a room may have.
///
/// # Examples
/// ```
/// use pnvs_core::{Room, MAX_CORNERS};
/// let many: Vec<glam::DVec2> = (0..MAX_CORNERS + 1).map(|k| glam::DVec2::from_angle(k as f64 * 0.09)).collect();
/// assert!(Room::new(&many, -1.0, 1.0).is_err());
/// ```
pub const MAX_CORNERS: usize = 64;

/// Largest accepted coordinate of a room in its camera's frame, metres: rooms are rooms, and the
/// bound keeps every product of coordinates far from overflow.
///
/// # Examples
/// ```
/// let far = [glam::DVec2::new(-1.0, -1.0), glam::DVec2::new(2e6, -1.0), glam::DVec2::new(-1.0, 1.0)];
/// assert!(pnvs_core::Room::new(&far, -1.0, 1.0).is_err());
/// ```
pub const MAX_EXTENT: f64 = 1e6;

/// The height of the camera above the floor, metres: finite and positive.
///
/// # Examples
/// ```
/// use pnvs_core::CameraHeight;
/// assert_eq!(CameraHeight::new(1.6).unwrap().get(), 1.6);
/// assert!(CameraHeight::new(0.0).is_err());
/// assert!(CameraHeight::new(f64::NAN).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct CameraHeight(f64);

impl CameraHeight {
    /// A validated camera height.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for NaN/∞, [`Error::OutOfRange`] for `h ≤ 0`.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_core::CameraHeight::new(1.5).unwrap().get(), 1.5);
    /// assert!(pnvs_core::CameraHeight::new(-1.5).is_err());
    /// ```
    pub fn new(h: f64) -> Result<Self, Error> {
        let h = finite(h, Param::CameraHeight)?;
        if h <= 0.0 {
            return Err(Error::OutOfRange(Param::CameraHeight));
        }
        Ok(Self(h))
    }

    /// The height in metres.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_core::CameraHeight::new(1.2).unwrap().get(), 1.2);
    /// ```
    #[must_use]
    pub const fn get(self) -> f64 {
        self.0
    }
}

/// How far a camera keeps from a room's surfaces, metres: from every wall (in plan), from the
/// floor and from the ceiling ([`Room::is_clear`]).
///
/// # Examples
/// ```
/// use pnvs_core::Clearance;
/// let c = Clearance::new(0.15, 0.2, 0.25).unwrap();
/// assert_eq!((c.wall(), c.floor(), c.ceiling()), (0.15, 0.2, 0.25));
/// assert_eq!(Clearance::VIEWER, Clearance::new(0.15, 0.2, 0.2).unwrap());
/// assert!(Clearance::new(-0.1, 0.2, 0.2).is_err());
/// assert!(Clearance::new(0.1, f64::NAN, 0.2).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    wall: f64,
    floor: f64,
    ceiling: f64,
}

impl Clearance {
    /// No margin: strictly inside the room.
    pub const ZERO: Self = Self {
        wall: 0.0,
        floor: 0.0,
        ceiling: 0.0,
    };

    /// What a person moving the camera in a viewer keeps: 0.15 m from walls (closer, the near
    /// plane would cut into the wall), 0.2 m from floor and ceiling.
    pub const VIEWER: Self = Self {
        wall: 0.15,
        floor: 0.2,
        ceiling: 0.2,
    };

    /// Margins from walls, floor and ceiling, metres.
    ///
    /// # Errors
    /// [`Error::NonFinite`] or [`Error::OutOfRange`] with [`Param::Clearance`] unless each is
    /// within `[0, 10]`.
    pub fn new(wall: f64, floor: f64, ceiling: f64) -> Result<Self, Error> {
        for m in [wall, floor, ceiling] {
            if !m.is_finite() {
                return Err(Error::NonFinite(Param::Clearance));
            }
            if !(0.0..=10.0).contains(&m) {
                return Err(Error::OutOfRange(Param::Clearance));
            }
        }
        Ok(Self {
            wall,
            floor,
            ceiling,
        })
    }

    /// Margin from every wall, metres.
    #[must_use]
    pub const fn wall(self) -> f64 {
        self.wall
    }

    /// Margin above the floor, metres.
    #[must_use]
    pub const fn floor(self) -> f64 {
        self.floor
    }

    /// Margin below the ceiling, metres.
    #[must_use]
    pub const fn ceiling(self) -> f64 {
        self.ceiling
    }
}

/// Tolerances of [`Room::from_corners`].
///
/// # Examples
/// ```
/// assert_eq!(pnvs_core::CornerOptions::default().column_tolerance, 0.02);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerOptions {
    /// Largest longitude difference between a corner's ceiling and floor points, radians
    /// (default 0.02 rad, 3.3 px at width 1024). The corner's longitude is the floor point's.
    pub column_tolerance: f64,
}

impl Default for CornerOptions {
    fn default() -> Self {
        Self {
            column_tolerance: 0.02,
        }
    }
}

/// A wall corner seen from the camera: [`Room::project_corners`]. The default (all zero, hidden)
/// fills output buffers before the call.
///
/// # Examples
/// ```
/// let square = [glam::DVec2::new(-2.0, -1.0), glam::DVec2::new(2.0, -1.0), glam::DVec2::new(2.0, 3.0), glam::DVec2::new(-2.0, 3.0)];
/// let room = pnvs_core::Room::new(&square, -1.5, 1.0).unwrap();
/// let grid = pnvs_core::Equirect::new(1024, 512).unwrap();
/// let mut out = [pnvs_core::ProjectedCorner::default(); 4];
/// room.project_corners(grid, &mut out).unwrap();
/// assert!(out.iter().all(|c| c.visible && c.ceiling.x == c.floor.x && c.ceiling.y < c.floor.y));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ProjectedCorner {
    /// Image coordinates of the ceiling end of the vertical corner edge.
    pub ceiling: DVec2,
    /// Image coordinates of the floor end (same column as `ceiling`).
    pub floor: DVec2,
    /// Horizontal distance from the camera, metres.
    pub distance: f64,
    /// False when another wall hides the corner from the camera.
    pub visible: bool,
}

/// The wall a horizontal ray hits first.
///
/// # Examples
/// ```
/// let square = [glam::DVec2::new(-2.0, -1.0), glam::DVec2::new(2.0, -1.0), glam::DVec2::new(2.0, 3.0), glam::DVec2::new(-2.0, 3.0)];
/// let room = pnvs_core::Room::new(&square, -1.5, 1.0).unwrap();
/// let hit = room.nearest_wall(core::f64::consts::PI).unwrap(); // straight back
/// assert_eq!((hit.wall, hit.distance), (0, 1.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallHit {
    /// Wall index (wall `k` joins corners `k` and `k + 1`).
    pub wall: usize,
    /// Horizontal distance to the wall along the ray, metres.
    pub distance: f64,
}

/// The exact layout of one image column: [`Room::column`].
///
/// # Examples
/// ```
/// let square = [glam::DVec2::new(-2.0, -1.0), glam::DVec2::new(2.0, -1.0), glam::DVec2::new(2.0, 3.0), glam::DVec2::new(-2.0, 3.0)];
/// let room = pnvs_core::Room::new(&square, -1.5, 1.0).unwrap();
/// let col = room.column(pnvs_core::Equirect::new(1024, 512).unwrap(), 0).unwrap();
/// assert_eq!(col.hit.wall, 0);
/// assert!(col.ceiling_v < 256.0 && col.floor_v > 256.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColumnLayout {
    /// The visible wall and its horizontal distance.
    pub hit: WallHit,
    /// Continuous row `v` of the ceiling–wall boundary.
    pub ceiling_v: f64,
    /// Continuous row `v` of the floor–wall boundary.
    pub floor_v: f64,
}

/// A longitude interval over which one wall is the visible one: [`Room::visible_spans`]. The
/// default (empty, wall 0) fills output buffers before the call.
///
/// # Examples
/// ```
/// let square = [glam::DVec2::new(-2.0, -1.0), glam::DVec2::new(2.0, -1.0), glam::DVec2::new(2.0, 3.0), glam::DVec2::new(-2.0, 3.0)];
/// let room = pnvs_core::Room::new(&square, -1.5, 1.0).unwrap();
/// let mut spans = [pnvs_core::VisibleSpan::default(); 4];
/// let n = room.visible_spans(&mut spans).unwrap();
/// assert!(spans[..n].windows(2).all(|w| (w[0].end - w[1].start).abs() < 1e-12));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VisibleSpan {
    /// Start longitude, radians, in `[−π, π)`.
    pub start: f64,
    /// End longitude, radians, `start < end ≤ start + 2π` (not wrapped).
    pub end: f64,
    /// The visible wall.
    pub wall: usize,
}

/// A room: a [`FloorPlan`] around the camera between a floor and a ceiling plane, camera at the
/// origin (module docs).
///
/// # Examples
/// ```
/// use pnvs_core::Room;
/// use glam::DVec2;
/// let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
/// let room = Room::new(&square, -1.5, 1.0).unwrap();
/// assert_eq!(room.corners().len(), 4);
/// assert!((room.area() - 16.0).abs() < 1e-12);
/// // A camera outside the polygon is refused.
/// assert!(Room::new(&square.map(|p| p + DVec2::new(5.0, 0.0)), -1.5, 1.0).is_err());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Room {
    plan: FloorPlan,
    floor_z: f64,
    ceiling_z: f64,
}

/// Sorts a short slice ascending (insertion sort; the core has no allocator and `n ≤ 64`).
fn sort_small(xs: &mut [f64]) {
    for i in 1..xs.len() {
        let mut j = i;
        while j > 0 && xs[j - 1] > xs[j] {
            xs.swap(j - 1, j);
            j -= 1;
        }
    }
}

impl Room {
    /// A room from its floor polygon (corner `xy` in polygon order, metres, camera frame) and the
    /// floor and ceiling planes `z = floor_z`, `z = ceiling_z`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for NaN/∞; [`Error::Layout`] for fewer than 3 or more than
    /// [`MAX_CORNERS`] corners, a zero-length wall, crossing walls, zero area, or
    /// `floor_z ≥ 0 ≥ ceiling_z` ordering violated ([`LayoutFault::CeilingBelowFloor`]);
    /// [`LayoutFault::TooLarge`] for a coordinate beyond [`MAX_EXTENT`] (a floor corner at the
    /// horizon with a large camera height, say);
    /// [`Error::CameraOutsideRoom`] unless the origin is strictly inside the polygon.
    ///
    /// # Examples
    /// ```
    /// let square = [glam::DVec2::new(-2.0, -1.0), glam::DVec2::new(2.0, -1.0), glam::DVec2::new(2.0, 3.0), glam::DVec2::new(-2.0, 3.0)];
    /// let room = pnvs_core::Room::new(&square, -1.5, 1.0).unwrap();
    /// assert_eq!(room.corners().len(), 4);
    /// assert!(pnvs_core::Room::new(&square[..2], -1.5, 1.0).is_err());
    /// assert!(pnvs_core::Room::new(&square, 0.5, 1.0).is_err()); // floor above the camera
    /// ```
    pub fn new(polygon: &[DVec2], floor_z: f64, ceiling_z: f64) -> Result<Self, Error> {
        Self::from_plan(FloorPlan::new(polygon)?, floor_z, ceiling_z)
    }

    /// A room from a validated floor plan (camera frame) and the floor and ceiling planes.
    ///
    /// # Errors
    /// As [`Room::new`], less the polygon's own faults.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{FloorPlan, Room};
    /// let square = [glam::DVec2::new(-2.0, -1.0), glam::DVec2::new(2.0, -1.0), glam::DVec2::new(2.0, 3.0), glam::DVec2::new(-2.0, 3.0)];
    /// let plan = FloorPlan::new(&square).unwrap();
    /// assert_eq!(Room::from_plan(plan.clone(), -1.5, 1.0).unwrap().plan(), &plan);
    /// ```
    pub fn from_plan(plan: FloorPlan, floor_z: f64, ceiling_z: f64) -> Result<Self, Error> {
        finite(floor_z, Param::FloorHeight)?;
        finite(ceiling_z, Param::CeilingHeight)?;
        if !(floor_z < 0.0 && ceiling_z > 0.0) {
            return Err(LayoutFault::CeilingBelowFloor.into());
        }
        if math::abs(floor_z).max(ceiling_z) > MAX_EXTENT {
            return Err(LayoutFault::TooLarge.into());
        }
        if !plan.contains(DVec2::ZERO) {
            return Err(Error::CameraOutsideRoom);
        }
        Ok(Self {
            plan,
            floor_z,
            ceiling_z,
        })
    }

    /// A room from a layout: corner points in image coordinates on `grid`, in polygon order, even
    /// entries ceiling, odd entries floor (the `layout.txt` order), and the camera height.
    ///
    /// Floor corner `k` at `(φ_k, θ_k)` is placed at `ρ_k (sin φ_k, cos φ_k)`, `ρ_k = h / tan(−θ_k)`;
    /// the ceiling height above the camera is the median of `ρ_k tan θ'_k` over the ceiling
    /// latitudes `θ'_k`, robust to a few bad ceiling corners.
    ///
    /// # Errors
    /// [`Error::Layout`] with the reason: odd count, too few or many walls, non-finite point, point
    /// outside the image rows, ceiling point not above / floor point not below the horizon, ceiling
    /// and floor columns further apart than `options.column_tolerance`, then the polygon checks
    /// of [`Room::new`] (and [`Error::CameraOutsideRoom`]).
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{CameraHeight, CornerOptions, Equirect, Room};
    /// use glam::DVec2;
    /// let grid = Equirect::new(1024, 512).unwrap();
    /// // A square room seen from its centre: corners at φ = ±45°, ±135°, floor 45° down.
    /// let (c, f) = (128.0, 384.0);
    /// let corners = [
    ///     DVec2::new(128.0, c), DVec2::new(128.0, f), DVec2::new(384.0, c), DVec2::new(384.0, f),
    ///     DVec2::new(640.0, c), DVec2::new(640.0, f), DVec2::new(896.0, c), DVec2::new(896.0, f),
    /// ];
    /// let h = CameraHeight::new(1.5).unwrap();
    /// let room = Room::from_corners(grid, &corners, h, CornerOptions::default()).unwrap();
    /// assert!((room.area() - 4.5).abs() < 1e-9); // corners 1.5 m away: a 2.12 m square
    /// assert!((room.ceiling_z() - 1.5).abs() < 1e-9);
    /// assert!(Room::from_corners(grid, &corners[..7], h, CornerOptions::default()).is_err());
    /// ```
    pub fn from_corners(
        grid: Equirect,
        points: &[DVec2],
        camera_height: CameraHeight,
        options: CornerOptions,
    ) -> Result<Self, Error> {
        let tolerance = finite(options.column_tolerance, Param::ColumnTolerance)?;
        if tolerance < 0.0 {
            return Err(Error::OutOfRange(Param::ColumnTolerance));
        }
        if points.len() % 2 != 0 {
            return Err(LayoutFault::OddCornerCount {
                points: points.len(),
            }
            .into());
        }
        let n = points.len() / 2;
        if !(3..=MAX_CORNERS).contains(&n) {
            return Err(LayoutFault::WallCount { walls: n }.into());
        }
        let h = camera_height.get();
        let mut floor = [DVec2::ZERO; MAX_CORNERS];
        let mut heights = [0.0; MAX_CORNERS];
        for k in 0..n {
            let mut lonlat = [LonLat::new(0.0, 0.0)?; 2];
            for (s, ll) in lonlat.iter_mut().enumerate() {
                let index = 2 * k + s;
                let p = points[index];
                if !p.is_finite() {
                    return Err(LayoutFault::NonFiniteCorner { index }.into());
                }
                *ll = grid
                    .uv_to_lonlat(p)
                    .map_err(|_| LayoutFault::CornerOutsideImage { index })?;
            }
            let [ceiling, floor_point] = lonlat;
            if ceiling.lat() <= 0.0 {
                return Err(LayoutFault::CeilingNotAboveHorizon { corner: k }.into());
            }
            if floor_point.lat() >= 0.0 {
                return Err(LayoutFault::FloorNotBelowHorizon { corner: k }.into());
            }
            if math::abs(math::wrap_angle(ceiling.lon() - floor_point.lon())) > tolerance {
                return Err(LayoutFault::UnpairedColumns { corner: k }.into());
            }
            let rho = h / math::tan(-floor_point.lat());
            let (s, c) = math::sin_cos(floor_point.lon());
            floor[k] = DVec2::new(rho * s, rho * c);
            heights[k] = rho * math::tan(ceiling.lat());
        }
        let heights = &mut heights[..n];
        sort_small(heights);
        let ceiling_z = if n % 2 == 1 {
            heights[n / 2]
        } else {
            0.5 * (heights[n / 2 - 1] + heights[n / 2])
        };
        Self::new(&floor[..n], -h, ceiling_z)
    }

    /// The floor polygon's corners, metres, in polygon order.
    ///
    /// # Examples
    /// ```
    /// let square = [glam::DVec2::new(-2.0, -1.0), glam::DVec2::new(2.0, -1.0), glam::DVec2::new(2.0, 3.0), glam::DVec2::new(-2.0, 3.0)];
    /// let room = pnvs_core::Room::new(&square, -1.5, 1.0).unwrap();
    /// assert_eq!(room.corners()[2], glam::DVec2::new(2.0, 3.0));
    /// ```
    #[must_use]
    pub fn corners(&self) -> &[DVec2] {
        self.plan.corners()
    }

    /// The floor plane's height `z` (negative: the camera height is `−floor_z`).
    ///
    /// # Examples
    /// ```
    /// let square = [glam::DVec2::new(-2.0, -1.0), glam::DVec2::new(2.0, -1.0), glam::DVec2::new(2.0, 3.0), glam::DVec2::new(-2.0, 3.0)];
    /// let room = pnvs_core::Room::new(&square, -1.5, 1.0).unwrap();
    /// assert_eq!(room.floor_z(), -1.5);
    /// ```
    #[must_use]
    pub const fn floor_z(&self) -> f64 {
        self.floor_z
    }

    /// The ceiling plane's height `z` (positive).
    ///
    /// # Examples
    /// ```
    /// let square = [glam::DVec2::new(-2.0, -1.0), glam::DVec2::new(2.0, -1.0), glam::DVec2::new(2.0, 3.0), glam::DVec2::new(-2.0, 3.0)];
    /// let room = pnvs_core::Room::new(&square, -1.5, 1.0).unwrap();
    /// assert_eq!(room.ceiling_z(), 1.0);
    /// ```
    #[must_use]
    pub const fn ceiling_z(&self) -> f64 {
        self.ceiling_z
    }

    /// The camera height above the floor, `−floor_z`.
    ///
    /// # Examples
    /// ```
    /// let square = [glam::DVec2::new(-2.0, -1.0), glam::DVec2::new(2.0, -1.0), glam::DVec2::new(2.0, 3.0), glam::DVec2::new(-2.0, 3.0)];
    /// let room = pnvs_core::Room::new(&square, -1.5, 1.0).unwrap();
    /// assert_eq!(room.camera_height().get(), 1.5);
    /// ```
    #[must_use]
    pub fn camera_height(&self) -> CameraHeight {
        CameraHeight(-self.floor_z)
    }

    /// The floor plan, camera frame.
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::Room; use glam::DVec2;
    /// # let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
    /// let room = Room::new(&square, -1.5, 1.0).unwrap();
    /// assert_eq!(room.plan().wall_distance(DVec2::new(1.5, 0.0)), 0.5);
    /// ```
    #[must_use]
    pub const fn plan(&self) -> &FloorPlan {
        &self.plan
    }

    /// Wall `k` as its two floor corners.
    pub(crate) fn wall(&self, k: usize) -> (DVec2, DVec2) {
        self.plan.wall(k)
    }

    /// Number of corners (and walls).
    pub(crate) const fn len(&self) -> usize {
        self.plan.len()
    }

    /// Floor area, m².
    ///
    /// # Examples
    /// ```
    /// let square = [glam::DVec2::new(-2.0, -1.0), glam::DVec2::new(2.0, -1.0), glam::DVec2::new(2.0, 3.0), glam::DVec2::new(-2.0, 3.0)];
    /// let room = pnvs_core::Room::new(&square, -1.5, 1.0).unwrap();
    /// assert_eq!(room.area(), 16.0);
    /// ```
    #[must_use]
    pub fn area(&self) -> f64 {
        self.plan.area()
    }

    /// Whether a point (camera frame) is strictly inside the room: inside the polygon and strictly
    /// between floor and ceiling. False for non-finite points. The same as
    /// [`Room::is_clear`] with [`Clearance::ZERO`].
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::Room; use glam::{DVec2, DVec3};
    /// # let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
    /// let room = Room::new(&square, -1.5, 1.0).unwrap();
    /// assert!(room.contains(DVec3::new(1.0, 1.0, 0.5)));
    /// assert!(!room.contains(DVec3::new(1.0, 1.0, 1.5)));
    /// ```
    #[must_use]
    pub fn contains(&self, p: DVec3) -> bool {
        self.is_clear(p, Clearance::ZERO)
    }

    /// Whether a camera at `p` (this room's camera frame, metres) may stand there: strictly inside
    /// the floor plan with at least `clearance.wall()` to every wall, and more than
    /// `clearance.floor()` above the floor and `clearance.ceiling()` below the ceiling. False for
    /// non-finite points. The one camera-clearance rule of the project: the page's floor plan, the
    /// walk and the dataset's camera placement all ask it.
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::{Clearance, Room}; use glam::{DVec2, DVec3};
    /// # let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
    /// let room = Room::new(&square, -1.5, 1.0).unwrap();
    /// let keep = Clearance::new(0.15, 0.2, 0.2).unwrap();
    /// assert!(room.is_clear(DVec3::new(1.8, 0.0, 0.0), keep));
    /// assert!(!room.is_clear(DVec3::new(1.9, 0.0, 0.0), keep)); // 0.1 m from a wall
    /// assert!(!room.is_clear(DVec3::new(0.0, 0.0, 0.85), keep)); // 0.15 m below the ceiling
    /// assert!(room.is_clear(DVec3::new(1.9, 0.0, 0.85), Clearance::ZERO));
    /// ```
    #[must_use]
    pub fn is_clear(&self, p: DVec3, clearance: Clearance) -> bool {
        let xy = p.truncate();
        p.is_finite()
            && p.z - self.floor_z > clearance.floor
            && self.ceiling_z - p.z > clearance.ceiling
            && self.plan.contains(xy)
            && self.plan.wall_distance(xy) >= clearance.wall
    }

    /// The same room seen from a camera moved by `t` (the target camera `p_t = p_s + t`): every
    /// coordinate shifts by `−t`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite `t`, [`Error::CameraOutsideRoom`] unless the moved
    /// camera is strictly inside the room.
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::Room; use glam::{DVec2, DVec3};
    /// # let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
    /// let room = Room::new(&square, -1.5, 1.0).unwrap();
    /// let moved = room.moved(DVec3::new(1.0, 0.0, 0.5)).unwrap();
    /// assert_eq!(moved.corners()[0], DVec2::new(-3.0, -2.0));
    /// assert_eq!((moved.floor_z(), moved.ceiling_z()), (-2.0, 0.5));
    /// assert!(room.moved(DVec3::new(3.0, 0.0, 0.0)).is_err());
    /// ```
    pub fn moved(&self, t: DVec3) -> Result<Self, Error> {
        if !t.is_finite() {
            return Err(Error::NonFinite(Param::Translation));
        }
        if !self.contains(t) {
            return Err(Error::CameraOutsideRoom);
        }
        Ok(Self {
            plan: self.plan.translated(-t.truncate()),
            floor_z: self.floor_z - t.z,
            ceiling_z: self.ceiling_z - t.z,
        })
    }
}

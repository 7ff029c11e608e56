//! Equirectangular coordinates: pixels ↔ angles ↔ directions ↔ camera-frame points, and the
//! source → target pixel map of the paper's Eq. (1).
//!
//! Conventions (docs/architecture.md, as in HorizonNet / py360convert, axes as in Structured3D):
//! - a `W × H` image with `W = 2H`; pixel `(i, j)` covers `[i, i+1) × [j, j+1)` in continuous
//!   image coordinates `(u, v)`, its centre is `(i + ½, j + ½)`;
//! - longitude `φ = (u/W − ½)·2π ∈ [−π, π)`, latitude `θ = (½ − v/H)·π ∈ [−π/2, π/2]`, up positive;
//! - camera frame X right, Y forward, Z up: `x = r cos θ sin φ`, `y = r cos θ cos φ`, `z = r sin θ`,
//!   so `u = W/2` looks along +Y and `u = 3W/4` along +X;
//! - `r` (depth) is the Euclidean distance from the camera centre, in metres.
//!
//! All geometry is `f64`: a round trip pixel → point → pixel is exact to ~1e-10 px.

use glam::{DVec2, DVec3};

use crate::error::finite;
use crate::{Error, Param, math};

/// A validated equirectangular grid: `W = 2H`, `0 < H ≤ MAX_HEIGHT`.
///
/// # Examples
/// ```
/// use pnvs_core::Equirect;
/// let grid = Equirect::new(1024, 512).unwrap();
/// assert_eq!(grid.pixels(), 1024 * 512);
/// assert!(Equirect::new(1000, 512).is_err());
/// assert!(Equirect::new(0, 0).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Equirect {
    width: u32,
    height: u32,
}

/// A direction on the sphere: longitude `φ` and latitude `θ`, radians (see the module docs).
///
/// # Examples
/// ```
/// use pnvs_core::LonLat;
/// let ahead = LonLat::new(0.0, 0.0).unwrap();
/// assert_eq!(ahead.direction(), glam::DVec3::Y);
/// assert!(LonLat::new(0.0, 2.0).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LonLat {
    lon: f64,
    lat: f64,
}

impl LonLat {
    /// A validated direction: `lon` any finite angle (wrapped into `[−π, π)`), `lat ∈ [−π/2, π/2]`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for NaN/∞, [`Error::OutOfRange`] for `|lat| > π/2`.
    ///
    /// # Examples
    /// ```
    /// let ll = pnvs_core::LonLat::new(4.0, 0.5).unwrap();
    /// assert!((ll.lon() - (4.0 - 2.0 * core::f64::consts::PI)).abs() < 1e-12); // wrapped
    /// assert!(pnvs_core::LonLat::new(f64::NAN, 0.0).is_err());
    /// ```
    pub fn new(lon: f64, lat: f64) -> Result<Self, Error> {
        let lon = finite(lon, Param::Longitude)?;
        let lat = finite(lat, Param::Latitude)?;
        if math::abs(lat) > math::FRAC_PI_2 {
            return Err(Error::OutOfRange(Param::Latitude));
        }
        Ok(Self {
            lon: math::wrap_angle(lon),
            lat,
        })
    }

    /// Longitude `φ ∈ [−π, π)`.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_core::LonLat::new(-1.0, 0.2).unwrap().lon(), -1.0);
    /// ```
    #[must_use]
    pub const fn lon(self) -> f64 {
        self.lon
    }

    /// Latitude `θ ∈ [−π/2, π/2]`.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_core::LonLat::new(-1.0, 0.2).unwrap().lat(), 0.2);
    /// ```
    #[must_use]
    pub const fn lat(self) -> f64 {
        self.lat
    }

    /// The unit vector `(cos θ sin φ, cos θ cos φ, sin θ)` in the camera frame.
    ///
    /// # Examples
    /// ```
    /// let up = pnvs_core::LonLat::new(0.3, core::f64::consts::FRAC_PI_2).unwrap().direction();
    /// assert!((up - glam::DVec3::Z).length() < 1e-12);
    /// ```
    #[must_use]
    pub fn direction(self) -> DVec3 {
        let (sl, cl) = math::sin_cos(self.lon);
        let (st, ct) = math::sin_cos(self.lat);
        DVec3::new(ct * sl, ct * cl, st)
    }

    /// The direction of a non-zero finite vector: `φ = atan2(x, y)`, `θ = atan2(z, √(x²+y²))`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite vector, [`Error::OutOfRange`] for the zero vector.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::LonLat;
    /// let right = LonLat::from_vector(glam::DVec3::new(2.0, 0.0, 0.0)).unwrap();
    /// assert!((right.lon() - core::f64::consts::FRAC_PI_2).abs() < 1e-12 && right.lat() == 0.0);
    /// assert!(LonLat::from_vector(glam::DVec3::ZERO).is_err());
    /// ```
    pub fn from_vector(v: DVec3) -> Result<Self, Error> {
        if !v.is_finite() {
            return Err(Error::NonFinite(Param::Direction));
        }
        if v == DVec3::ZERO {
            return Err(Error::OutOfRange(Param::Direction));
        }
        Ok(lonlat_of(v))
    }
}

/// Direction of a finite non-zero vector, unchecked.
#[inline]
pub(crate) fn lonlat_of(v: DVec3) -> LonLat {
    LonLat {
        lon: math::wrap_angle(math::atan2(v.x, v.y)),
        lat: math::atan2(v.z, math::hypot(v.x, v.y)),
    }
}

/// Where a source point lands in the target view: the output of the warp map [`Warp::map`].
///
/// # Examples
/// ```
/// use pnvs_core::{Equirect, Warp};
/// let g = Equirect::new(64, 32).unwrap();
/// let w = Warp::new(g, g, glam::DVec3::ZERO).unwrap().map(glam::DVec2::new(1.5, 2.5), 3.0).unwrap();
/// assert!((w.uv - glam::DVec2::new(1.5, 2.5)).length() < 1e-9 && (w.distance - 3.0).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Warped {
    /// Continuous target image coordinates `(u, v)`, `u ∈ [0, W)`, `v ∈ [0, H]`.
    pub uv: DVec2,
    /// Distance of the point from the target camera, metres.
    pub distance: f64,
}

impl Equirect {
    /// Largest accepted height (width `2·MAX_HEIGHT`): 32768.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::Equirect;
    /// assert!(Equirect::with_height(Equirect::MAX_HEIGHT).is_ok());
    /// assert!(Equirect::with_height(Equirect::MAX_HEIGHT + 1).is_err());
    /// ```
    pub const MAX_HEIGHT: u32 = 1 << 15;

    /// A grid of `width × height` pixels.
    ///
    /// # Errors
    /// [`Error::Grid`] unless `width = 2·height` and `0 < height ≤ MAX_HEIGHT`.
    ///
    /// # Examples
    /// ```
    /// assert!(pnvs_core::Equirect::new(1024, 512).is_ok());
    /// assert!(pnvs_core::Equirect::new(1024, 511).is_err());
    /// ```
    pub const fn new(width: u32, height: u32) -> Result<Self, Error> {
        if height == 0 || height > Self::MAX_HEIGHT || width != 2 * height {
            return Err(Error::Grid {
                width: width as u64,
                height: height as u64,
            });
        }
        Ok(Self { width, height })
    }

    /// A grid of height `height` (width `2·height`).
    ///
    /// # Errors
    /// As [`Equirect::new`].
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_core::Equirect::with_height(256).unwrap().width(), 512);
    /// ```
    pub const fn with_height(height: u32) -> Result<Self, Error> {
        if height > Self::MAX_HEIGHT {
            return Err(Error::Grid {
                width: 2 * height as u64,
                height: height as u64,
            });
        }
        Self::new(2 * height, height)
    }

    /// Width `W` in pixels.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_core::Equirect::new(512, 256).unwrap().width(), 512);
    /// ```
    #[must_use]
    pub const fn width(self) -> u32 {
        self.width
    }

    /// Height `H` in pixels.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_core::Equirect::new(512, 256).unwrap().height(), 256);
    /// ```
    #[must_use]
    pub const fn height(self) -> u32 {
        self.height
    }

    /// `W·H`, the number of pixels.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_core::Equirect::new(8, 4).unwrap().pixels(), 32);
    /// ```
    #[must_use]
    pub const fn pixels(self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The centre `(i + ½, j + ½)` of pixel column `i`, row `j`.
    ///
    /// # Examples
    /// ```
    /// let g = pnvs_core::Equirect::new(8, 4).unwrap();
    /// assert_eq!(g.pixel_center(0, 3), glam::DVec2::new(0.5, 3.5));
    /// ```
    #[must_use]
    pub fn pixel_center(self, i: u32, j: u32) -> DVec2 {
        DVec2::new(f64::from(i) + 0.5, f64::from(j) + 0.5)
    }

    /// Longitude of continuous column `u`: `φ = (u/W − ½)·2π` (not wrapped).
    #[inline]
    pub(crate) fn lon_of_u(self, u: f64) -> f64 {
        (u / f64::from(self.width) - 0.5) * math::TAU
    }

    /// Latitude of continuous row `v`: `θ = (½ − v/H)·π`.
    #[inline]
    pub(crate) fn lat_of_v(self, v: f64) -> f64 {
        (0.5 - v / f64::from(self.height)) * math::PI
    }

    /// Continuous column of a longitude, wrapped into `[0, W)`.
    #[inline]
    pub(crate) fn u_of_lon(self, lon: f64) -> f64 {
        math::rem_euclid(self.u_of_lon_unwrapped(lon), f64::from(self.width))
    }

    /// [`Equirect::u_of_lon`] before the wrap: plain arithmetic, for loops that vectorize and
    /// wrap later.
    #[inline]
    pub(crate) fn u_of_lon_unwrapped(self, lon: f64) -> f64 {
        (lon / math::TAU + 0.5) * f64::from(self.width)
    }

    /// Continuous row of a latitude, `v = (½ − θ/π)·H`.
    #[inline]
    pub(crate) fn v_of_lat(self, lat: f64) -> f64 {
        (0.5 - lat / math::PI) * f64::from(self.height)
    }

    /// Image coordinates `(u, v)` → `(φ, θ)`.
    ///
    /// `u` may be any finite value (it wraps around the seam); `v` must lie in `[0, H]`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for NaN/∞, [`Error::OutOfRange`] for `v ∉ [0, H]`.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::Equirect;
    /// let grid = Equirect::new(1024, 512).unwrap();
    /// let ll = grid.uv_to_lonlat(glam::DVec2::new(768.0, 256.0)).unwrap();
    /// assert!((ll.lon() - core::f64::consts::FRAC_PI_2).abs() < 1e-12 && ll.lat() == 0.0);
    /// ```
    pub fn uv_to_lonlat(self, uv: DVec2) -> Result<LonLat, Error> {
        if !uv.is_finite() {
            return Err(Error::NonFinite(Param::ImagePoint));
        }
        if !(0.0..=f64::from(self.height)).contains(&uv.y) {
            return Err(Error::OutOfRange(Param::ImageRow));
        }
        let u = math::rem_euclid(uv.x, f64::from(self.width));
        Ok(LonLat {
            lon: math::wrap_angle(self.lon_of_u(u)),
            lat: self.lat_of_v(uv.y),
        })
    }

    /// `(φ, θ)` → image coordinates `(u, v)`, `u ∈ [0, W)`, `v ∈ [0, H]`.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{Equirect, LonLat};
    /// let grid = Equirect::new(1024, 512).unwrap();
    /// let uv = grid.lonlat_to_uv(LonLat::new(0.0, 0.0).unwrap());
    /// assert_eq!(uv, glam::DVec2::new(512.0, 256.0));
    /// ```
    #[must_use]
    pub fn lonlat_to_uv(self, ll: LonLat) -> DVec2 {
        DVec2::new(self.u_of_lon(ll.lon), self.v_of_lat(ll.lat))
    }

    /// Image coordinates → unit direction in the camera frame.
    ///
    /// # Errors
    /// As [`Equirect::uv_to_lonlat`].
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::Equirect;
    /// let grid = Equirect::new(1024, 512).unwrap();
    /// let right = grid.uv_to_direction(glam::DVec2::new(768.0, 256.0)).unwrap();
    /// assert!((right - glam::DVec3::X).length() < 1e-12);
    /// ```
    pub fn uv_to_direction(self, uv: DVec2) -> Result<DVec3, Error> {
        self.uv_to_lonlat(uv).map(LonLat::direction)
    }

    /// A non-zero camera-frame vector → image coordinates of its direction.
    ///
    /// # Errors
    /// As [`LonLat::from_vector`].
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::Equirect;
    /// let grid = Equirect::new(1024, 512).unwrap();
    /// let uv = grid.direction_to_uv(glam::DVec3::new(0.0, 2.0, 0.0)).unwrap();
    /// assert_eq!(uv, glam::DVec2::new(512.0, 256.0));
    /// ```
    pub fn direction_to_uv(self, v: DVec3) -> Result<DVec2, Error> {
        LonLat::from_vector(v).map(|ll| self.lonlat_to_uv(ll))
    }

    /// Image coordinates and a distance → the camera-frame point `r·d(u, v)`.
    ///
    /// # Errors
    /// As [`Equirect::uv_to_lonlat`]; [`Error::NonFinite`] / [`Error::OutOfRange`] for a
    /// non-finite or negative distance.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::Equirect;
    /// let grid = Equirect::new(1024, 512).unwrap();
    /// let p = grid.uv_to_point(glam::DVec2::new(512.0, 256.0), 3.0).unwrap();
    /// assert_eq!(p, glam::DVec3::new(0.0, 3.0, 0.0));
    /// ```
    pub fn uv_to_point(self, uv: DVec2, distance: f64) -> Result<DVec3, Error> {
        let r = finite(distance, Param::Distance)?;
        if r < 0.0 {
            return Err(Error::OutOfRange(Param::Distance));
        }
        Ok(self.uv_to_direction(uv)? * r)
    }

    /// A camera-frame point → its image coordinates and distance.
    ///
    /// # Errors
    /// As [`LonLat::from_vector`] (the camera centre itself has no direction).
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::Equirect;
    /// let grid = Equirect::new(1024, 512).unwrap();
    /// let (uv, r) = grid.point_to_uv(glam::DVec3::new(0.0, 0.0, 2.0)).unwrap();
    /// assert_eq!((uv.y, r), (0.0, 2.0));
    /// ```
    pub fn point_to_uv(self, p: DVec3) -> Result<(DVec2, f64), Error> {
        let uv = self.direction_to_uv(p)?;
        Ok((uv, p.length()))
    }
}

/// The pixel correspondence of the paper's Eq. (1) for a camera translation `t`:
/// `f = f_{C→P,t} ∘ f_{C_s→C_t} ∘ f_{S→C,s} ∘ f_{P→S,s}`.
///
/// A source pixel `(u_s, v_s)` with depth `D` is the point `P = D·d(u_s, v_s)` in the source camera
/// frame; the target camera sits at `t` (no rotation), so the point is `P − t` in the target frame
/// and lands at the target pixel of that direction. Source and target grids may differ in size.
///
/// # Examples
/// ```
/// use pnvs_core::{Equirect, Warp};
/// use glam::{DVec2, DVec3};
/// let grid = Equirect::new(1024, 512).unwrap();
/// // Move 1 m forward towards a point 2 m ahead: it stays ahead, now 1 m away.
/// let warp = Warp::new(grid, grid, DVec3::new(0.0, 1.0, 0.0)).unwrap();
/// let w = warp.map(DVec2::new(512.0, 256.0), 2.0).unwrap();
/// assert!((w.uv - DVec2::new(512.0, 256.0)).length() < 1e-9);
/// assert!((w.distance - 1.0).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Warp {
    source: Equirect,
    target: Equirect,
    translation: DVec3,
}

impl Warp {
    /// Points closer than this to the target camera (metres) have no direction there.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{Equirect, Warp};
    /// let g = Equirect::new(8, 4).unwrap();
    /// let w = Warp::new(g, g, glam::DVec3::new(0.0, 1.0, 0.0)).unwrap();
    /// assert!(w.map(glam::DVec2::new(4.0, 2.0), 1.0 + Warp::MIN_DISTANCE / 2.0).is_none());
    /// ```
    pub const MIN_DISTANCE: f64 = 1e-9;

    /// The map from `source` pixels to `target` pixels for a camera translation `t` (metres, camera
    /// frame: X right, Y forward, Z up).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite translation.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{Equirect, Warp};
    /// let (s, t) = (Equirect::new(1024, 512).unwrap(), Equirect::new(512, 256).unwrap());
    /// assert!(Warp::new(s, t, glam::DVec3::new(0.5, 0.0, 0.0)).is_ok());
    /// assert!(Warp::new(s, t, glam::DVec3::new(f64::NAN, 0.0, 0.0)).is_err());
    /// ```
    pub fn new(source: Equirect, target: Equirect, translation: DVec3) -> Result<Self, Error> {
        if !translation.is_finite() {
            return Err(Error::NonFinite(Param::Translation));
        }
        Ok(Self {
            source,
            target,
            translation,
        })
    }

    /// The source grid.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{Equirect, Warp};
    /// let (s, t) = (Equirect::new(1024, 512).unwrap(), Equirect::new(512, 256).unwrap());
    /// assert_eq!(Warp::new(s, t, glam::DVec3::ZERO).unwrap().source(), s);
    /// ```
    #[must_use]
    pub const fn source(&self) -> Equirect {
        self.source
    }

    /// The target grid.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{Equirect, Warp};
    /// let (s, t) = (Equirect::new(1024, 512).unwrap(), Equirect::new(512, 256).unwrap());
    /// assert_eq!(Warp::new(s, t, glam::DVec3::ZERO).unwrap().target(), t);
    /// ```
    #[must_use]
    pub const fn target(&self) -> Equirect {
        self.target
    }

    /// The camera translation `t`.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{Equirect, Warp};
    /// let g = Equirect::new(8, 4).unwrap();
    /// assert_eq!(Warp::new(g, g, glam::DVec3::X).unwrap().translation(), glam::DVec3::X);
    /// ```
    #[must_use]
    pub const fn translation(&self) -> DVec3 {
        self.translation
    }

    /// The inverse map: target pixels back to source pixels (translation `−t`).
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{Equirect, Warp};
    /// let (s, t) = (Equirect::new(1024, 512).unwrap(), Equirect::new(512, 256).unwrap());
    /// let back = Warp::new(s, t, glam::DVec3::X).unwrap().inverse();
    /// assert_eq!((back.source(), back.target(), back.translation()), (t, s, -glam::DVec3::X));
    /// ```
    #[must_use]
    pub fn inverse(&self) -> Self {
        Self {
            source: self.target,
            target: self.source,
            translation: -self.translation,
        }
    }

    /// Maps source image coordinates `uv` with depth `depth` (distance from the source camera,
    /// metres) to the target view.
    ///
    /// Returns `None` when `uv` or `depth` is not finite, `depth ≤ 0`, `v ∉ [0, H]`, or the point
    /// lies within [`Warp::MIN_DISTANCE`] of the target camera.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{Equirect, Warp};
    /// let g = Equirect::new(1024, 512).unwrap();
    /// // A point 2 m to the right, seen after stepping 1 m forward: now right and behind.
    /// let w = Warp::new(g, g, glam::DVec3::new(0.0, 1.0, 0.0)).unwrap();
    /// let hit = w.map(glam::DVec2::new(768.0, 256.0), 2.0).unwrap();
    /// let expected_u = (2f64.atan2(-1.0) / core::f64::consts::TAU + 0.5) * 1024.0;
    /// assert!((hit.uv.x - expected_u).abs() < 1e-9 && (hit.uv.y - 256.0).abs() < 1e-9);
    /// assert!((hit.distance - 5f64.sqrt()).abs() < 1e-12);
    /// assert!(w.map(glam::DVec2::new(768.0, 256.0), -1.0).is_none());
    /// ```
    #[must_use]
    pub fn map(&self, uv: DVec2, depth: f64) -> Option<Warped> {
        if !(depth.is_finite() && depth > 0.0) {
            return None;
        }
        let dir = self.source.uv_to_direction(uv).ok()?;
        self.map_point(dir * depth)
    }

    /// Maps a source camera-frame point to the target view (`None` at the target camera).
    #[inline]
    pub(crate) fn map_point(&self, p: DVec3) -> Option<Warped> {
        let (uv, distance) = self.project(p - self.translation);
        (distance >= Self::MIN_DISTANCE && distance.is_finite()).then_some(Warped { uv, distance })
    }

    /// [`Warp::map_point`] for the points `depth[k]·dir_k` of a source row segment, whose
    /// directions are `(cos θ·sin φ_k, cos θ·cos φ_k, sin θ)` with `(sin θ, cos θ) = lat` and
    /// `sin φ_k, cos φ_k` from `lon`: their target positions and distances, bit for bit
    /// `map_point`'s, into `u`, `v`, `distance` (all as long as `depth`). A point that
    /// `map_point` rejects gets a distance below [`Warp::MIN_DISTANCE`] or not finite. Without
    /// branches, so the loops vectorize.
    #[inline]
    pub(crate) fn map_row(
        &self,
        lon: (&[f64], &[f64]),
        lat: (f64, f64),
        depth: &[f32],
        out: (&mut [f64], &mut [f64], &mut [f64]),
    ) {
        let n = depth.len();
        let (sin_lon, cos_lon) = (&lon.0[..n], &lon.1[..n]);
        let (u, v, distance) = (&mut out.0[..n], &mut out.1[..n], &mut out.2[..n]);
        let (st, ct) = lat;
        for k in 0..n {
            let dir = DVec3::new(ct * sin_lon[k], ct * cos_lon[k], st);
            let (uv, d) = self.project(dir * f64::from(depth[k]) - self.translation);
            (u[k], v[k], distance[k]) = (uv.x, uv.y, d);
        }
    }

    /// Target image position and distance of `q`, a point relative to the target camera.
    #[inline(always)]
    pub(crate) fn project(&self, q: DVec3) -> (DVec2, f64) {
        let horizontal2 = q.x * q.x + q.y * q.y;
        let distance = math::sqrt(horizontal2 + q.z * q.z);
        // The squares are finite for a finite distance, so √(x² + y²) needs no hypot.
        let lon = math::atan2_branchless(q.x, q.y);
        let lat = math::atan2_branchless(q.z, math::sqrt(horizontal2));
        // φ ∈ [−π, π] puts the column in [0, W]: only W itself wraps (to 0, as `u_of_lon`).
        let w = f64::from(self.target.width);
        let x = (lon / math::TAU + 0.5) * w;
        let u = if x >= w { x - w } else { x };
        (DVec2::new(u, self.target.v_of_lat(lat)), distance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_follow_the_conventions() {
        let g = Equirect::new(8, 4).unwrap();
        let d = |u, v| g.uv_to_direction(DVec2::new(u, v)).unwrap();
        assert!((d(4.0, 2.0) - DVec3::Y).length() < 1e-12);
        assert!((d(6.0, 2.0) - DVec3::X).length() < 1e-12);
        assert!((d(2.0, 2.0) + DVec3::X).length() < 1e-12);
        assert!((d(0.0, 2.0) + DVec3::Y).length() < 1e-12);
        assert!((d(3.0, 0.0) - DVec3::Z).length() < 1e-12);
        assert!((d(3.0, 4.0) + DVec3::Z).length() < 1e-12);
    }

    #[test]
    fn seam_wraps_to_the_left_edge() {
        let g = Equirect::new(8, 4).unwrap();
        // Straight back (φ = ±π) is u = 0, never u = W.
        assert_eq!(
            g.direction_to_uv(DVec3::new(0.0, -1.0, 0.0)).unwrap().x,
            0.0
        );
        assert_eq!(
            g.direction_to_uv(DVec3::new(-0.0, -1.0, 0.0)).unwrap().x,
            0.0
        );
        let u = g.direction_to_uv(DVec3::new(-1e-300, -1.0, 0.0)).unwrap().x;
        assert!((0.0..8.0).contains(&u));
    }

    #[test]
    fn bad_input_is_rejected() {
        let g = Equirect::new(8, 4).unwrap();
        let e = |param| Some(Error::NonFinite(param));
        let r = |param| Some(Error::OutOfRange(param));
        assert_eq!(
            g.uv_to_lonlat(DVec2::new(f64::NAN, 1.0)).err(),
            e(Param::ImagePoint)
        );
        assert_eq!(
            g.uv_to_lonlat(DVec2::new(1.0, 4.5)).err(),
            r(Param::ImageRow)
        );
        assert_eq!(g.direction_to_uv(DVec3::ZERO).err(), r(Param::Direction));
        assert_eq!(
            g.uv_to_point(DVec2::new(1.0, 1.0), -1.0).err(),
            r(Param::Distance)
        );
        assert_eq!(
            Warp::new(g, g, DVec3::new(f64::INFINITY, 0.0, 0.0)).err(),
            e(Param::Translation)
        );
        let w = Warp::new(g, g, DVec3::Y).unwrap();
        assert!(
            w.map(DVec2::new(4.0, 2.0), 1.0).is_none(),
            "point at the target camera"
        );
        assert!(w.map(DVec2::new(4.0, 2.0), 0.0).is_none());
        assert!(w.map(DVec2::new(4.0, 2.0), f64::NAN).is_none());
        assert_eq!(
            Equirect::with_height(u32::MAX),
            Err(Error::Grid {
                width: 2 * u64::from(u32::MAX),
                height: u64::from(u32::MAX)
            })
        );
    }
}

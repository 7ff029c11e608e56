//! What a camera at the origin sees of a room: the visible wall per direction, exact per-column
//! layout, layout depth, projected corners with visibility, and the visible wall spans.

use glam::DVec2;

use super::plan::cross;
use super::{ColumnLayout, ProjectedCorner, Room, VisibleSpan, WallHit, sort_small};
use crate::coords::LonLat;
use crate::error::{self, finite};
use crate::{Buffer, Equirect, Error, FeatureMapMut, MAX_CORNERS, Param, math};

/// Distance along the horizontal direction `d` (unit) from the origin to the wall from `a` to
/// `b`, where the ray meets it ahead: [`Room::cast`]'s test, wall by wall.
pub(crate) fn ray_hit(a: DVec2, b: DVec2, d: DVec2) -> Option<f64> {
    let e = b - a;
    let denom = cross(d, e);
    if denom == 0.0 {
        return None;
    }
    let s = cross(a, e) / denom;
    let tau = cross(a, d) / denom;
    // A little slack at the wall's ends: a ray through a corner must not slip between the two
    // walls that meet there by rounding.
    (s > 0.0 && (-1e-9..=1.0 + 1e-9).contains(&tau)).then_some(s)
}

impl Room {
    /// The wall that the horizontal ray at longitude `lon` from the camera hits first.
    ///
    /// The camera is strictly inside a simple polygon, so every ray hits a wall.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite longitude, [`Error::NoWallHit`] when rounding lets
    /// the ray slip past every wall (module docs of [`Error::NoWallHit`]).
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::Room; use glam::DVec2;
    /// # let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
    /// let room = Room::new(&square, -1.5, 1.0).unwrap();
    /// let ahead = room.nearest_wall(0.0).unwrap(); // +Y
    /// assert_eq!((ahead.wall, ahead.distance), (2, 2.0));
    /// ```
    pub fn nearest_wall(&self, lon: f64) -> Result<WallHit, Error> {
        let lon = finite(lon, Param::Longitude)?;
        let (s, c) = math::sin_cos(lon);
        self.cast(DVec2::new(s, c))
    }

    /// Nearest wall along the horizontal direction `d` (unit), from the origin.
    pub(crate) fn cast(&self, d: DVec2) -> Result<WallHit, Error> {
        let mut best: Option<WallHit> = None;
        for k in 0..self.len() {
            let (a, b) = self.wall(k);
            match ray_hit(a, b, d) {
                Some(s) if best.is_none_or(|b| s < b.distance) => {
                    best = Some(WallHit {
                        wall: k,
                        distance: s,
                    });
                }
                _ => {}
            }
        }
        best.ok_or(Error::NoWallHit)
    }

    /// Horizontal distance along direction `d` (unit) to the infinite line of wall `k`.
    pub(crate) fn distance_to_wall_line(&self, k: usize, d: DVec2) -> f64 {
        let (a, b) = self.wall(k);
        let e = b - a;
        cross(a, e) / cross(d, e)
    }

    /// Rows of the ceiling and floor boundaries at horizontal distance `rho` on `grid`.
    pub(crate) fn boundary_rows(&self, grid: Equirect, rho: f64) -> (f64, f64) {
        (
            grid.v_of_lat(math::atan2(self.ceiling_z, rho)),
            grid.v_of_lat(math::atan2(self.floor_z, rho)),
        )
    }

    /// The exact layout of pixel column `i` of `grid` (at its centre longitude): visible wall,
    /// its distance, and the ceiling and floor boundary rows.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for `i ≥ W`.
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::{Equirect, Room}; use glam::DVec2;
    /// # let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
    /// let room = Room::new(&square, -2.0, 2.0).unwrap();
    /// let grid = Equirect::new(1024, 512).unwrap();
    /// let col = room.column(grid, 512).unwrap(); // just right of straight ahead
    /// assert!((col.ceiling_v - 128.0).abs() < 0.1 && (col.floor_v - 384.0).abs() < 0.1);
    /// ```
    pub fn column(&self, grid: Equirect, i: u32) -> Result<ColumnLayout, Error> {
        if i >= grid.width() {
            return Err(Error::OutOfRange(Param::Column));
        }
        let lon = grid.lon_of_u(f64::from(i) + 0.5);
        let (s, c) = math::sin_cos(lon);
        let hit = self.cast(DVec2::new(s, c))?;
        let (ceiling_v, floor_v) = self.boundary_rows(grid, hit.distance);
        Ok(ColumnLayout {
            hit,
            ceiling_v,
            floor_v,
        })
    }

    /// Distance from the camera to the room's surface (wall, floor or ceiling) along the
    /// direction of `ll`.
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::{LonLat, Room}; use glam::DVec2;
    /// # let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
    /// let room = Room::new(&square, -1.5, 1.0).unwrap();
    /// assert_eq!(room.surface_distance(LonLat::new(0.0, -core::f64::consts::FRAC_PI_2).unwrap()).unwrap(), 1.5);
    /// ```
    ///
    /// # Errors
    /// [`Error::NoWallHit`] as [`Room::nearest_wall`].
    pub fn surface_distance(&self, ll: LonLat) -> Result<f64, Error> {
        let (s, c) = math::sin_cos(ll.lon());
        let rho = self.cast(DVec2::new(s, c))?.distance;
        let (st, ct) = math::sin_cos(ll.lat());
        Ok(self.distance_in_column(rho, st, ct))
    }

    /// Distance along a ray of latitude `(sin θ, cos θ)` in a column whose wall is at `rho`.
    #[inline]
    fn distance_in_column(&self, rho: f64, sin_lat: f64, cos_lat: f64) -> f64 {
        let wall = if cos_lat > 0.0 {
            rho / cos_lat
        } else {
            f64::INFINITY
        };
        let plane = if sin_lat > 0.0 {
            self.ceiling_z / sin_lat
        } else if sin_lat < 0.0 {
            self.floor_z / sin_lat
        } else {
            f64::INFINITY
        };
        wall.min(plane)
    }

    /// Writes the layout depth of every pixel: the distance from the camera to the room's
    /// surface along the pixel-centre ray, metres, into a 1-channel map on an equirectangular grid.
    ///
    /// # Errors
    /// [`Error::Channels`] unless `out` has 1 channel, [`Error::Grid`] unless it is `W = 2H`,
    /// [`Error::NoWallHit`] as [`Room::nearest_wall`].
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::{FeatureMapMut, Room}; use glam::DVec2;
    /// # let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
    /// let room = Room::new(&square, -1.5, 1.0).unwrap();
    /// let mut depth = vec![0.0f32; 64 * 128];
    /// room.layout_depth(FeatureMapMut::from_slice(&mut depth, 1, 64, 128).unwrap()).unwrap();
    /// assert!(depth.iter().all(|&d| d > 0.9 && d < 3.5));
    /// ```
    pub fn layout_depth(&self, mut out: FeatureMapMut<'_>) -> Result<(), Error> {
        error::channels(Buffer::LayoutDepth, out.channels(), 1)?;
        let grid = out.grid()?;
        let w = grid.width() as usize;
        let data = out.as_mut_slice();
        for i in 0..w {
            let (s, c) = math::sin_cos(grid.lon_of_u(i as f64 + 0.5));
            let rho = self.cast(DVec2::new(s, c))?.distance;
            for (j, row) in data.chunks_exact_mut(w).enumerate() {
                let (st, ct) = math::sin_cos(grid.lat_of_v(j as f64 + 0.5));
                row[i] = self.distance_in_column(rho, st, ct) as f32;
            }
        }
        Ok(())
    }

    /// Projects every corner into `grid`, with visibility, into `out[..N]`; returns `N`.
    ///
    /// A corner is hidden when the horizontal segment from the camera to it crosses a wall that
    /// does not end at it (walls span floor to ceiling, so the floor plan decides).
    ///
    /// # Errors
    /// [`Error::BufferLength`] when `out` is shorter than the number of corners.
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::{Equirect, ProjectedCorner, Room}; use glam::DVec2;
    /// // An L-shaped room: the reflex corner hides the far end of the leg.
    /// let l = [DVec2::new(-1.0, -1.0), DVec2::new(1.0, -1.0), DVec2::new(1.0, 1.0),
    ///          DVec2::new(5.0, 1.0), DVec2::new(5.0, 3.0), DVec2::new(-1.0, 3.0)];
    /// let room = Room::new(&l, -1.5, 1.0).unwrap();
    /// let mut out = [ProjectedCorner::default(); 6];
    /// let n = room.project_corners(Equirect::new(512, 256).unwrap(), &mut out).unwrap();
    /// assert_eq!(n, 6);
    /// assert!(out[2].visible && !out[3].visible && !out[4].visible && out[5].visible);
    /// ```
    pub fn project_corners(
        &self,
        grid: Equirect,
        out: &mut [ProjectedCorner],
    ) -> Result<usize, Error> {
        let n = self.len();
        if out.len() < n {
            return Err(Error::BufferLength {
                buffer: Buffer::ProjectedCorners,
                expected: n,
                actual: out.len(),
            });
        }
        for (k, slot) in out[..n].iter_mut().enumerate() {
            let p = self.corners()[k];
            let distance = p.length();
            let (ceiling_v, floor_v) = self.boundary_rows(grid, distance);
            let u = grid.u_of_lon(math::atan2(p.x, p.y));
            *slot = ProjectedCorner {
                ceiling: DVec2::new(u, ceiling_v),
                floor: DVec2::new(u, floor_v),
                distance,
                visible: self.corner_visible(k),
            };
        }
        Ok(n)
    }

    fn corner_visible(&self, k: usize) -> bool {
        let n = self.len();
        let p = self.corners()[k];
        (0..n).filter(|&m| m != k && (m + 1) % n != k).all(|m| {
            let (a, b) = self.wall(m);
            let e = b - a;
            let denom = cross(p, e);
            if denom == 0.0 {
                return true; // parallel walls cannot cut the sight line
            }
            // Sight line s·p (s ∈ [0, 1)) against wall a + τ e (τ ∈ [0, 1]).
            let s = cross(a, e) / denom;
            let tau = cross(a, p) / denom;
            !(s > 0.0 && s < 1.0 - 1e-12 && (0.0..=1.0).contains(&tau))
        })
    }

    /// Writes the room's layout as seen from the camera in the file order (ceiling, floor, … per
    /// corner, polygon order) into `out[..2N]`; returns `2N`.
    ///
    /// # Errors
    /// [`Error::BufferLength`] when `out` is shorter than `2N`.
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::{CameraHeight, CornerOptions, Equirect, Room}; use glam::DVec2;
    /// # let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-3.0, 2.0)];
    /// let room = Room::new(&square, -1.5, 1.0).unwrap();
    /// let grid = Equirect::new(1024, 512).unwrap();
    /// let mut points = [DVec2::ZERO; 8];
    /// room.layout_points(grid, &mut points).unwrap();
    /// let again = Room::from_corners(grid, &points, room.camera_height(), CornerOptions::default()).unwrap();
    /// assert!((again.corners()[3] - DVec2::new(-3.0, 2.0)).length() < 1e-9);
    /// ```
    pub fn layout_points(&self, grid: Equirect, out: &mut [DVec2]) -> Result<usize, Error> {
        let n = 2 * self.len();
        if out.len() < n {
            return Err(Error::BufferLength {
                buffer: Buffer::LayoutPoints,
                expected: n,
                actual: out.len(),
            });
        }
        for (k, pair) in out[..n].chunks_exact_mut(2).enumerate() {
            let p = self.corners()[k];
            let (ceiling_v, floor_v) = self.boundary_rows(grid, p.length());
            let u = grid.u_of_lon(math::atan2(p.x, p.y));
            pair[0] = DVec2::new(u, ceiling_v);
            pair[1] = DVec2::new(u, floor_v);
        }
        Ok(n)
    }

    /// The longitude intervals over which a single wall is visible, in increasing longitude,
    /// covering the full circle once, into `out`; returns how many.
    ///
    /// The visible wall can only change at a corner's longitude (walls never cross), so the spans
    /// run between consecutive corner longitudes, merged where the same wall continues.
    ///
    /// # Errors
    /// [`Error::BufferLength`] when `out` is shorter than the number of corners (the most spans).
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::{Room, VisibleSpan}; use glam::DVec2;
    /// # let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
    /// let room = Room::new(&square, -1.5, 1.0).unwrap();
    /// let mut spans = [VisibleSpan::default(); 4];
    /// let n = room.visible_spans(&mut spans).unwrap();
    /// assert_eq!(n, 4);
    /// let total: f64 = spans.iter().map(|s| s.end - s.start).sum();
    /// assert!((total - 2.0 * core::f64::consts::PI).abs() < 1e-12);
    /// ```
    pub fn visible_spans(&self, out: &mut [VisibleSpan]) -> Result<usize, Error> {
        let n = self.len();
        if out.len() < n {
            return Err(Error::BufferLength {
                buffer: Buffer::VisibleSpans,
                expected: n,
                actual: out.len(),
            });
        }
        let mut lons = [0.0; MAX_CORNERS];
        for (lon, p) in lons.iter_mut().zip(self.corners()) {
            *lon = math::wrap_angle(math::atan2(p.x, p.y));
        }
        let lons = &mut lons[..n];
        sort_small(lons);
        let mut count = 0;
        for k in 0..n {
            let start = lons[k];
            let end = if k + 1 < n {
                lons[k + 1]
            } else {
                lons[0] + math::TAU
            };
            if end - start <= 0.0 {
                continue; // two corners in one direction
            }
            let (s, c) = math::sin_cos(0.5 * (start + end));
            let wall = self.cast(DVec2::new(s, c))?.wall;
            if count > 0 && out[count - 1].wall == wall {
                out[count - 1].end = end;
            } else {
                out[count] = VisibleSpan { start, end, wall };
                count += 1;
            }
        }
        // The last span may continue the first one across the start angle.
        // Then the merged span runs on from the last start, and the second span comes first.
        if count > 1 && out[count - 1].wall == out[0].wall {
            out[count - 1].end = out[0].end + math::TAU;
            out[..count].rotate_left(1);
            count -= 1;
        }
        Ok(count)
    }
}

//! Layout maps: the boundary map B and corner map C of a room seen from its camera.
//!
//! B has 3 channels in LayoutNet's order — 0 wall–wall, 1 ceiling–wall, 2 floor–wall — and C one.
//! Each curve (or corner point) is drawn exactly: a pixel's value is `exp(−d²/2σ²)`, `d` the
//! distance in pixels from the pixel centre to the true curve, so the map is the curve blurred by a
//! Gaussian of `σ` px and normalized to peak 1 on the curve itself, with sub-pixel positions kept.
//! The Gaussian is cut at `4σ`; overlapping curves combine by maximum. Curves wrap around the
//! seam; only what the camera sees is drawn (occluded walls and corners are not).
//!
//! The ceiling and floor boundaries are sampled along each visible wall span
//! ([`Room::visible_spans`]) at most 1 px apart in both `u` and `v` and drawn as the polyline
//! through the samples, so steep curves have no gaps; wall–wall boundaries are the vertical segments
//! of the visible corners.

use glam::DVec2;

use crate::error::{self, Buffer, Param, finite};
use crate::room::{ProjectedCorner, VisibleSpan};
use crate::{Equirect, Error, FeatureMapMut, MAX_CORNERS, Room, math};

/// The Gaussian width of drawn curves, pixels: finite, `0 < σ ≤ 64`.
///
/// # Examples
/// ```
/// use pnvs_core::Sigma;
/// assert_eq!(Sigma::new(1.5).unwrap().get(), 1.5);
/// assert!(Sigma::new(0.0).is_err() && Sigma::new(100.0).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct Sigma(f64);

impl Sigma {
    /// The largest accepted σ, pixels.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::Sigma;
    /// assert!(Sigma::new(Sigma::MAX).is_ok() && Sigma::new(Sigma::MAX * 1.01).is_err());
    /// ```
    pub const MAX: f64 = 64.0;

    /// A validated σ in pixels.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for NaN/∞, [`Error::OutOfRange`] outside `(0, 64]`.
    ///
    /// # Examples
    /// ```
    /// assert!(pnvs_core::Sigma::new(2.0).is_ok());
    /// assert!(pnvs_core::Sigma::new(-1.0).is_err());
    /// ```
    pub fn new(sigma: f64) -> Result<Self, Error> {
        let sigma = finite(sigma, Param::Sigma)?;
        if !(sigma > 0.0 && sigma <= Self::MAX) {
            return Err(Error::OutOfRange(Param::Sigma));
        }
        Ok(Self(sigma))
    }

    /// σ in pixels.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_core::Sigma::default().get(), 1.5);
    /// ```
    #[must_use]
    pub const fn get(self) -> f64 {
        self.0
    }
}

impl Default for Sigma {
    /// σ = 1.5 px.
    fn default() -> Self {
        Self(1.5)
    }
}

/// Columns and rows of the window in which [`Canvas`] collects nearby segments.
const BOX_W: usize = 64;
const BOX_H: usize = 32;

/// One channel plane being drawn into, with the Gaussian.
///
/// The value at a pixel is the maximum over segments of `exp(−d²/2σ²)`, which is `exp` of the
/// smallest `d²` (`exp` is monotonic): segments whose windows fit in one box of
/// `BOX_W × BOX_H` pixels (consecutive samples of a curve do) first leave their smallest `d²` per
/// pixel there, and each pixel of the box then takes one exponential instead of one per segment —
/// the same bits as drawing segment by segment (tested).
struct Canvas<'a> {
    plane: &'a mut [f32],
    width: usize,
    height: usize,
    inv_two_sigma2: f64,
    radius: f64,
    /// Whether segments go through the box (always, except in the test against drawing them
    /// one by one).
    batch: bool,
    /// Smallest `d²` per box pixel (∞: none yet); the box starts at unwrapped column `box_i`,
    /// row `box_j`.
    pending: [f64; BOX_W * BOX_H],
    box_i: i64,
    box_j: i64,
    /// The pixels of the box written since the last flush: `[i0, i1] × [j0, j1]`, box-relative
    /// (empty when `i0 > i1`).
    dirty: (usize, usize, usize, usize),
}

impl Canvas<'_> {
    /// Draws the segment `a`–`b` (continuous image coordinates, `u` unwrapped).
    fn segment(&mut self, a: DVec2, b: DVec2) {
        let r = self.radius;
        let (w, h) = (self.width as i64, self.height as i64);
        let mut i0 = math::floor(a.x.min(b.x) - r) as i64;
        let mut i1 = math::ceil(a.x.max(b.x) + r) as i64;
        if i1 - i0 >= w {
            // The window wraps all the way round: visit each column once, at its copy nearest
            // the segment (segments are short across, so the nearest copy to the midpoint).
            i0 = math::floor(0.5 * (a.x + b.x) - 0.5 * w as f64) as i64;
            i1 = i0 + w - 1;
        }
        let j0 = (math::floor(a.y.min(b.y) - r) as i64).max(0);
        let j1 = (math::ceil(a.y.max(b.y) + r) as i64).min(h - 1);
        if j1 < j0 {
            return;
        }
        let (bw, bh) = (BOX_W as i64, BOX_H as i64);
        if i1 - i0 >= bw || j1 - j0 >= bh || !self.batch {
            self.flush();
            self.segment_direct(a, b, (i0, i1), (j0, j1));
            return;
        }
        let inside =
            i0 >= self.box_i && i1 < self.box_i + bw && j0 >= self.box_j && j1 < self.box_j + bh;
        if !inside {
            self.flush();
            // Curves are sampled with growing u; v may go either way: centre the box on the row.
            self.box_i = i0;
            self.box_j = (j0 + j1 - bh + 1).div_euclid(2);
        }
        let ab = b - a;
        let len2 = ab.length_squared();
        let (ri, rj) = ((i0 - self.box_i) as usize, (j0 - self.box_j) as usize);
        let (ni, nj) = ((i1 - i0) as usize + 1, (j1 - j0) as usize + 1);
        let d = &mut self.dirty;
        *d = (
            d.0.min(ri),
            d.1.max(ri + ni - 1),
            d.2.min(rj),
            d.3.max(rj + nj - 1),
        );
        let x0 = i0 as f64 + 0.5;
        for (dj, j) in (j0..=j1).enumerate() {
            let row = &mut self.pending[(rj + dj) * BOX_W + ri..][..ni];
            let y = j as f64 + 0.5;
            // Column centres from a 32-bit counter (`ni ≤ BOX_W`), whose conversion to f64 has a
            // vector instruction, so the loop vectorizes (a running `x += 1.0` kept it scalar);
            // the same values (small integers plus ½ are exact).
            for (k, cell) in (0..BOX_W as i32).zip(row.iter_mut()) {
                let d2 = distance2(a, ab, len2, DVec2::new(x0 + f64::from(k), y));
                *cell = if d2 <= r * r { cell.min(d2) } else { *cell };
            }
        }
    }

    /// Draws the segment `a`–`b` over the window `[i0, i1] × [j0, j1]` directly, one
    /// exponential per pixel.
    fn segment_direct(&mut self, a: DVec2, b: DVec2, (i0, i1): (i64, i64), (j0, j1): (i64, i64)) {
        let r = self.radius;
        let w = self.width as i64;
        let ab = b - a;
        let len2 = ab.length_squared();
        for j in j0..=j1 {
            let row = &mut self.plane[j as usize * self.width..][..self.width];
            for i in i0..=i1 {
                let d2 = distance2(a, ab, len2, DVec2::new(i as f64 + 0.5, j as f64 + 0.5));
                if d2 <= r * r {
                    let value = math::exp(-d2 * self.inv_two_sigma2) as f32;
                    let cell = &mut row[i.rem_euclid(w) as usize];
                    *cell = cell.max(value);
                }
            }
        }
    }

    /// Puts the box's pixels into the plane and empties it.
    fn flush(&mut self) {
        let (i0, i1, j0, j1) = self.dirty;
        if i0 > i1 {
            return;
        }
        let w = self.width as i64;
        for dj in j0..=j1 {
            let j = (self.box_j + dj as i64) as usize;
            let row = &mut self.plane[j * self.width..][..self.width];
            let pending = &mut self.pending[dj * BOX_W + i0..=dj * BOX_W + i1];
            for (d2, di) in pending.iter_mut().zip(i0..) {
                if d2.is_finite() {
                    let value = math::exp(-*d2 * self.inv_two_sigma2) as f32;
                    let cell = &mut row[(self.box_i + di as i64).rem_euclid(w) as usize];
                    *cell = cell.max(value);
                    *d2 = f64::INFINITY;
                }
            }
        }
        self.dirty = EMPTY_BOX;
    }
}

const EMPTY_BOX: (usize, usize, usize, usize) = (usize::MAX, 0, usize::MAX, 0);

/// Squared distance from the point `p` to the segment from `a` along `ab` (`len2 = |ab|²`).
#[inline(always)]
fn distance2(a: DVec2, ab: DVec2, len2: f64, p: DVec2) -> f64 {
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).length_squared()
}

/// A canvas over one `width × height` plane of a map; [`Canvas::flush`] it when done.
fn canvas(plane: &mut [f32], width: usize, height: usize, sigma: Sigma, batch: bool) -> Canvas<'_> {
    let s = sigma.get();
    Canvas {
        plane,
        width,
        height,
        inv_two_sigma2: 1.0 / (2.0 * s * s),
        radius: 4.0 * s,
        batch,
        pending: [f64::INFINITY; BOX_W * BOX_H],
        box_i: 0,
        box_j: 0,
        dirty: EMPTY_BOX,
    }
}

fn project(room: &Room, grid: Equirect) -> Result<([ProjectedCorner; MAX_CORNERS], usize), Error> {
    let mut corners = [ProjectedCorner::default(); MAX_CORNERS];
    // The buffer holds MAX_CORNERS, the most a room has.
    let n = room.project_corners(grid, &mut corners)?;
    Ok((corners, n))
}

/// Draws the boundary map B of `room` seen from its camera into a 3-channel map (module docs).
///
/// The map is overwritten; its size is any `W = 2H` grid.
///
/// # Errors
/// [`Error::Channels`] unless `out` has 3 channels, [`Error::Grid`] unless it is `W = 2H`,
/// [`Error::NoWallHit`] as [`Room::nearest_wall`].
///
/// # Examples
/// ```
/// use pnvs_core::{draw_boundaries, FeatureMap, Room, Sigma};
/// use glam::DVec2;
/// let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
/// let room = Room::new(&square, -2.0, 2.0).unwrap();
/// let mut b = FeatureMap::zeros(3, 128, 256).unwrap();
/// draw_boundaries(&room, b.view_mut(), Sigma::default()).unwrap();
/// // Straight ahead (column 128) the ceiling boundary is 45° up: row 32, and the peak is ~1.
/// let ceiling = b.view().channel(1).unwrap()[31 * 256 + 128];
/// assert!(ceiling > 0.9 && ceiling <= 1.0);
/// assert!(b.as_slice().iter().all(|&x| (0.0..=1.0).contains(&x)));
/// ```
pub fn draw_boundaries(room: &Room, mut out: FeatureMapMut<'_>, sigma: Sigma) -> Result<(), Error> {
    let outline = Outline::of(room, &out)?;
    let plane_len = out.plane_len();
    for (channel, plane) in out.as_mut_slice().chunks_exact_mut(plane_len).enumerate() {
        outline.draw(room, channel, plane, sigma);
    }
    Ok(())
}

/// What the three planes of a boundary map are drawn from: the room's projected corners and
/// visible wall spans on the map's grid.
pub(crate) struct Outline {
    corners: [ProjectedCorner; MAX_CORNERS],
    corner_count: usize,
    spans: [VisibleSpan; MAX_CORNERS],
    span_count: usize,
    grid: Equirect,
    width: usize,
    height: usize,
}

impl Outline {
    /// Checks that `out` is a 3-channel `W = 2H` map and projects `room` onto its grid.
    pub(crate) fn of(room: &Room, out: &FeatureMapMut<'_>) -> Result<Self, Error> {
        error::channels(Buffer::BoundaryMap, out.channels(), 3)?;
        let grid = out.grid()?;
        let (corners, corner_count) = project(room, grid)?;
        let mut spans = [VisibleSpan::default(); MAX_CORNERS];
        let span_count = room.visible_spans(&mut spans)?;
        Ok(Self {
            corners,
            corner_count,
            spans,
            span_count,
            grid,
            width: out.width(),
            height: out.height(),
        })
    }

    /// Draws boundary channel `channel` (0 wall–wall, 1 ceiling–wall, 2 floor–wall) into `plane`,
    /// which is overwritten.
    pub(crate) fn draw(&self, room: &Room, channel: usize, plane: &mut [f32], sigma: Sigma) {
        self.draw_with(room, channel, plane, sigma, true);
    }

    fn draw_with(&self, room: &Room, channel: usize, plane: &mut [f32], sigma: Sigma, batch: bool) {
        plane.fill(0.0);
        let mut canvas = canvas(plane, self.width, self.height, sigma, batch);
        if channel == 0 {
            for c in self.corners[..self.corner_count]
                .iter()
                .filter(|c| c.visible)
            {
                canvas.segment(c.ceiling, c.floor);
            }
            canvas.flush();
            return;
        }
        let (grid, w) = (self.grid, f64::from(self.grid.width()));
        let point = |span: &VisibleSpan, lon: f64| {
            let (s, c) = math::sin_cos(lon);
            let rho = room.distance_to_wall_line(span.wall, DVec2::new(s, c));
            let (vc, vf) = room.boundary_rows(grid, rho);
            let u = (lon / math::TAU + 0.5) * w;
            if channel == 1 {
                DVec2::new(u, vc)
            } else {
                DVec2::new(u, vf)
            }
        };
        for span in &self.spans[..self.span_count] {
            let steps = math::ceil((span.end - span.start) / math::TAU * w).max(1.0) as usize;
            let dlon = (span.end - span.start) / steps as f64;
            let mut prev = point(span, span.start);
            for k in 1..=steps {
                let lon = if k == steps {
                    span.end
                } else {
                    span.start + k as f64 * dlon
                };
                let next = point(span, lon);
                // Subdivide steep steps so samples stay within 1 px in v as well.
                let sub = math::ceil(math::abs(next.y - prev.y)).clamp(1.0, 256.0) as usize;
                let lon0 = lon - dlon;
                let mut a = prev;
                for m in 1..sub {
                    let b = point(span, lon0 + dlon * m as f64 / sub as f64);
                    canvas.segment(a, b);
                    a = b;
                }
                canvas.segment(a, next);
                prev = next;
            }
        }
        canvas.flush();
    }
}

/// Draws the corner map C of `room` seen from its camera into a 1-channel map: a Gaussian at the
/// ceiling and floor ends of every visible corner (module docs). The map is overwritten.
///
/// # Errors
/// [`Error::Channels`] unless `out` has 1 channel, [`Error::Grid`] unless it is `W = 2H`.
///
/// # Examples
/// ```
/// use pnvs_core::{draw_corners, FeatureMap, Room, Sigma};
/// use glam::DVec2;
/// let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
/// let room = Room::new(&square, -2.0, 2.0).unwrap();
/// let mut c = FeatureMap::zeros(1, 128, 256).unwrap();
/// draw_corners(&room, c.view_mut(), Sigma::new(1.0).unwrap()).unwrap();
/// let peak = c.as_slice().iter().cloned().fold(0.0, f32::max);
/// assert!(peak > 0.6 && peak <= 1.0);
/// ```
pub fn draw_corners(room: &Room, out: FeatureMapMut<'_>, sigma: Sigma) -> Result<(), Error> {
    draw_corners_with(room, out, sigma, true)
}

fn draw_corners_with(
    room: &Room,
    mut out: FeatureMapMut<'_>,
    sigma: Sigma,
    batch: bool,
) -> Result<(), Error> {
    error::channels(Buffer::CornerMap, out.channels(), 1)?;
    let grid = out.grid()?;
    let (width, height) = (out.width(), out.height());
    let (corners, n) = project(room, grid)?;
    let data = out.as_mut_slice();
    data.fill(0.0);
    let mut canvas = canvas(data, width, height, sigma, batch);
    for c in corners[..n].iter().filter(|c| c.visible) {
        canvas.segment(c.ceiling, c.ceiling);
        canvas.segment(c.floor, c.floor);
    }
    canvas.flush();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FeatureMap;

    /// Boxes of every kind: the square, a long thin one, an L-shaped one, seen off centre, on
    /// grids from tiny (narrower than a box) to the networks' size, several σ.
    #[test]
    fn batched_segments_draw_the_same_bits_as_one_by_one() {
        let square = [
            DVec2::new(-2.0, -2.0),
            DVec2::new(2.0, -2.0),
            DVec2::new(2.0, 2.0),
            DVec2::new(-2.0, 2.0),
        ];
        let thin = [
            DVec2::new(-0.4, -6.0),
            DVec2::new(0.7, -6.0),
            DVec2::new(0.7, 3.0),
            DVec2::new(-0.4, 3.0),
        ];
        let l_shape = [
            DVec2::new(-1.3, -2.1),
            DVec2::new(3.2, -2.1),
            DVec2::new(3.2, 0.4),
            DVec2::new(0.9, 0.4),
            DVec2::new(0.9, 2.7),
            DVec2::new(-1.3, 2.7),
        ];
        let rooms = [
            Room::new(&square, -1.6, 1.0).unwrap(),
            Room::new(&thin, -1.2, 1.4).unwrap(),
            Room::new(&l_shape, -1.5, 0.9).unwrap(),
        ];
        let mut checked = 0;
        for room in &rooms {
            for (h, sigma) in [
                (8, 1.0),
                (16, 1.5),
                (64, 3.0),
                (128, 1.5),
                (256, 1.5),
                (128, 12.0),
            ] {
                let sigma = Sigma::new(sigma).unwrap();
                let mut batched = FeatureMap::zeros(3, h, 2 * h).unwrap();
                let mut direct = FeatureMap::zeros(3, h, 2 * h).unwrap();
                let outline = Outline::of(room, &batched.view_mut()).unwrap();
                let plane = h * 2 * h;
                for c in 0..3 {
                    let (a, b) = (
                        &mut batched.as_mut_slice()[c * plane..][..plane],
                        &mut direct.as_mut_slice()[c * plane..][..plane],
                    );
                    outline.draw_with(room, c, a, sigma, true);
                    outline.draw_with(room, c, b, sigma, false);
                }
                let (mut ca, mut cb) = (
                    FeatureMap::zeros(1, h, 2 * h).unwrap(),
                    FeatureMap::zeros(1, h, 2 * h).unwrap(),
                );
                draw_corners_with(room, ca.view_mut(), sigma, true).unwrap();
                draw_corners_with(room, cb.view_mut(), sigma, false).unwrap();
                for (x, y) in batched
                    .as_slice()
                    .iter()
                    .chain(ca.as_slice())
                    .zip(direct.as_slice().iter().chain(cb.as_slice()))
                {
                    assert_eq!(x.to_bits(), y.to_bits(), "h {h}, σ {}", sigma.get());
                }
                checked += batched.as_slice().iter().filter(|&&x| x > 0.0).count();
            }
        }
        assert!(checked > 10_000, "{checked} drawn pixels compared");
    }
}

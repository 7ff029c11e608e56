//! Floor plans: simple polygons on the floor plane, without a camera or heights.

use glam::DVec2;

use super::{MAX_CORNERS, MAX_EXTENT};
use crate::{Error, LayoutFault, math};

/// Smallest accepted floor area, m².
const MIN_AREA: f64 = 1e-6;
/// Smallest accepted wall length and camera clearance, metres.
const MIN_LENGTH: f64 = 1e-9;

/// How near a wall (metres) a point of [`FloorPlan::contains_row`] is asked
/// [`FloorPlan::contains`] itself: far more than its 1 nm, so that rounding in finding the
/// wall's part near the row cannot leave one out.
#[cfg(feature = "alloc")]
const ROW_NEAR_WALL: f64 = 1e-6;

/// A floor plan: a simple polygon of 3 to [`MAX_CORNERS`] corners in polygon order, metres, in
/// any frame of the floor plane. Wall `k` runs from corner `k` to corner `k + 1` (mod N).
///
/// A [`Room`](crate::Room) is a floor plan around its camera between two planes; a floor plan
/// alone is what tests a point against a polygon (the synthetic scenes' furniture placement,
/// the layout IoU) without a camera to put inside it.
///
/// # Examples
/// ```
/// use pnvs_core::{DVec2, FloorPlan};
/// // An L, far from the origin: a plan needs no camera inside.
/// let l = [(10.0, 10.0), (14.0, 10.0), (14.0, 12.0), (12.0, 12.0), (12.0, 14.0), (10.0, 14.0)]
///     .map(|(x, y)| DVec2::new(x, y));
/// let plan = FloorPlan::new(&l).unwrap();
/// assert_eq!(plan.area(), 12.0);
/// assert!(plan.contains(DVec2::new(11.0, 13.0)) && !plan.contains(DVec2::new(13.0, 13.0)));
/// ```
#[derive(Clone, Debug)]
pub struct FloorPlan {
    corners: [DVec2; MAX_CORNERS],
    len: usize,
}

impl PartialEq for FloorPlan {
    fn eq(&self, other: &Self) -> bool {
        self.corners() == other.corners()
    }
}

#[inline]
pub(crate) fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Whether closed segments `ab` and `cd` share a point.
fn segments_touch(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    // Segments whose boxes are apart cannot meet. Checked first: for walls on one line (the two
    // arms' ends of a U-shaped room) the orientations below are rounding noise of any sign.
    if a.x.max(b.x) < c.x.min(d.x)
        || c.x.max(d.x) < a.x.min(b.x)
        || a.y.max(b.y) < c.y.min(d.y)
        || c.y.max(d.y) < a.y.min(b.y)
    {
        return false;
    }
    let orient = |p: DVec2, q: DVec2, r: DVec2| cross(q - p, r - p);
    let on_segment = |p: DVec2, q: DVec2, r: DVec2| {
        r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(c, d, a))
        || (d2 == 0.0 && on_segment(c, d, b))
        || (d3 == 0.0 && on_segment(a, b, c))
        || (d4 == 0.0 && on_segment(a, b, d))
}

/// Distance from `p` to the segment `ab`.
/// Where the wall from `a` to `b` crosses the line at height `y`, if it does (its lower end on
/// or below the line, its upper end above): the even–odd rule of [`FloorPlan::contains`] and
/// [`FloorPlan::contains_row`], one expression for both so that they answer alike.
fn crossing(a: DVec2, b: DVec2, y: f64) -> Option<f64> {
    ((a.y > y) != (b.y > y)).then(|| a.x + (y - a.y) / (b.y - a.y) * (b.x - a.x))
}

fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    (a + ab * t - p).length()
}

impl FloorPlan {
    /// A floor plan from its corners in polygon order (either orientation).
    ///
    /// # Errors
    /// [`Error::Layout`] with [`LayoutFault::WallCount`] for fewer than 3 or more than
    /// [`MAX_CORNERS`] corners, [`LayoutFault::NonFiniteCorner`], [`LayoutFault::TooLarge`] for a
    /// coordinate beyond [`MAX_EXTENT`], [`LayoutFault::DegenerateWall`] for a zero-length wall,
    /// [`LayoutFault::SelfIntersecting`] for walls that cross or fold back, and
    /// [`LayoutFault::ZeroArea`].
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{DVec2, Error, FloorPlan, LayoutFault};
    /// let bow = [(0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0)].map(|(x, y)| DVec2::new(x, y));
    /// assert_eq!(FloorPlan::new(&bow).unwrap_err(),
    ///     Error::Layout(LayoutFault::SelfIntersecting { first: 0, second: 2 }));
    /// ```
    pub fn new(polygon: &[DVec2]) -> Result<Self, Error> {
        let n = polygon.len();
        if !(3..=MAX_CORNERS).contains(&n) {
            return Err(LayoutFault::WallCount { walls: n }.into());
        }
        if let Some(index) = polygon.iter().position(|p| !p.is_finite()) {
            return Err(LayoutFault::NonFiniteCorner { index }.into());
        }
        if polygon.iter().any(|p| p.abs().max_element() > MAX_EXTENT) {
            return Err(LayoutFault::TooLarge.into());
        }
        let mut corners = [DVec2::ZERO; MAX_CORNERS];
        corners[..n].copy_from_slice(polygon);
        let plan = Self { corners, len: n };
        plan.check()?;
        Ok(plan)
    }

    fn check(&self) -> Result<(), Error> {
        let n = self.len;
        for k in 0..n {
            let (a, b) = self.wall(k);
            if (b - a).length() < MIN_LENGTH {
                return Err(LayoutFault::DegenerateWall { wall: k }.into());
            }
            // The next wall must not fold back onto this one.
            let (_, c) = self.wall((k + 1) % n);
            if cross(b - a, c - b) == 0.0 && (b - a).dot(c - b) < 0.0 {
                return Err(LayoutFault::SelfIntersecting {
                    first: k,
                    second: (k + 1) % n,
                }
                .into());
            }
        }
        for first in 0..n {
            for second in first + 2..n {
                if first == 0 && second == n - 1 {
                    continue; // adjacent through the wrap
                }
                let (a, b) = self.wall(first);
                let (c, d) = self.wall(second);
                if segments_touch(a, b, c, d) {
                    return Err(LayoutFault::SelfIntersecting { first, second }.into());
                }
            }
        }
        if math::abs(self.signed_area()) < MIN_AREA {
            return Err(LayoutFault::ZeroArea.into());
        }
        Ok(())
    }

    /// The corners, metres, in polygon order.
    ///
    /// # Examples
    /// ```
    /// let tri = [(0.0, 0.0), (2.0, 0.0), (0.0, 2.0)].map(|(x, y)| glam::DVec2::new(x, y));
    /// assert_eq!(pnvs_core::FloorPlan::new(&tri).unwrap().corners()[1], glam::DVec2::new(2.0, 0.0));
    /// ```
    #[must_use]
    pub fn corners(&self) -> &[DVec2] {
        &self.corners[..self.len]
    }

    /// Number of corners (and walls).
    pub(crate) const fn len(&self) -> usize {
        self.len
    }

    /// Wall `k` as its two corners.
    pub(crate) fn wall(&self, k: usize) -> (DVec2, DVec2) {
        (self.corners[k], self.corners[(k + 1) % self.len])
    }

    /// Signed shoelace area (positive when the corners run counter-clockwise seen from above).
    fn signed_area(&self) -> f64 {
        let mut twice = 0.0;
        for k in 0..self.len {
            let (a, b) = self.wall(k);
            twice += cross(a, b);
        }
        0.5 * twice
    }

    /// Area, m².
    ///
    /// # Examples
    /// ```
    /// let tri = [(0.0, 0.0), (2.0, 0.0), (0.0, 2.0)].map(|(x, y)| glam::DVec2::new(x, y));
    /// assert_eq!(pnvs_core::FloorPlan::new(&tri).unwrap().area(), 2.0);
    /// ```
    #[must_use]
    pub fn area(&self) -> f64 {
        math::abs(self.signed_area())
    }

    /// Whether a point is strictly inside the polygon (and not within 1 nm of a wall). False for
    /// non-finite points.
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::FloorPlan; use glam::DVec2;
    /// # let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
    /// let plan = FloorPlan::new(&square).unwrap();
    /// assert!(plan.contains(DVec2::new(1.9, 0.0)) && !plan.contains(DVec2::new(2.1, 0.0)));
    /// assert!(!plan.contains(DVec2::new(f64::NAN, 0.0)));
    /// ```
    #[must_use]
    pub fn contains(&self, p: DVec2) -> bool {
        if !p.is_finite() {
            return false;
        }
        let mut inside = false;
        for k in 0..self.len {
            let (a, b) = self.wall(k);
            if point_segment_distance(p, a, b) < MIN_LENGTH {
                return false;
            }
            if crossing(a, b, p.y).is_some_and(|x| p.x < x) {
                inside = !inside;
            }
        }
        inside
    }

    /// [`FloorPlan::contains`] of the points `(x0 + (i + ½)·step, y)` into `inside[i]`, the same
    /// answers at a fraction of the cost: the row's wall crossings are found once and each point
    /// counts those to its right, as `contains` does for one point. A point within
    /// [`ROW_NEAR_WALL`] of a wall is asked `contains` itself, for its 1 nm rule.
    #[cfg(feature = "alloc")]
    pub(crate) fn contains_row(&self, y: f64, x0: f64, step: f64, inside: &mut [bool]) {
        // At most one crossing per wall; the plan has at most MAX_CORNERS walls.
        let mut crossings = [0.0f64; MAX_CORNERS];
        let mut count = 0;
        // Where a point may lie within ROW_NEAR_WALL of a wall: the x-extents of each wall's
        // part in the strip |y' − y| ≤ ROW_NEAR_WALL, widened by as much.
        let mut near = [(0.0f64, 0.0f64); MAX_CORNERS];
        let mut near_count = 0;
        for k in 0..self.len {
            let (a, b) = self.wall(k);
            if let Some(x) = crossing(a, b, y) {
                crossings[count] = x;
                count += 1;
            }
            let (lo, hi) = (y - ROW_NEAR_WALL, y + ROW_NEAR_WALL);
            if a.y.max(b.y) < lo || a.y.min(b.y) > hi {
                continue;
            }
            let dy = b.y - a.y;
            let (t0, t1) = if math::abs(dy) < f64::EPSILON {
                (0.0, 1.0)
            } else {
                let (u, v) = ((lo - a.y) / dy, (hi - a.y) / dy);
                (u.min(v).max(0.0), u.max(v).min(1.0))
            };
            let (xa, xb) = (a.x + (b.x - a.x) * t0, a.x + (b.x - a.x) * t1);
            near[near_count] = (xa.min(xb) - ROW_NEAR_WALL, xa.max(xb) + ROW_NEAR_WALL);
            near_count += 1;
        }
        // The points must move right for the crossings to be passed in order; a step that is
        // not positive (or NaN) asks each point.
        if step.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
            for (i, out) in inside.iter_mut().enumerate() {
                *out = self.contains(DVec2::new(x0 + (i as f64 + 0.5) * step, y));
            }
            return;
        }
        let crossings = &mut crossings[..count];
        crossings.sort_unstable_by(f64::total_cmp);
        let near = &near[..near_count];
        // The crossings strictly right of the point, as the points move right.
        let mut passed = 0;
        for (i, out) in inside.iter_mut().enumerate() {
            let x = x0 + (i as f64 + 0.5) * step;
            if !x.is_finite() || !y.is_finite() {
                *out = false;
                continue;
            }
            if near.iter().any(|&(l, h)| (l..=h).contains(&x)) {
                *out = self.contains(DVec2::new(x, y));
                continue;
            }
            while passed < crossings.len() && crossings[passed] <= x {
                passed += 1;
            }
            *out = (crossings.len() - passed) % 2 == 1;
        }
    }

    /// Distance from a point to the nearest wall, metres.
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::FloorPlan; use glam::DVec2;
    /// # let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
    /// let plan = FloorPlan::new(&square).unwrap();
    /// assert_eq!(plan.wall_distance(DVec2::new(1.5, 0.0)), 0.5);
    /// ```
    #[must_use]
    pub fn wall_distance(&self, p: DVec2) -> f64 {
        (0..self.len)
            .map(|k| {
                let (a, b) = self.wall(k);
                point_segment_distance(p, a, b)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The corners' bounding box, `(min, max)`.
    ///
    /// # Examples
    /// ```
    /// let tri = [(0.0, -1.0), (2.0, 0.0), (0.0, 2.0)].map(|(x, y)| glam::DVec2::new(x, y));
    /// let (lo, hi) = pnvs_core::FloorPlan::new(&tri).unwrap().bounds();
    /// assert_eq!((lo, hi), (glam::DVec2::new(0.0, -1.0), glam::DVec2::new(2.0, 2.0)));
    /// ```
    #[must_use]
    pub fn bounds(&self) -> (DVec2, DVec2) {
        self.corners().iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
    }

    /// The same polygon shifted by `d` (no revalidation: a shift keeps it simple; callers keep
    /// the extent, as [`Room::moved`](crate::Room::moved) does by staying inside).
    pub(crate) fn translated(&self, d: DVec2) -> Self {
        let mut plan = self.clone();
        for c in &mut plan.corners[..plan.len] {
            *c += d;
        }
        plan
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;

    /// `contains_row` against `contains` point by point, on plans whose walls run through the
    /// rows' points exactly (a square on the grid), turned ones, and star-shaped ones drawn
    /// from a fixed sequence.
    #[test]
    fn a_row_answers_as_its_points_do() {
        let p = DVec2::new;
        let mut plans = vec![
            vec![p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)],
            vec![
                p(-1.0, -1.5),
                p(3.0, -1.5),
                p(3.0, 1.0),
                p(1.0, 1.0),
                p(1.0, 3.5),
                p(-1.0, 3.5),
            ],
        ];
        let mut seed = 12_345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for turn in [0.1, 0.5, core::f64::consts::FRAC_PI_4] {
            let r = DVec2::from_angle(turn);
            plans.push(plans[1].iter().map(|&c| r.rotate(c)).collect());
        }
        for n in [5, 9, 12] {
            plans.push(
                (0..n)
                    .map(|k| {
                        let a = core::f64::consts::TAU * (k as f64 + 0.3 * next()) / n as f64;
                        DVec2::from_angle(a) * (1.0 + 2.0 * next())
                    })
                    .collect(),
            );
        }
        let mut checked = 0;
        for corners in &plans {
            let plan = FloorPlan::new(corners).unwrap();
            let (lo, hi) = plan.bounds();
            // Grids of several sizes and margins (points on the walls are asked below).
            for (n, pad) in [(8, 0.25), (10, 0.25), (37, 0.0), (64, 0.1)] {
                let (lo, hi) = (lo - DVec2::splat(pad), hi + DVec2::splat(pad));
                let step = (hi - lo) / n as f64;
                let mut row = vec![false; n];
                for j in 0..n {
                    let y = lo.y + (j as f64 + 0.5) * step.y;
                    plan.contains_row(y, lo.x, step.x, &mut row);
                    for (i, &inside) in row.iter().enumerate() {
                        let x = lo.x + (i as f64 + 0.5) * step.x;
                        assert_eq!(
                            inside,
                            plan.contains(DVec2::new(x, y)),
                            "{corners:?} {n} ({x}, {y})"
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 10_000, "{checked}");
        // Points on the square's walls are outside, as `contains` says: a row along its top
        // wall, and a row whose ends lie on its side walls (x = −1 and 1).
        let square = FloorPlan::new(&plans[0]).unwrap();
        let mut row = vec![true; 5];
        square.contains_row(1.0, -1.5, 0.5, &mut row);
        assert_eq!(row, [false; 5]);
        square.contains_row(0.0, -1.5, 0.5, &mut row);
        assert_eq!(row, [false, true, true, true, true]);
        square.contains_row(0.0, -1.25, 0.5, &mut row);
        assert_eq!(row, [false, true, true, true, false]);
    }
}

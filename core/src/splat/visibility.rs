//! Which target pixels the source camera sees: the split of a view into what a method must
//! reproduce and what it must invent.

use super::tiles::floor_i32;
use super::*;

/// The relative depth tolerance of [`seen_by_source`] that `pnvs eval` uses.
pub const SEEN_TOLERANCE: f64 = 0.03;

/// Which pixels of a target view the source camera sees, for two depth maps on one grid: each
/// target pixel's surface point (its centre ray at `target_depth`, metres) moved into the source
/// camera (the target camera sits at `translation` in the source frame) is seen when one of the
/// four source pixel centres around where it lands is no nearer than the point by more than
/// `tolerance` (relative). The rest is disoccluded — what a view synthesis method must invent.
/// Target pixels without a depth reading (not finite or `≤ 0`) and points at the source camera
/// are not seen. Returns how many are.
///
/// # Errors
/// [`Error::BufferLength`] unless both depths and `out` have one entry per pixel of `grid`,
/// [`Error::OutOfRange`] ([`Param::SeenTolerance`]) unless `0 ≤ tolerance < 1`,
/// [`Error::NonFinite`] for a non-finite translation.
///
/// # Examples
/// ```
/// use pnvs_core::{Equirect, splat::seen_by_source};
/// let grid = Equirect::new(64, 32).unwrap();
/// let depth = vec![2.0f32; grid.pixels()];
/// let mut seen = vec![false; grid.pixels()];
/// // An unmoved camera sees everything.
/// let n = seen_by_source(&depth, grid, &depth, glam::DVec3::ZERO, 0.03, &mut seen).unwrap();
/// assert_eq!(n, grid.pixels());
/// assert!(seen_by_source(&depth, grid, &depth[1..], glam::DVec3::ZERO, 0.03, &mut seen).is_err());
/// assert!(seen_by_source(&depth, grid, &depth, glam::DVec3::ZERO, 1.0, &mut seen).is_err());
/// ```
pub fn seen_by_source(
    source_depth: &[f32],
    grid: crate::Equirect,
    target_depth: &[f32],
    translation: DVec3,
    tolerance: f64,
    out: &mut [bool],
) -> Result<usize, Error> {
    let pixels = grid.pixels();
    error::length(Buffer::SourceDepth, source_depth.len(), pixels)?;
    error::length(Buffer::TargetDepth, target_depth.len(), pixels)?;
    error::length(Buffer::Visibility, out.len(), pixels)?;
    if !(0.0..1.0).contains(&tolerance) {
        return Err(Error::OutOfRange(Param::SeenTolerance));
    }
    let back = Warp::new(grid, grid, -translation)?;
    let (w, h) = (grid.width() as i64, grid.height() as i64);
    let depth_at =
        |i: i64, j: i64| source_depth[(j.clamp(0, h - 1) * w + i.rem_euclid(w)) as usize];
    let mut count = 0;
    for (k, (seen, &d)) in out.iter_mut().zip(target_depth).enumerate() {
        let centre = glam::DVec2::new((k as i64 % w) as f64 + 0.5, (k as i64 / w) as f64 + 0.5);
        *seen = back.map(centre, f64::from(d)).is_some_and(|hit| {
            // The four source pixel centres around where the point lands.
            let (i, j) = (
                i64::from(floor_i32(hit.uv.x - 0.5)),
                i64::from(floor_i32(hit.uv.y - 0.5)),
            );
            let nearest_allowed = hit.distance * (1.0 - tolerance);
            [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)]
                .iter()
                .any(|&(a, b)| f64::from(depth_at(a, b)) >= nearest_allowed)
        });
        count += usize::from(*seen);
    }
    Ok(count)
}

//! How close an estimated layout is to the true one: floor-plan and room IoU, corner errors.
//! Both rooms are in the same camera frame (the source camera's).

use alloc::vec::Vec;

use glam::DVec2;

use crate::error::Param;
use crate::{Equirect, Error, ProjectedCorner, Room, math};

/// Floor-plan (2D) and room (3D) intersection over union of two rooms in the same camera frame,
/// by sampling a `resolution × resolution` grid over their joint bounding box (error about
/// `1/resolution` of the box per side). The 3D IoU uses the common floor-to-ceiling extents.
///
/// # Errors
/// [`Error::OutOfRange`] for a resolution outside `[8, 4096]`.
///
/// # Examples
/// ```
/// use pnvs_core::{layout_metrics::layout_iou, Room};
/// use glam::DVec2;
/// let a = Room::new(&[DVec2::new(-1.0, -1.0), DVec2::new(1.0, -1.0), DVec2::new(1.0, 1.0), DVec2::new(-1.0, 1.0)], -1.5, 1.0).unwrap();
/// let b = Room::new(&[DVec2::new(-1.0, -1.0), DVec2::new(3.0, -1.0), DVec2::new(3.0, 1.0), DVec2::new(-1.0, 1.0)], -1.5, 1.0).unwrap();
/// let (iou2, iou3) = layout_iou(&a, &b, 400).unwrap();
/// assert!(layout_iou(&a, &b, 0).is_err());
/// assert!((iou2 - 0.5).abs() < 0.01 && (iou3 - 0.5).abs() < 0.01);
/// ```
pub fn layout_iou(a: &Room, b: &Room, resolution: usize) -> Result<(f64, f64), Error> {
    if !(8..=4096).contains(&resolution) {
        return Err(Error::OutOfRange(Param::Resolution));
    }
    let n = resolution;
    let ((alo, ahi), (blo, bhi)) = (a.plan().bounds(), b.plan().bounds());
    let (lo, hi) = (alo.min(blo), ahi.max(bhi));
    let step = (hi - lo) / n as f64;
    let (mut both, mut either, mut in_a, mut in_b) = (0usize, 0usize, 0usize, 0usize);
    let (mut row_a, mut row_b) = (alloc::vec![false; n], alloc::vec![false; n]);
    for j in 0..n {
        let y = lo.y + (j as f64 + 0.5) * step.y;
        a.plan().contains_row(y, lo.x, step.x, &mut row_a);
        b.plan().contains_row(y, lo.x, step.x, &mut row_b);
        for (&ia, &ib) in row_a.iter().zip(&row_b) {
            both += usize::from(ia && ib);
            either += usize::from(ia || ib);
            in_a += usize::from(ia);
            in_b += usize::from(ib);
        }
    }
    if either == 0 {
        // Rooms have positive area; only a grid coarser than both rooms sees neither.
        return Ok((0.0, 0.0));
    }
    let iou2 = both as f64 / either as f64;
    let (ha, hb) = (a.ceiling_z() - a.floor_z(), b.ceiling_z() - b.floor_z());
    let overlap = (a.ceiling_z().min(b.ceiling_z()) - a.floor_z().max(b.floor_z())).max(0.0);
    let inter = both as f64 * overlap;
    let union = in_a as f64 * ha + in_b as f64 * hb - inter;
    Ok((iou2, if union > 0.0 { inter / union } else { 0.0 }))
}

/// For each of `truth`'s visible corner points (ceiling and floor, in `grid` pixels), the distance
/// to the nearest corner point of `estimate` (columns compared around the seam), pixels.
///
/// # Errors
/// None in practice: the projection buffers are sized from the rooms; a failure of
/// [`Room::project_corners`] would be returned as it is.
///
/// # Examples
/// ```
/// use pnvs_core::{layout_metrics::corner_errors, Equirect, Room};
/// use glam::DVec2;
/// let a = Room::new(&[DVec2::new(-1.0, -1.0), DVec2::new(1.0, -1.0), DVec2::new(1.0, 1.0), DVec2::new(-1.0, 1.0)], -1.5, 1.0).unwrap();
/// let errors = corner_errors(&a, &a, Equirect::new(512, 256).unwrap()).unwrap();
/// assert_eq!(errors.len(), 8);
/// assert!(errors.iter().all(|&e| e < 1e-9));
/// ```
pub fn corner_errors(truth: &Room, estimate: &Room, grid: Equirect) -> Result<Vec<f64>, Error> {
    let project = |r: &Room| -> Result<Vec<ProjectedCorner>, Error> {
        let mut out = alloc::vec![ProjectedCorner::default(); r.corners().len()];
        r.project_corners(grid, &mut out)?;
        Ok(out)
    };
    let (t, e) = (project(truth)?, project(estimate)?);
    let w = f64::from(grid.width());
    let dist = |p: DVec2, q: DVec2| {
        let du = math::rem_euclid(p.x - q.x, w);
        DVec2::new(du.min(w - du), p.y - q.y).length()
    };
    let mut out = Vec::new();
    for c in t.iter().filter(|c| c.visible) {
        for (p, pick) in [(c.ceiling, 0), (c.floor, 1)] {
            let best = e
                .iter()
                .map(|q| dist(p, if pick == 0 { q.ceiling } else { q.floor }))
                .fold(f64::INFINITY, f64::min);
            out.push(best);
        }
    }
    Ok(out)
}

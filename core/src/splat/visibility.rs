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

/// The default relative depth tolerance of [`fill_from_source`]: a source reading up to 5 %
/// nearer than the looked-up point still counts as seeing it (the rule by which the evaluation
/// calls a pixel an object in front of the room).
pub const FILL_TOLERANCE: f64 = 0.05;

/// Fills holes of a forward splat by looking back into the source along a known surface: each
/// hole pixel of the target view (`holes[k]`, on `image`'s grid) is taken to see the surface at
/// `surface[k]` metres along its centre ray (the room's layout depth from the moved camera),
/// that point is moved into the source camera (the target camera sits at `translation` in the
/// source frame), and where the source sees it — of the four source pixel centres around where
/// it lands, those no nearer than the point by more than `tolerance` (relative) and with finite
/// features within [`MAX_FEATURE`](crate::MAX_FEATURE) — the pixel gets their colours,
/// bilinearly weighted over the ones that see it, and stops being a hole.
///
/// Why: a forward splat leaves holes where the target view samples a surface more densely than
/// the source did, not only where the source did not see: around the target's zenith and nadir
/// after a horizontal move, every source point of the ceiling near it lands in a row the target
/// stretches round the whole panorama. Those holes are seen surface, and the room says where.
/// Holes the source does not see (behind an object, whose source reading is nearer) stay holes.
/// `source` and `image` may have different sizes (a 2× upsampled source).
///
/// Returns how many pixels were filled.
///
/// # Errors
/// [`Error::Channels`] unless `image` has `source`'s channels, [`Error::BufferLength`] unless
/// `source_depth` has one entry per source pixel and `surface` and `holes` one per target pixel,
/// [`Error::OutOfRange`] ([`Param::SeenTolerance`]) unless `0 ≤ tolerance < 1`,
/// [`Error::NonFinite`] for a non-finite translation, [`Error::Grid`] for maps that are not
/// panoramas.
///
/// # Examples
/// ```
/// use pnvs_core::{FeatureMapMut, FeatureMapRef, splat::fill_from_source};
/// // A source that sees a surface 2 m away all round, coloured by column.
/// let (w, h) = (16, 8);
/// let colour: Vec<f32> = (0..w * h).map(|k| (k % w) as f32).collect();
/// let source = FeatureMapRef::from_slice(&colour, 1, h, w).unwrap();
/// let depth = vec![2.0f32; w * h];
/// // An unmoved camera with every pixel a hole gets the source back.
/// let mut out = vec![0.0f32; w * h];
/// let mut holes = vec![true; w * h];
/// let image = FeatureMapMut::from_slice(&mut out, 1, h, w).unwrap();
/// let n = fill_from_source(source, &depth, &depth, glam::DVec3::ZERO, 0.05, image, &mut holes);
/// assert_eq!(n.unwrap(), w * h);
/// assert!(out.iter().zip(&colour).all(|(a, b)| (a - b).abs() < 1e-4) && !holes.contains(&true));
/// // A surface 3 m away where the source reads 2 m is hidden behind what the source sees.
/// let far = vec![3.0f32; w * h];
/// let mut holes = vec![true; w * h];
/// let image = FeatureMapMut::from_slice(&mut out, 1, h, w).unwrap();
/// let n = fill_from_source(source, &depth, &far, glam::DVec3::ZERO, 0.05, image, &mut holes);
/// assert_eq!(n.unwrap(), 0);
/// ```
pub fn fill_from_source(
    source: FeatureMapRef<'_>,
    source_depth: &[f32],
    surface: &[f32],
    translation: DVec3,
    tolerance: f64,
    mut image: FeatureMapMut<'_>,
    holes: &mut [bool],
) -> Result<usize, Error> {
    let (sgrid, tgrid) = (source.grid()?, image.grid()?);
    error::channels(Buffer::FeatureMap, image.channels(), source.channels())?;
    error::length(Buffer::SourceDepth, source_depth.len(), sgrid.pixels())?;
    error::length(Buffer::TargetDepth, surface.len(), tgrid.pixels())?;
    error::length(Buffer::HoleMask, holes.len(), tgrid.pixels())?;
    if !(0.0..1.0).contains(&tolerance) {
        return Err(Error::OutOfRange(Param::SeenTolerance));
    }
    let back = Warp::new(tgrid, sgrid, -translation)?;
    let (sw, sh) = (sgrid.width() as i64, sgrid.height() as i64);
    let (tw, plane, splane) = (tgrid.width() as usize, tgrid.pixels(), sgrid.pixels());
    let index = |i: i64, j: i64| (j.clamp(0, sh - 1) * sw + i.rem_euclid(sw)) as usize;
    let colours = source.as_slice();
    let channels = source.channels();
    let out = image.as_mut_slice();
    let mut filled = 0;
    for (k, hole) in holes.iter_mut().enumerate() {
        if !*hole {
            continue;
        }
        let centre = glam::DVec2::new((k % tw) as f64 + 0.5, (k / tw) as f64 + 0.5);
        let Some(hit) = back.map(centre, f64::from(surface[k])) else {
            continue;
        };
        let (x, y) = (hit.uv.x - 0.5, hit.uv.y - 0.5);
        let (i, j) = (i64::from(floor_i32(x)), i64::from(floor_i32(y)));
        let (fx, fy) = (x - i as f64, y - j as f64);
        let nearest_allowed = hit.distance * (1.0 - tolerance);
        // The taps that see the point (only those are read: another's feature may be NaN).
        let mut taps = [(0usize, 0.0f64); 4];
        let (mut n, mut total) = (0, 0.0);
        for (a, b, weight) in [
            (i, j, (1.0 - fx) * (1.0 - fy)),
            (i + 1, j, fx * (1.0 - fy)),
            (i, j + 1, (1.0 - fx) * fy),
            (i + 1, j + 1, fx * fy),
        ] {
            let s = index(a, b);
            // A pixel the splat would skip (a feature not finite or over `MAX_FEATURE`) lends
            // nothing here either.
            let usable = (0..channels).all(|c| {
                let x = colours[c * splane + s];
                x.is_finite() && x.abs() <= crate::MAX_FEATURE
            });
            if usable && f64::from(source_depth[s]) >= nearest_allowed {
                taps[n] = (s, weight);
                n += 1;
                total += weight;
            }
        }
        // A point seen only through a tap of vanishing weight is as good as unseen.
        if total < 1e-3 {
            continue;
        }
        for c in 0..channels {
            let value: f64 = taps[..n]
                .iter()
                .map(|&(s, weight)| weight * f64::from(colours[c * splane + s]))
                .sum();
            out[c * plane + k] = (value / total) as f32;
        }
        *hole = false;
        filled += 1;
    }
    Ok(filled)
}

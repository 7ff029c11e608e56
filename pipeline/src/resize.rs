//! Resampling panoramas between the sizes the pipeline works at: the input, the networks' grid,
//! the preview and the full-resolution output.
//!
//! - Down: [`pnvs_core::downsample_area`] (area averages, the block mean for whole factors).
//! - Up, colour: bilinear between pixel centres, wrapping across the seam and clamped at the
//!   poles ([`upsample_bilinear`]).
//! - Up, depth: the same bilinear where the four readings lie on one surface, the nearest
//!   reading across a depth edge ([`upsample_depth`]): interpolating across an object's silhouette
//!   would invent points floating between the object and the wall behind it, which splat as a
//!   smeared fringe.

use pnvs_core::{FeatureMap, FeatureMapMut, FeatureMapRef, downsample_area};

use crate::PipelineError;

/// Relative spread of four depth readings above which [`upsample_depth`] takes the nearest one.
pub const DEPTH_EDGE: f32 = 0.05;

/// Source coordinate of a destination pixel centre: `(i + ½)·s/d − ½`.
fn centre(i: usize, scale: f64) -> f64 {
    (i as f64 + 0.5) * scale - 0.5
}

/// The two source columns (wrapped) and the weight of the second, per destination column.
fn columns(src_w: usize, dst_w: usize) -> Vec<(usize, usize, f32)> {
    let scale = src_w as f64 / dst_w as f64;
    (0..dst_w)
        .map(|i| {
            let x = centre(i, scale);
            let x0 = x.floor();
            let left = (x0 as i64).rem_euclid(src_w as i64) as usize;
            ((left), (left + 1) % src_w, (x - x0) as f32)
        })
        .collect()
}

/// The two source rows (clamped) and the weight of the second, per destination row.
fn rows(src_h: usize, dst_h: usize) -> Vec<(usize, usize, f32)> {
    let scale = src_h as f64 / dst_h as f64;
    (0..dst_h)
        .map(|j| {
            let y = centre(j, scale).clamp(0.0, (src_h - 1) as f64);
            let y0 = y.floor();
            let top = y0 as usize;
            (top, (top + 1).min(src_h - 1), (y - y0) as f32)
        })
        .collect()
}

fn check_up(src: &FeatureMapRef<'_>, dst: &FeatureMapMut<'_>) -> Result<(), PipelineError> {
    if src.channels() != dst.channels()
        || dst.height() < src.height()
        || dst.width() < src.width()
        || src.height() == 0
        || src.width() == 0
    {
        return Err(PipelineError::Input(format!(
            "cannot upsample {}×{}×{} to {}×{}×{}",
            src.channels(),
            src.height(),
            src.width(),
            dst.channels(),
            dst.height(),
            dst.width()
        )));
    }
    Ok(())
}

fn bilinear(taps: [f32; 4], fx: f32, fy: f32) -> f32 {
    let t = taps[0] + fx * (taps[1] - taps[0]);
    let b = taps[2] + fx * (taps[3] - taps[2]);
    t + fy * (b - t)
}

/// Writes `f(taps, fx, fy)` for every pixel of the larger `dst` plane: the four `src` readings
/// around its centre (top-left, top-right, bottom-left, bottom-right; columns wrap, rows clamp)
/// and the bilinear weights of the right and bottom ones.
fn upsample_plane(
    src: &[f32],
    (sh, sw): (usize, usize),
    dst: &mut [f32],
    (dh, dw): (usize, usize),
    f: impl Fn([f32; 4], f32, f32) -> f32,
) {
    let cols = columns(sw, dw);
    for (&(r0, r1, fy), out) in rows(sh, dh).iter().zip(dst.chunks_exact_mut(dw)) {
        let (top, bottom) = (&src[r0 * sw..(r0 + 1) * sw], &src[r1 * sw..(r1 + 1) * sw]);
        for (&(c0, c1, fx), o) in cols.iter().zip(out) {
            *o = f([top[c0], top[c1], bottom[c0], bottom[c1]], fx, fy);
        }
    }
}

/// Bilinear upsampling of an equirectangular map (module docs).
///
/// # Errors
/// [`PipelineError::Input`] when the channels differ, `src` is empty or `dst` is smaller.
///
/// # Examples
/// ```
/// use pnvs_core::{FeatureMap, FeatureMapRef};
/// let src = [0.0f32, 1.0];
/// let mut dst = FeatureMap::zeros(1, 2, 4).unwrap();
/// pnvs_pipeline::resize::upsample_bilinear(FeatureMapRef::from_slice(&src, 1, 1, 2).unwrap(), dst.view_mut()).unwrap();
/// // Centres at 0.25 and 0.75 of a source pixel; the seam wraps column 0 onto column 1.
/// assert_eq!(&dst.as_slice()[..4], &[0.25, 0.25, 0.75, 0.75]);
/// ```
pub fn upsample_bilinear(
    src: FeatureMapRef<'_>,
    mut dst: FeatureMapMut<'_>,
) -> Result<(), PipelineError> {
    check_up(&src, &dst)?;
    let (from, to) = ((src.height(), src.width()), (dst.height(), dst.width()));
    let (src_plane, dst_plane) = (src.plane_len(), dst.plane_len());
    for (s, d) in src
        .as_slice()
        .chunks_exact(src_plane)
        .zip(dst.as_mut_slice().chunks_exact_mut(dst_plane))
    {
        upsample_plane(s, from, d, to, bilinear);
    }
    Ok(())
}

/// Edge-aware upsampling of a distance map (module docs): bilinear where the four readings are
/// within [`DEPTH_EDGE`] of each other, else the nearest of them.
///
/// # Errors
/// As [`upsample_bilinear`], and for more than one channel.
///
/// # Examples
/// ```
/// use pnvs_core::{FeatureMap, FeatureMapRef};
/// // A wall at 3 m behind an object at 1 m: no reading in between is invented.
/// let src = [1.0f32, 3.0, 1.0, 3.0];
/// let mut dst = FeatureMap::zeros(1, 4, 8).unwrap();
/// pnvs_pipeline::resize::upsample_depth(FeatureMapRef::from_slice(&src, 1, 2, 2).unwrap(), dst.view_mut()).unwrap();
/// assert!(dst.as_slice().iter().all(|&d| d == 1.0 || d == 3.0));
/// let smooth = [2.0f32, 2.04, 2.0, 2.04];
/// pnvs_pipeline::resize::upsample_depth(FeatureMapRef::from_slice(&smooth, 1, 2, 2).unwrap(), dst.view_mut()).unwrap();
/// assert!(dst.as_slice().iter().any(|&d| d > 2.0 && d < 2.04));
/// ```
pub fn upsample_depth(
    src: FeatureMapRef<'_>,
    mut dst: FeatureMapMut<'_>,
) -> Result<(), PipelineError> {
    check_up(&src, &dst)?;
    if src.channels() != 1 {
        return Err(PipelineError::Input(format!(
            "a distance map has one channel, not {}",
            src.channels()
        )));
    }
    let (from, to) = ((src.height(), src.width()), (dst.height(), dst.width()));
    upsample_plane(
        src.as_slice(),
        from,
        dst.as_mut_slice(),
        to,
        |taps, fx, fy| {
            let (lo, hi) = taps
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &d| {
                    (lo.min(d), hi.max(d))
                });
            if hi - lo <= DEPTH_EDGE * lo {
                bilinear(taps, fx, fy)
            } else {
                taps[usize::from(fx >= 0.5) + 2 * usize::from(fy >= 0.5)]
            }
        },
    );
    Ok(())
}

/// A `C × height × 2·height` copy of a map: area averages when smaller, bilinear when larger,
/// a copy when equal.
///
/// # Errors
/// [`PipelineError::Input`] for a map that is empty or not 2:1, or a zero height.
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMap;
/// let map = FeatureMap::from_vec((0..32).map(|x| x as f32).collect(), 1, 4, 8).unwrap();
/// assert_eq!(pnvs_pipeline::resize::fit(&map, 2).unwrap().height(), 2);
/// assert_eq!(pnvs_pipeline::resize::fit(&map, 8).unwrap().width(), 16);
/// assert!(pnvs_pipeline::resize::fit(&map, 0).is_err());
/// ```
pub fn fit(map: &FeatureMap, height: usize) -> Result<FeatureMap, PipelineError> {
    let (h, w) = (map.height(), map.width());
    if h == 0 || w != 2 * h || height == 0 {
        return Err(PipelineError::Input(format!(
            "cannot resample a {w}×{h} map to {}×{height}",
            2 * height
        )));
    }
    if height == h {
        return Ok(map.clone());
    }
    let mut out = FeatureMap::zeros(map.channels(), height, 2 * height)?;
    if height < h {
        downsample_area(map.view(), out.view_mut())?;
    } else {
        upsample_bilinear(map.view(), out.view_mut())?;
    }
    Ok(out)
}

/// A distance map at `height × 2·height`: the lower median of valid readings when smaller
/// ([`pnvs_core::downsample_depth`], whole factors) or area averages otherwise, [`upsample_depth`]
/// when larger.
///
/// # Errors
/// As [`fit`].
pub fn fit_depth(map: &FeatureMap, height: usize) -> Result<FeatureMap, PipelineError> {
    let h = map.height();
    if height > h && h > 0 && map.width() == 2 * h {
        let mut out = FeatureMap::zeros(1, height, 2 * height)?;
        upsample_depth(map.view(), out.view_mut())?;
        return Ok(out);
    }
    if height > 0 && height < h && h % height == 0 {
        let mut out = FeatureMap::zeros(1, height, 2 * height)?;
        if pnvs_core::downsample_depth(map.view(), out.view_mut()).is_ok() {
            return Ok(out);
        }
    }
    fit(map, height)
}

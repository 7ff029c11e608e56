//! Resampling panoramas: the one home of every change of size, used by the pipeline, the
//! evaluation, the dataset tools and (held to it by golden files) the training code.
//!
//! Down, one rule per kind of data:
//!
//! - **Colour, features, maps** — [`downsample_area`]: each target pixel is the mean of the source
//!   over the target pixel's footprint, source pixels weighted by the area they share with it
//!   (area averaging, as a camera's larger pixels would integrate the light). Any size to any
//!   smaller size; for a whole factor `f` in both directions it is exactly the `f × f` block mean.
//! - **Depth** — [`downsample_depth`]: each target pixel is the *lower median* of the valid
//!   readings (finite and positive; 0 = no reading, as on disk) of its `f × f` block, whole `f`
//!   only, 0 when the block has none. Why the median and not the mean or the minimum: a block that
//!   straddles an occlusion edge holds two surfaces; their mean is a point on neither, floating in
//!   the air between them (every object edge would splat a halo of such points), while the
//!   minimum always takes the nearer surface, which biases depth towards the camera (and the
//!   AbsRel of a network trained on it) and fattens every foreground object by up to a block. The
//!   median is a reading of the surface that covers most of the block — the one whose colour
//!   dominates the block mean — and on a smooth surface it is the block's centre value up to the
//!   curvature. The lower median (the `⌈n/2⌉`-th smallest of `n`) keeps it an actual reading for
//!   even counts.

//!
//! Up (with `alloc` where noted):
//!
//! - [`upsample_nearest_2x`]: each pixel becomes a 2 × 2 block (the paper's upsampling of the
//!   features and depth before the splat), allocation-free.
//! - Colour, with `alloc`: [`upsample_bilinear`], bilinear between pixel centres, wrapping across
//!   the seam and clamped at the poles.
//! - Depth, with `alloc`: [`upsample_depth`], the same bilinear where the four readings lie on one
//!   surface, the nearest reading across a depth edge: interpolating across an object's
//!   silhouette would invent points floating between the object and the wall behind it, which
//!   splat as a smeared fringe.
//! - [`fit`] and [`fit_depth`] (`alloc`) bring a map to any `2h × h` size with these rules.

use crate::error::{self, Buffer, Error, Param};
use crate::math;
#[cfg(feature = "alloc")]
use crate::{Equirect, FeatureMap};
use crate::{FeatureMapMut, FeatureMapRef};
#[cfg(feature = "alloc")]
use alloc::{vec, vec::Vec};

/// Largest whole factor [`downsample_depth`] accepts (a block's readings are sorted on the stack).
pub const MAX_DEPTH_FACTOR: usize = 16;

/// Area-averages `src` into the smaller `dst` (module docs). Channels and rows are independent;
/// the equirectangular seam needs no care, since target pixel edges at `u = 0` and `u = W` are
/// source edges too.
///
/// # Errors
/// [`Error::Channels`] unless both have the same channels, [`Error::OutOfRange`] with
/// [`Param::Factor`] when `dst` is larger than `src` in either direction.
///
/// # Examples
/// ```
/// use pnvs_core::{downsample_area, FeatureMap, FeatureMapRef};
/// // 4×2 → 2×1: whole factor 2, the block means.
/// let src = [1.0f32, 3.0, 5.0, 7.0, 1.0, 3.0, 5.0, 7.0];
/// let mut dst = FeatureMap::zeros(1, 1, 2).unwrap();
/// downsample_area(FeatureMapRef::from_slice(&src, 1, 2, 4).unwrap(), dst.view_mut()).unwrap();
/// assert_eq!(dst.as_slice(), &[2.0, 6.0]);
/// // 3 columns → 2: the middle column is shared half and half.
/// let src = [0.0f32, 3.0, 6.0];
/// let mut dst = FeatureMap::zeros(1, 1, 2).unwrap();
/// downsample_area(FeatureMapRef::from_slice(&src, 1, 1, 3).unwrap(), dst.view_mut()).unwrap();
/// assert_eq!(dst.as_slice(), &[1.0, 5.0]);
/// ```
pub fn downsample_area(src: FeatureMapRef<'_>, mut dst: FeatureMapMut<'_>) -> Result<(), Error> {
    error::channels(Buffer::Downsampled, dst.channels(), src.channels())?;
    let (sh, sw) = (src.height(), src.width());
    let (h, w) = (dst.height(), dst.width());
    if h > sh || w > sw {
        return Err(Error::OutOfRange(Param::Factor));
    }
    let (planes, plane_len) = (src.as_slice(), src.plane_len());
    let out_len = dst.plane_len();
    let out = dst.as_mut_slice();
    if sh % h == 0 && sw % w == 0 && sh / h == sw / w {
        let f = sh / h;
        let scale = 1.0 / (f * f) as f32;
        for (plane, out) in planes
            .chunks_exact(plane_len)
            .zip(out.chunks_exact_mut(out_len))
        {
            for j in 0..h {
                for i in 0..w {
                    let mut sum = 0.0;
                    for y in 0..f {
                        sum += plane[(j * f + y) * sw + i * f..][..f].iter().sum::<f32>();
                    }
                    out[j * w + i] = sum * scale;
                }
            }
        }
        return Ok(());
    }
    // General factor: separable overlap weights of each source row and column with the target
    // pixel's footprint [k·s, (k + 1)·s), s = source size / target size.
    let (sy, sx) = (sh as f64 / h as f64, sw as f64 / w as f64);
    let span = |k: usize, s: f64, n: usize| {
        let (a, b) = (k as f64 * s, (k + 1) as f64 * s);
        (
            a,
            b,
            (a as usize).min(n - 1),
            (libm::ceil(b) as usize).min(n),
        )
    };
    let overlap = |x: usize, a: f64, b: f64| ((x + 1) as f64).min(b) - (x as f64).max(a);
    let norm = 1.0 / (sy * sx);
    for (plane, out) in planes
        .chunks_exact(plane_len)
        .zip(out.chunks_exact_mut(out_len))
    {
        for j in 0..h {
            let (y0, y1, ya, yb) = span(j, sy, sh);
            for i in 0..w {
                let (x0, x1, xa, xb) = span(i, sx, sw);
                let mut sum = 0.0f64;
                for y in ya..yb {
                    let wy = overlap(y, y0, y1);
                    let row = &plane[y * sw..][..sw];
                    let mut line = 0.0f64;
                    for (x, &v) in row.iter().enumerate().take(xb).skip(xa) {
                        line += overlap(x, x0, x1) * f64::from(v);
                    }
                    sum += wy * line;
                }
                out[j * w + i] = (sum * norm) as f32;
            }
        }
    }
    Ok(())
}

/// Reduces a depth map by a whole factor: the lower median of each block's valid readings, 0
/// where it has none (module docs).
///
/// # Errors
/// [`Error::Channels`] unless both maps have 1 channel; [`Error::OutOfRange`] with
/// [`Param::Factor`] unless `src` is exactly `f` times `dst` in both directions for a whole
/// `1 ≤ f ≤` [`MAX_DEPTH_FACTOR`].
///
/// # Examples
/// ```
/// use pnvs_core::{downsample_depth, FeatureMap, FeatureMapRef};
/// // One 2×2 block: a wall at 3 m, a chair edge at 1 m, one missing reading.
/// let src = [3.0f32, 1.0, 3.0, 0.0];
/// let mut dst = FeatureMap::zeros(1, 1, 1).unwrap();
/// downsample_depth(FeatureMapRef::from_slice(&src, 1, 2, 2).unwrap(), dst.view_mut()).unwrap();
/// assert_eq!(dst.as_slice(), &[3.0]); // neither the mean 2.33 nor the minimum 1
/// ```
pub fn downsample_depth(src: FeatureMapRef<'_>, mut dst: FeatureMapMut<'_>) -> Result<(), Error> {
    error::channels(Buffer::Depth, src.channels(), 1)?;
    error::channels(Buffer::Downsampled, dst.channels(), 1)?;
    let (sh, sw, h, w) = (src.height(), src.width(), dst.height(), dst.width());
    let f = sh / h;
    if f == 0 || f > MAX_DEPTH_FACTOR || sh != f * h || sw != f * w {
        return Err(Error::OutOfRange(Param::Factor));
    }
    let data = src.as_slice();
    let out = dst.as_mut_slice();
    let mut block = [0.0f32; MAX_DEPTH_FACTOR * MAX_DEPTH_FACTOR];
    for j in 0..h {
        for i in 0..w {
            let mut n = 0;
            for y in 0..f {
                for &d in &data[(j * f + y) * sw + i * f..][..f] {
                    if d.is_finite() && d > 0.0 {
                        block[n] = d;
                        n += 1;
                    }
                }
            }
            out[j * w + i] = if n == 0 {
                0.0
            } else {
                let (_, median, _) = block[..n].select_nth_unstable_by((n - 1) / 2, f32::total_cmp);
                *median
            };
        }
    }
    Ok(())
}

/// Nearest-neighbour 2× upsampling: `dst(c, j, i) = src(c, ⌊j/2⌋, ⌊i/2⌋)`.
///
/// The paper upsamples the source features (and depth) 2× before splatting so each source pixel
/// becomes four splatted points and the target has fewer holes.
///
/// # Errors
/// [`Error::Channels`] unless `dst` has the channels of `src`, [`Error::Size`] unless it has
/// exactly twice its height and width.
///
/// # Examples
/// ```
/// use pnvs_core::{upsample_nearest_2x, FeatureMapMut, FeatureMapRef};
/// let src = [1.0f32, 2.0];
/// let mut dst = [0.0f32; 8];
/// upsample_nearest_2x(
///     FeatureMapRef::from_slice(&src, 1, 1, 2).unwrap(),
///     FeatureMapMut::from_slice(&mut dst, 1, 2, 4).unwrap(),
/// )
/// .unwrap();
/// assert_eq!(dst, [1.0, 1.0, 2.0, 2.0, 1.0, 1.0, 2.0, 2.0]);
/// ```
pub fn upsample_nearest_2x(src: FeatureMapRef<'_>, dst: FeatureMapMut<'_>) -> Result<(), Error> {
    error::channels(Buffer::Upsampled, dst.channels(), src.channels())?;
    let expected = [2 * src.height(), 2 * src.width()];
    if [dst.height(), dst.width()] != expected {
        return Err(Error::Size {
            buffer: Buffer::Upsampled,
            expected,
            actual: [dst.height(), dst.width()],
        });
    }
    let (w, dw) = (src.width(), dst.width());
    let plane = src.plane_len();
    let mut dst = dst;
    for (src_plane, dst_plane) in src
        .as_slice()
        .chunks_exact(plane)
        .zip(dst.as_mut_slice().chunks_exact_mut(4 * plane))
    {
        for (src_row, dst_rows) in src_plane
            .chunks_exact(w)
            .zip(dst_plane.chunks_exact_mut(2 * dw))
        {
            let (top, bottom) = dst_rows.split_at_mut(dw);
            for (pair, &x) in top.chunks_exact_mut(2).zip(src_row) {
                pair[0] = x;
                pair[1] = x;
            }
            bottom.copy_from_slice(top);
        }
    }
    Ok(())
}

#[cfg(feature = "alloc")]
/// Relative spread of four depth readings above which [`upsample_depth`] takes the nearest one.
pub const DEPTH_EDGE: f32 = 0.05;

#[cfg(feature = "alloc")]
/// Source coordinate of a destination pixel centre: `(i + ½)·s/d − ½`.
fn centre(i: usize, scale: f64) -> f64 {
    (i as f64 + 0.5) * scale - 0.5
}

#[cfg(feature = "alloc")]
/// The two source columns (wrapped) and the weight of the second, per destination column.
fn columns(src_w: usize, dst_w: usize) -> Vec<(usize, usize, f32)> {
    let scale = src_w as f64 / dst_w as f64;
    (0..dst_w)
        .map(|i| {
            let x = centre(i, scale);
            let x0 = math::floor(x);
            let left = (x0 as i64).rem_euclid(src_w as i64) as usize;
            ((left), (left + 1) % src_w, (x - x0) as f32)
        })
        .collect()
}

#[cfg(feature = "alloc")]
/// The two source rows (clamped) and the weight of the second, per destination row.
fn rows(src_h: usize, dst_h: usize) -> Vec<(usize, usize, f32)> {
    let scale = src_h as f64 / dst_h as f64;
    (0..dst_h)
        .map(|j| {
            let y = centre(j, scale).clamp(0.0, (src_h - 1) as f64);
            let y0 = math::floor(y);
            let top = y0 as usize;
            (top, (top + 1).min(src_h - 1), (y - y0) as f32)
        })
        .collect()
}

#[cfg(feature = "alloc")]
fn check_up(src: &FeatureMapRef<'_>, dst: &FeatureMapMut<'_>) -> Result<(), Error> {
    if src.channels() != dst.channels() {
        return Err(Error::Channels {
            buffer: Buffer::Upsampled,
            expected: src.channels(),
            actual: dst.channels(),
        });
    }
    if src.height() == 0 || src.width() == 0 {
        return Err(Error::OutOfRange(Param::Factor));
    }
    if dst.height() < src.height() || dst.width() < src.width() {
        return Err(Error::Size {
            buffer: Buffer::Upsampled,
            expected: [src.height(), src.width()],
            actual: [dst.height(), dst.width()],
        });
    }
    Ok(())
}

/// The bilinear mix of the four `taps` (top-left, top-right, bottom-left, bottom-right) at the
/// weights `fx` of the right and `fy` of the bottom ones.
#[cfg(feature = "alloc")]
pub(crate) fn bilinear(taps: [f32; 4], fx: f32, fy: f32) -> f32 {
    let t = taps[0] + fx * (taps[1] - taps[0]);
    let b = taps[2] + fx * (taps[3] - taps[2]);
    t + fy * (b - t)
}

#[cfg(feature = "alloc")]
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

#[cfg(feature = "alloc")]
/// Bilinear upsampling of an equirectangular map (module docs).
///
/// # Errors
/// [`Error::Channels`] when the channels differ, [`Error::OutOfRange`] for an empty `src`,
/// [`Error::Size`] when `dst` is smaller.
///
/// # Examples
/// ```
/// use pnvs_core::{FeatureMap, FeatureMapRef};
/// let src = [0.0f32, 1.0];
/// let mut dst = FeatureMap::zeros(1, 2, 4).unwrap();
/// pnvs_core::resample::upsample_bilinear(FeatureMapRef::from_slice(&src, 1, 1, 2).unwrap(), dst.view_mut()).unwrap();
/// // Centres at 0.25 and 0.75 of a source pixel; the seam wraps column 0 onto column 1.
/// assert_eq!(&dst.as_slice()[..4], &[0.25, 0.25, 0.75, 0.75]);
/// ```
pub fn upsample_bilinear(src: FeatureMapRef<'_>, mut dst: FeatureMapMut<'_>) -> Result<(), Error> {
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

#[cfg(feature = "alloc")]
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
/// pnvs_core::resample::upsample_depth(FeatureMapRef::from_slice(&src, 1, 2, 2).unwrap(), dst.view_mut()).unwrap();
/// assert!(dst.as_slice().iter().all(|&d| d == 1.0 || d == 3.0));
/// let smooth = [2.0f32, 2.04, 2.0, 2.04];
/// pnvs_core::resample::upsample_depth(FeatureMapRef::from_slice(&smooth, 1, 2, 2).unwrap(), dst.view_mut()).unwrap();
/// assert!(dst.as_slice().iter().any(|&d| d > 2.0 && d < 2.04));
/// ```
pub fn upsample_depth(src: FeatureMapRef<'_>, mut dst: FeatureMapMut<'_>) -> Result<(), Error> {
    check_up(&src, &dst)?;
    error::channels(Buffer::Depth, src.channels(), 1)?;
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

#[cfg(feature = "alloc")]
/// Edge-aware upsampling of a distance map guided by an image (module docs): bilinear where the
/// four readings are within [`DEPTH_EDGE`] of each other, else the reading whose pixel of
/// `guide_src` (the image at `src`'s size) is nearest in colour to `guide`'s pixel at the
/// destination (the image at `dst`'s size; squared distance over its channels, ties to the
/// spatially nearest): a depth edge follows the image's edge at the destination's resolution
/// instead of the staircase of the source grid.
///
/// # Errors
/// As [`upsample_depth`], and [`Error::Size`] / [`Error::Channels`] when a guide's size is not
/// its map's or the guides' channels differ.
///
/// # Examples
/// ```
/// use pnvs_core::{FeatureMap, FeatureMapRef};
/// // An object at 1 m (left, red) before a wall at 3 m (right, blue), 2 × 1 readings; at 4 × 2
/// // the image shows the object over three of the four columns.
/// let depth = [1.0f32, 3.0];
/// let small = [1.0f32, 0.0, /* green */ 0.0, 0.0, /* blue */ 0.0, 1.0];
/// let mut big = FeatureMap::zeros(3, 2, 4).unwrap();
/// for j in 0..2 {
///     for i in 0..4 {
///         let red = i < 3;
///         big.as_mut_slice()[j * 4 + i] = f32::from(u8::from(red));
///         big.as_mut_slice()[16 + j * 4 + i] = f32::from(u8::from(!red));
///     }
/// }
/// let mut out = FeatureMap::zeros(1, 2, 4).unwrap();
/// pnvs_core::resample::upsample_depth_guided(
///     FeatureMapRef::from_slice(&depth, 1, 1, 2).unwrap(),
///     FeatureMapRef::from_slice(&small, 3, 1, 2).unwrap(),
///     big.view(),
///     out.view_mut(),
/// ).unwrap();
/// assert_eq!(&out.as_slice()[..4], &[1.0, 1.0, 1.0, 3.0]);
/// ```
pub fn upsample_depth_guided(
    src: FeatureMapRef<'_>,
    guide_src: FeatureMapRef<'_>,
    guide: FeatureMapRef<'_>,
    mut dst: FeatureMapMut<'_>,
) -> Result<(), Error> {
    check_up(&src, &dst)?;
    error::channels(Buffer::Depth, src.channels(), 1)?;
    if guide.channels() != guide_src.channels() {
        return Err(Error::Channels {
            buffer: Buffer::Upsampled,
            expected: guide_src.channels(),
            actual: guide.channels(),
        });
    }
    for (map, size) in [(&guide_src, &src), (&guide, &dst.as_ref())] {
        if [map.height(), map.width()] != [size.height(), size.width()] {
            return Err(Error::Size {
                buffer: Buffer::Upsampled,
                expected: [size.height(), size.width()],
                actual: [map.height(), map.width()],
            });
        }
    }
    let (sh, sw) = (src.height(), src.width());
    let (dh, dw) = (dst.height(), dst.width());
    let (src_plane, plane) = (sh * sw, dh * dw);
    let (depth, small, big) = (src.as_slice(), guide_src.as_slice(), guide.as_slice());
    let cols = columns(sw, dw);
    for (j, &(r0, r1, fy)) in rows(sh, dh).iter().enumerate() {
        for (i, &(c0, c1, fx)) in cols.iter().enumerate() {
            let at = [r0 * sw + c0, r0 * sw + c1, r1 * sw + c0, r1 * sw + c1];
            let taps = at.map(|k| depth[k]);
            let (lo, hi) = taps
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &d| {
                    (lo.min(d), hi.max(d))
                });
            let out = &mut dst.as_mut_slice()[j * dw + i];
            if hi - lo <= DEPTH_EDGE * lo {
                *out = bilinear(taps, fx, fy);
                continue;
            }
            let nearest = usize::from(fx >= 0.5) + 2 * usize::from(fy >= 0.5);
            let distance = |t: usize| -> f32 {
                (0..guide.channels())
                    .map(|c| {
                        let d = big[c * plane + j * dw + i] - small[c * src_plane + at[t]];
                        d * d
                    })
                    .sum()
            };
            let mut best = (nearest, distance(nearest));
            for t in 0..4 {
                let d = distance(t);
                if d < best.1 {
                    best = (t, d);
                }
            }
            *out = taps[best.0];
        }
    }
    Ok(())
}

#[cfg(feature = "alloc")]
/// Splits the soft ramps of an estimated distance map at its edges, in place: a pixel whose
/// `(2r + 1)²` neighbourhood (columns wrap, rows clamp) spans more than [`DEPTH_EDGE`] takes the
/// neighbourhood's nearest or farthest reading, whichever is closer to its own in log distance.
///
/// A network's depth is smooth across an object's silhouette; the readings on the ramp are
/// points on neither surface, and splatted from a moved camera they float in the gap between
/// the object and the wall behind it as a streak of the edge's colours. Snapped, each goes to
/// the side it belongs to and the gap opens as a hole for the fill. Readings that are not
/// finite and positive are left alone and ignored.
///
/// # Errors
/// [`Error::Channels`] for more than one channel.
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMap;
/// // A ramp from an object at 1 m to a wall at 3 m over four columns of eight.
/// let row = [1.0f32, 1.0, 1.2, 1.6, 2.6, 3.0, 3.0, 3.0];
/// let mut depth = FeatureMap::from_vec(row.repeat(4), 1, 4, 8).unwrap();
/// pnvs_core::resample::snap_depth_edges(depth.view_mut(), 2).unwrap();
/// assert_eq!(&depth.as_slice()[..8], &[1.0, 1.0, 1.0, 1.0, 3.0, 3.0, 3.0, 3.0]);
/// ```
pub fn snap_depth_edges(mut depth: FeatureMapMut<'_>, radius: usize) -> Result<(), Error> {
    error::channels(Buffer::Depth, depth.channels(), 1)?;
    let (h, w) = (depth.height(), depth.width());
    if h == 0 || w == 0 {
        return Ok(());
    }
    let valid = |d: f32| d.is_finite() && d > 0.0;
    let src = valid_or_nan(depth.as_slice());
    let lo = extremes(&src, w, h, radius, f32::min);
    let hi = extremes(&src, w, h, radius, f32::max);
    for ((d, &lo), &hi) in depth.as_mut_slice().iter_mut().zip(&lo).zip(&hi) {
        let x = *d;
        // A valid reading lies in its own window, so `lo` and `hi` are numbers there.
        if valid(x) && hi - lo > DEPTH_EDGE * lo {
            // Closer in log distance: compare x² with lo·hi.
            *d = if x * x < lo * hi { lo } else { hi };
        }
    }
    Ok(())
}

#[cfg(feature = "alloc")]
/// The largest radius [`open_far_islands`] takes: a 129 × 129 window.
pub const MAX_ISLAND_RADIUS: usize = 64;

#[cfg(feature = "alloc")]
/// Brings the far islands of an estimated distance map forward, in place: a grey-scale opening
/// over `(2r + 1)²` windows (the largest of the window minima around a pixel; columns wrap, rows
/// clamp), so a reading farther than all of its surroundings within a window takes the
/// surroundings' distance. A reading never moves away, and a far region that holds a whole
/// window (a wall behind an object, a door's opening) stays as it is.
///
/// An estimate reads parts of one object at the distance of the wall behind it (a door's
/// panels, a mirror's reflection, the front of a chest of drawers), in islands a few pixels
/// across; splatted or meshed from a moved camera, each opens a hole in the object with the
/// wall showing through. Readings that are not finite and positive are left alone and ignored.
///
/// # Errors
/// [`Error::Channels`] for more than one channel, [`Error::OutOfRange`]
/// ([`Param::IslandRadius`]) for a radius over [`MAX_ISLAND_RADIUS`].
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMap;
/// // A door 1 m away across columns 2..7 of 8, one reading of it at the wall's 3 m.
/// let row = [3.0f32, 3.0, 1.0, 1.0, 1.0, 1.0, 1.0, 3.0];
/// let mut depth = FeatureMap::from_vec(row.repeat(5), 1, 5, 8).unwrap();
/// depth.as_mut_slice()[2 * 8 + 4] = 3.0;
/// pnvs_core::resample::open_far_islands(depth.view_mut(), 1).unwrap();
/// assert_eq!(depth.as_slice()[2 * 8 + 4], 1.0);
/// // The wall, three columns wide across the seam, holds a whole window and stays.
/// assert_eq!(&depth.as_slice()[2 * 8..3 * 8], &row);
/// assert!(pnvs_core::resample::open_far_islands(depth.view_mut(), 65).is_err());
/// ```
pub fn open_far_islands(mut depth: FeatureMapMut<'_>, radius: usize) -> Result<(), Error> {
    error::channels(Buffer::Depth, depth.channels(), 1)?;
    if radius > MAX_ISLAND_RADIUS {
        return Err(Error::OutOfRange(Param::IslandRadius));
    }
    let (h, w) = (depth.height(), depth.width());
    if h == 0 || w == 0 || radius == 0 {
        return Ok(());
    }
    let valid = |d: f32| d.is_finite() && d > 0.0;
    let src = valid_or_nan(depth.as_slice());
    let nearest = extremes(&src, w, h, radius, f32::min);
    let opened = extremes(&nearest, w, h, radius, f32::max);
    for (d, &o) in depth.as_mut_slice().iter_mut().zip(&opened) {
        if valid(*d) && o < *d {
            *d = o;
        }
    }
    Ok(())
}

#[cfg(feature = "alloc")]
/// A distance map's readings with NaN for those that are not finite and positive: `f32::min`
/// and `max` pass over a NaN, so in [`extremes`] unknown readings take no part.
fn valid_or_nan(depth: &[f32]) -> Vec<f32> {
    depth
        .iter()
        .map(|&d| {
            if d.is_finite() && d > 0.0 {
                d
            } else {
                f32::NAN
            }
        })
        .collect()
}

#[cfg(feature = "alloc")]
/// `pick` (`f32::min` or `f32::max`) over each pixel's `(2r + 1)²` window of `map` (`w × h`),
/// separably: over the row window (columns wrapping), then over the column window (rows
/// clamped). NaN where a window holds no number.
fn extremes(map: &[f32], w: usize, h: usize, r: usize, pick: fn(f32, f32) -> f32) -> Vec<f32> {
    let reach = r.min(w / 2);
    let mut rows = vec![f32::NAN; h * w];
    for j in 0..h {
        let line = &map[j * w..(j + 1) * w];
        for i in 0..w {
            rows[j * w + i] = (0..=2 * reach)
                .map(|d| line[(i + w + d - reach) % w])
                .fold(f32::NAN, pick);
        }
    }
    let mut out = vec![f32::NAN; h * w];
    for j in 0..h {
        for i in 0..w {
            out[j * w + i] = (j.saturating_sub(r)..(j + r + 1).min(h))
                .map(|jj| rows[jj * w + i])
                .fold(f32::NAN, pick);
        }
    }
    out
}

/// Where a bilinear sample of a panorama (`W × H`) at continuous image position `(u, v)` reads,
/// for every channel alike: the splat's four neighbours and weights
/// ([`crate::splat::neighbours`]), columns wrapping across the seam and rows beyond a pole
/// crossing to the row beside it half a turn away (the neighbour of `(i, −1)` is
/// `(i + W/2, 0)`), so a sample near a pole blends the pixels that touch it on the sphere.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bilinear {
    at: [u32; 4],
    weights: [f32; 4],
}

impl Bilinear {
    /// Any `(u, v)`: `u` is taken around the circle, `v` clamped to `[0, H]`, a NaN as 0, so
    /// every index is in the grid.
    #[inline]
    pub(crate) fn new(w: usize, h: usize, u: f64, v: f64) -> Self {
        let width = w as f64;
        let u = if u.is_finite() {
            math::rem_euclid(u, width)
        } else {
            0.0
        };
        let v = if v.is_nan() {
            0.0
        } else {
            v.clamp(0.0, h as f64)
        };
        let (at, weights) = crate::splat::neighbours(u, v, w, h);
        Self { at, weights }
    }

    /// The sample of one plane.
    #[inline]
    pub(crate) fn of(&self, plane: &[f32]) -> f32 {
        let mut sum = 0.0;
        for (k, weight) in self.at.iter().zip(self.weights) {
            sum += plane[*k as usize] * weight;
        }
        sum
    }
}

#[cfg(feature = "alloc")]
/// A `C × height × 2·height` copy of a map: area averages when smaller, bilinear when larger,
/// a copy when equal.
///
/// # Errors
/// The [`Equirect`] error for a map that is not 2:1 (or empty), or a zero height.
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMap;
/// let map = FeatureMap::from_vec((0..32).map(|x| x as f32).collect(), 1, 4, 8).unwrap();
/// assert_eq!(pnvs_core::resample::fit(&map, 2).unwrap().height(), 2);
/// assert_eq!(pnvs_core::resample::fit(&map, 8).unwrap().width(), 16);
/// assert!(pnvs_core::resample::fit(&map, 0).is_err());
/// ```
pub fn fit(map: &FeatureMap, height: usize) -> Result<FeatureMap, Error> {
    let (h, w) = (map.height(), map.width());
    let size = |n: usize| u32::try_from(n).map_err(|_| Error::OutOfRange(Param::Resolution));
    Equirect::new(size(w)?, size(h)?)?;
    Equirect::new(size(height)?.saturating_mul(2), size(height)?)?;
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

#[cfg(feature = "alloc")]
/// A distance map at `height × 2·height`: the lower median of valid readings when smaller
/// ([`downsample_depth`], whole factors) or area averages otherwise, [`upsample_depth`]
/// when larger.
///
/// # Errors
/// As [`fit`].
pub fn fit_depth(map: &FeatureMap, height: usize) -> Result<FeatureMap, Error> {
    let h = map.height();
    if height > h && h > 0 && map.width() == 2 * h {
        let mut out = FeatureMap::zeros(1, height, 2 * height)?;
        upsample_depth(map.view(), out.view_mut())?;
        return Ok(out);
    }
    if height > 0 && height < h && h % height == 0 {
        let mut out = FeatureMap::zeros(1, height, 2 * height)?;
        if downsample_depth(map.view(), out.view_mut()).is_ok() {
            return Ok(out);
        }
    }
    fit(map, height)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn far_islands_only_come_forward_and_unknown_readings_stay() {
        // A pseudo-random map of readings in (0.5, 4.5) m with unknown ones among them.
        let (h, w) = (9, 18);
        let mut state = 12_345u32;
        let values: Vec<f32> = (0..h * w)
            .map(|k| {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                match k % 17 {
                    0 => f32::NAN,
                    5 => 0.0,
                    _ => 0.5 + 4.0 * (state >> 8) as f32 / (1u32 << 24) as f32,
                }
            })
            .collect();
        let mut map = FeatureMap::from_vec(values.clone(), 1, h, w).unwrap();
        open_far_islands(map.view_mut(), 2).unwrap();
        let mut moved = 0;
        for (&before, &after) in values.iter().zip(map.as_slice()) {
            if before.is_finite() && before > 0.0 {
                assert!(after <= before && after > 0.0, "{before} → {after}");
                moved += usize::from(after < before);
            } else {
                assert!(before.to_bits() == after.to_bits(), "{before} → {after}");
            }
        }
        assert!(moved > 0, "a noisy map has far readings to bring forward");
        // Opening twice changes nothing more (bit for bit: the unknown readings are NaN).
        let bits = |m: &FeatureMap| m.as_slice().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let once = bits(&map);
        open_far_islands(map.view_mut(), 2).unwrap();
        assert_eq!(bits(&map), once);
        let mut two = FeatureMap::zeros(2, h, w).unwrap();
        assert!(matches!(
            open_far_islands(two.view_mut(), 1),
            Err(Error::Channels { .. })
        ));
        assert_eq!(
            open_far_islands(map.view_mut(), MAX_ISLAND_RADIUS + 1),
            Err(Error::OutOfRange(Param::IslandRadius))
        );
    }

    #[test]
    fn whole_factor_is_the_block_mean_and_general_factor_keeps_the_mean() {
        let src: [f32; 6 * 12] = core::array::from_fn(|k| (k % 7) as f32 * 0.25);
        let map = FeatureMapRef::from_slice(&src, 1, 6, 12).unwrap();
        // Whole factor 3.
        let mut dst = [0.0f32; 2 * 4];
        downsample_area(map, FeatureMapMut::from_slice(&mut dst, 1, 2, 4).unwrap()).unwrap();
        let block = |j: usize, i: usize| {
            (0..9)
                .map(|k| src[(3 * j + k / 3) * 12 + 3 * i + k % 3])
                .sum::<f32>()
                / 9.0
        };
        for j in 0..2 {
            for i in 0..4 {
                assert!((dst[j * 4 + i] - block(j, i)).abs() < 1e-6);
            }
        }
        // Factor 6/4 = 1.5: every source pixel counts by its area, so the mean is kept.
        let mut dst = [0.0f32; 4 * 8];
        downsample_area(map, FeatureMapMut::from_slice(&mut dst, 1, 4, 8).unwrap()).unwrap();
        let mean = |x: &[f32]| x.iter().sum::<f32>() / x.len() as f32;
        assert!((mean(&dst) - mean(&src)).abs() < 1e-5);
    }

    #[test]
    fn depth_takes_the_lower_median_of_valid_readings() {
        // 2×2 blocks: all invalid; four readings; NaN and ∞ are not readings.
        let src = [0.0f32, 4.0, 1.0, f32::NAN, 0.0, 2.0, 3.0, f32::INFINITY];
        let mut dst = [9.0f32; 2];
        let src = FeatureMapRef::from_slice(&src, 1, 2, 4).unwrap();
        downsample_depth(src, FeatureMapMut::from_slice(&mut dst, 1, 1, 2).unwrap()).unwrap();
        assert_eq!(dst, [2.0, 1.0]);
        let mut three = [0.0f32; 2];
        assert_eq!(
            downsample_depth(src, FeatureMapMut::from_slice(&mut three, 2, 1, 1).unwrap()),
            Err(Error::Channels {
                buffer: Buffer::Downsampled,
                expected: 1,
                actual: 2
            })
        );
        let mut odd = [0.0f32; 3];
        assert_eq!(
            downsample_depth(src, FeatureMapMut::from_slice(&mut odd, 1, 1, 3).unwrap()),
            Err(Error::OutOfRange(Param::Factor))
        );
    }
}

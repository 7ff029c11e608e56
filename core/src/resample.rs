//! Downsampling: one rule per kind of data, used by the pipeline, the evaluation, the dataset
//! tools and (held to it by golden files) the training code.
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

use crate::error::{self, Buffer, Error, Param};
use crate::{FeatureMapMut, FeatureMapRef};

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

#[cfg(test)]
mod tests {
    use super::*;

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

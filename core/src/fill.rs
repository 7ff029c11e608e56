//! Classical hole filling for panoramas: push–pull (Gortler et al. 1996) on the equirectangular
//! grid, wrapping around the seam.
//!
//! Push: a pyramid of weighted 2 × 2 averages of the known pixels (weight 1 known, 0 hole).
//! Pull: from the coarsest level down, each level's missing weight is completed with the next
//! coarser level, interpolated bilinearly with horizontal wrap-around, so filled colour flows across
//! the seam as it does across any other column.

use alloc::vec;
use alloc::vec::Vec;

use crate::error::{self, Buffer, Error};
use crate::{FeatureMap, math};

struct Level {
    w: usize,
    h: usize,
    /// Premultiplied colour, `C × h × w`.
    colour: Vec<f64>,
    /// Weight in `[0, 1]`, `h × w`.
    weight: Vec<f64>,
}

/// Runs `f(c, plane)` over the `len`-long planes of `data`, on the rayon pool when `parallel`
/// (and the `rayon` feature) is on: each plane is computed by the same operations either way.
fn for_each_plane<T: Send>(
    data: &mut [T],
    len: usize,
    parallel: bool,
    f: impl Fn(usize, &mut [T]) + Sync + Send,
) {
    #[cfg(feature = "rayon")]
    if parallel {
        use rayon::prelude::*;
        data.par_chunks_exact_mut(len)
            .enumerate()
            .for_each(|(c, plane)| f(c, plane));
        return;
    }
    let _ = parallel;
    for (c, plane) in data.chunks_exact_mut(len).enumerate() {
        f(c, plane);
    }
}

/// The 2 × 2 block of fine pixels under each coarse pixel that has a known one, with the
/// normalization of its premultiplied colour.
struct Block {
    coarse: usize,
    taps: [usize; 4],
    count: usize,
    norm: f64,
}

fn down(level: &Level, channels: usize, parallel: bool) -> Level {
    let (fw, fh) = (level.w, level.h);
    let (w, h) = (fw.div_ceil(2), fh.div_ceil(2));
    let (fine_plane, plane) = (fw * fh, w * h);
    let mut weight = vec![0.0; plane];
    let mut blocks = Vec::with_capacity(plane);
    for j in 0..h {
        let (r0, r1) = (2 * j * fw, (2 * j + 1 < fh).then_some((2 * j + 1) * fw));
        for i in 0..w {
            // The 2 × 2 block of the coarse pixel: columns wrap, a last odd row has one row.
            let (c0, c1) = (2 * i % fw, (2 * i + 1) % fw);
            let taps = [
                r0 + c0,
                r0 + c1,
                r1.map_or(0, |r| r + c0),
                r1.map_or(0, |r| r + c1),
            ];
            let count = if r1.is_some() { 4 } else { 2 };
            let wsum: f64 = taps[..count].iter().map(|&q| level.weight[q]).sum();
            let p = j * w + i;
            // Average, then saturate: a block with any known pixel is fully known when coarse.
            weight[p] = (wsum / count as f64 * 4.0).min(1.0);
            if wsum > 0.0 {
                let norm = weight[p] / wsum;
                blocks.push(Block {
                    coarse: p,
                    taps,
                    count,
                    norm,
                });
            }
        }
    }
    let mut colour = vec![0.0; channels * plane];
    for_each_plane(&mut colour, plane, parallel, |c, out| {
        let fine = &level.colour[c * fine_plane..(c + 1) * fine_plane];
        for b in &blocks {
            let sum: f64 = b.taps[..b.count].iter().map(|&q| fine[q]).sum();
            out[b.coarse] = sum * b.norm;
        }
    });
    Level {
        w,
        h,
        colour,
        weight,
    }
}

/// A fine pixel that misses weight, and where it samples the coarser level (bilinearly, at its
/// centre, wrapping in x).
struct Pull {
    fine: usize,
    taps: [usize; 4],
    bilinear: [f64; 4],
    missing: f64,
    /// The coarse weight under the taps, `> 0`.
    coarse_weight: f64,
}

/// Completes `fine` from `coarse` (one level coarser).
fn pull(fine: &mut Level, coarse: &Level, parallel: bool) {
    let mut pulls = Vec::new();
    for j in 0..fine.h {
        for i in 0..fine.w {
            let p = j * fine.w + i;
            let missing = 1.0 - fine.weight[p];
            if missing <= 0.0 {
                continue;
            }
            let x = (i as f64 + 0.5) / 2.0 - 0.5;
            let y = ((j as f64 + 0.5) / 2.0 - 0.5).clamp(0.0, (coarse.h - 1) as f64);
            let (x0, y0) = (math::floor(x), math::floor(y));
            let (fx, fy) = (x - x0, y - y0);
            let (r0, r1) = (y0 as usize, (y0 as usize + 1).min(coarse.h - 1));
            let (c0, c1) = (
                (x0 as i64).rem_euclid(coarse.w as i64) as usize,
                (x0 as i64 + 1).rem_euclid(coarse.w as i64) as usize,
            );
            let taps = [
                r0 * coarse.w + c0,
                r0 * coarse.w + c1,
                r1 * coarse.w + c0,
                r1 * coarse.w + c1,
            ];
            let bilinear = [
                (1.0 - fx) * (1.0 - fy),
                fx * (1.0 - fy),
                (1.0 - fx) * fy,
                fx * fy,
            ];
            let coarse_weight: f64 = taps
                .iter()
                .zip(&bilinear)
                .map(|(&q, &b)| b * coarse.weight[q])
                .sum();
            if coarse_weight > 0.0 {
                pulls.push(Pull {
                    fine: p,
                    taps,
                    bilinear,
                    missing,
                    coarse_weight,
                });
            }
        }
    }
    let (fine_plane, coarse_plane) = (fine.w * fine.h, coarse.w * coarse.h);
    for_each_plane(&mut fine.colour, fine_plane, parallel, |c, out| {
        let colour = &coarse.colour[c * coarse_plane..][..coarse_plane];
        for q in &pulls {
            let cc: f64 = q
                .taps
                .iter()
                .zip(&q.bilinear)
                .map(|(&t, &b)| b * colour[t])
                .sum();
            out[q.fine] += q.missing * cc / q.coarse_weight;
        }
    });
    for q in &pulls {
        fine.weight[q.fine] = 1.0;
    }
}

/// Fills the pixels where `holes` is true in a `C × H × W` image, in place; an image without a
/// known pixel is left at zero.
///
/// # Errors
/// [`Error::BufferLength`] unless `holes` has `H·W` entries.
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMap;
/// let mut image = FeatureMap::from_vec(vec![1.0, 0.0, 3.0, 3.0], 1, 1, 4).unwrap();
/// pnvs_core::fill::push_pull(&mut image, &[false, true, false, false]).unwrap();
/// assert!(image.as_slice()[1] > 1.0 && image.as_slice()[1] < 3.0);
/// assert!(pnvs_core::fill::push_pull(&mut image, &[false]).is_err());
/// ```
pub fn push_pull(image: &mut FeatureMap, holes: &[bool]) -> Result<(), Error> {
    fill(image, holes, false)
}

pub(crate) fn fill(image: &mut FeatureMap, holes: &[bool], parallel: bool) -> Result<(), Error> {
    let (channels, h, w) = (image.channels(), image.height(), image.width());
    let plane = h * w;
    error::length(Buffer::HoleMask, holes.len(), plane)?;
    if !holes.contains(&true) {
        return Ok(());
    }
    let weight: Vec<f64> = holes
        .iter()
        .map(|&hole| if hole { 0.0 } else { 1.0 })
        .collect();
    let colour: Vec<f64> = image
        .as_slice()
        .chunks_exact(plane)
        .flat_map(|c| c.iter().zip(&weight).map(|(&x, &wgt)| f64::from(x) * wgt))
        .collect();
    let mut levels = vec![Level {
        w,
        h,
        colour,
        weight,
    }];
    while levels.last().is_some_and(|l| l.w > 1 || l.h > 1) {
        let next = down(levels.last().expect("non-empty"), channels, parallel);
        levels.push(next);
    }
    // Pull: complete each level from the one above it (coarser), finest last.
    for k in (0..levels.len() - 1).rev() {
        let (a, b) = levels.split_at_mut(k + 1);
        pull(&mut a[k], &b[0], parallel);
    }
    let finest = &levels[0];
    for_each_plane(image.as_mut_slice(), plane, parallel, |c, out| {
        let colour = &finest.colour[c * plane..][..plane];
        for ((x, &c), &wgt) in out.iter_mut().zip(colour).zip(&finest.weight) {
            *x = if wgt > 0.0 { (c / wgt) as f32 } else { 0.0 };
        }
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fills_holes_and_keeps_known_pixels() {
        let (h, w) = (16, 32);
        let mut img = FeatureMap::zeros(1, h, w).unwrap();
        for (k, x) in img.as_mut_slice().iter_mut().enumerate() {
            *x = (k % w) as f32 / w as f32;
        }
        let truth = img.clone();
        let holes: Vec<bool> = (0..h * w)
            .map(|k| (k % w) > 10 && (k % w) < 14 && k / w > 3)
            .collect();
        for (k, &hole) in holes.iter().enumerate() {
            if hole {
                img.as_mut_slice()[k] = 0.0;
            }
        }
        push_pull(&mut img, &holes).unwrap();
        for (k, &hole) in holes.iter().enumerate() {
            let (a, b) = (img.as_slice()[k], truth.as_slice()[k]);
            if hole {
                assert!((a - b).abs() < 0.15, "hole {k}: {a} vs {b}");
            } else {
                assert!((a - b).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn fill_flows_across_the_seam() {
        let (h, w) = (8, 16);
        let mut img = FeatureMap::zeros(1, h, w).unwrap();
        // Known: columns 2..14 are 0.0 except columns 1 and 14, which are 1.0; holes at 0 and 15.
        let holes: Vec<bool> = (0..h * w).map(|k| k % w == 0 || k % w == 15).collect();
        for (k, x) in img.as_mut_slice().iter_mut().enumerate() {
            *x = if k % w == 1 || k % w == 14 { 1.0 } else { 0.0 };
        }
        push_pull(&mut img, &holes).unwrap();
        for j in 0..h {
            let (left, right) = (img.as_slice()[j * w], img.as_slice()[j * w + 15]);
            assert!(
                (left - right).abs() < 0.05 && left > 0.3,
                "row {j}: {left} {right}"
            );
        }
    }
}

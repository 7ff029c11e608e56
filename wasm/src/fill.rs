//! Classical hole filling for panoramas: push–pull (Gortler et al. 1996) on the equirectangular
//! grid, wrapping around the seam.
//!
//! Push: a pyramid of weighted 2 × 2 averages of the known pixels (weight 1 known, 0 hole).
//! Pull: from the coarsest level down, each level's missing weight is completed with the next
//! coarser level, interpolated bilinearly with horizontal wrap-around, so filled colour flows across
//! the seam as it does across any other column.

use pnvs_core::FeatureMap;

use crate::PipelineError;

struct Level {
    w: usize,
    h: usize,
    /// Premultiplied colour, `C × h × w`.
    colour: Vec<f64>,
    /// Weight in `[0, 1]`, `h × w`.
    weight: Vec<f64>,
}

fn down(level: &Level, channels: usize) -> Level {
    let (fw, fh) = (level.w, level.h);
    let (w, h) = (fw.div_ceil(2), fh.div_ceil(2));
    let (fine_plane, plane) = (fw * fh, w * h);
    let mut colour = vec![0.0; channels * plane];
    let mut weight = vec![0.0; plane];
    for j in 0..h {
        let (r0, r1) = (2 * j * fw, (2 * j + 1 < fh).then_some((2 * j + 1) * fw));
        for i in 0..w {
            // The 2 × 2 block of the coarse pixel: columns wrap, a last odd row has one row.
            let (c0, c1) = (2 * i % fw, (2 * i + 1) % fw);
            let block = [
                r0 + c0,
                r0 + c1,
                r1.map_or(0, |r| r + c0),
                r1.map_or(0, |r| r + c1),
            ];
            let taps = &block[..if r1.is_some() { 4 } else { 2 }];
            let wsum: f64 = taps.iter().map(|&q| level.weight[q]).sum();
            let p = j * w + i;
            // Average, then saturate: a block with any known pixel is fully known when coarse.
            weight[p] = (wsum / taps.len() as f64 * 4.0).min(1.0);
            if wsum > 0.0 {
                let norm = weight[p] / wsum;
                for c in 0..channels {
                    let fine = &level.colour[c * fine_plane..(c + 1) * fine_plane];
                    let sum: f64 = taps.iter().map(|&q| fine[q]).sum();
                    colour[c * plane + p] = sum * norm;
                }
            }
        }
    }
    Level {
        w,
        h,
        colour,
        weight,
    }
}

/// Fills the pixels where `holes` is true in a `C × H × W` image, in place; an image without a
/// known pixel is left at zero.
///
/// # Errors
/// [`PipelineError::Input`] unless `holes` has `H·W` entries.
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMap;
/// let mut image = FeatureMap::from_vec(vec![1.0, 0.0, 3.0, 3.0], 1, 1, 4).unwrap();
/// pnvs_wasm::fill::push_pull(&mut image, &[false, true, false, false]).unwrap();
/// assert!(image.as_slice()[1] > 1.0 && image.as_slice()[1] < 3.0);
/// assert!(pnvs_wasm::fill::push_pull(&mut image, &[false]).is_err());
/// ```
pub fn push_pull(image: &mut FeatureMap, holes: &[bool]) -> Result<(), PipelineError> {
    let (channels, h, w) = (image.channels(), image.height(), image.width());
    let plane = h * w;
    if holes.len() != plane {
        return Err(PipelineError::Input(format!(
            "the hole mask has {} entries, the image {w}×{h} pixels",
            holes.len()
        )));
    }
    let weight: Vec<f64> = holes
        .iter()
        .map(|&hole| if hole { 0.0 } else { 1.0 })
        .collect();
    if !holes.contains(&true) {
        return Ok(());
    }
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
        let next = down(levels.last().expect("non-empty"), channels);
        levels.push(next);
    }
    // Pull: complete each level from the one above it (coarser), finest last.
    for k in (0..levels.len() - 1).rev() {
        let (fine, coarse) = {
            let (a, b) = levels.split_at_mut(k + 1);
            (&mut a[k], &b[0])
        };
        for j in 0..fine.h {
            for i in 0..fine.w {
                let p = j * fine.w + i;
                let missing = 1.0 - fine.weight[p];
                if missing <= 0.0 {
                    continue;
                }
                // Bilinear sample of the coarse level at this pixel's centre, wrapping in x.
                let x = (i as f64 + 0.5) / 2.0 - 0.5;
                let y = ((j as f64 + 0.5) / 2.0 - 0.5).clamp(0.0, (coarse.h - 1) as f64);
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = (x - x0, y - y0);
                let y1 = (y0 as usize + 1).min(coarse.h - 1);
                let xi = |d: i64| (x0 as i64 + d).rem_euclid(coarse.w as i64) as usize;
                let taps = [
                    (xi(0), y0 as usize, (1.0 - fx) * (1.0 - fy)),
                    (xi(1), y0 as usize, fx * (1.0 - fy)),
                    (xi(0), y1, (1.0 - fx) * fy),
                    (xi(1), y1, fx * fy),
                ];
                let cw: f64 = taps
                    .iter()
                    .map(|&(ti, tj, b)| b * coarse.weight[tj * coarse.w + ti])
                    .sum();
                if cw <= 0.0 {
                    continue;
                }
                for c in 0..channels {
                    let cc: f64 = taps
                        .iter()
                        .map(|&(ti, tj, b)| {
                            b * coarse.colour[c * coarse.w * coarse.h + tj * coarse.w + ti]
                        })
                        .sum();
                    fine.colour[c * fine.w * fine.h + p] += missing * cc / cw;
                }
                fine.weight[p] = 1.0;
            }
        }
    }
    let finest = &levels[0];
    for (out, colour) in image
        .as_mut_slice()
        .chunks_exact_mut(plane)
        .zip(finest.colour.chunks_exact(plane))
    {
        for ((x, &c), &wgt) in out.iter_mut().zip(colour).zip(&finest.weight) {
            *x = if wgt > 0.0 { (c / wgt) as f32 } else { 0.0 };
        }
    }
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

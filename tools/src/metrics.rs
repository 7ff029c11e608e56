//! Image quality: PSNR and SSIM, as the paper reports them.
//!
//! SSIM is Wang et al. (2004) with the Gaussian window, computed exactly as scikit-image's
//! `structural_similarity(a, b, gaussian_weights=True, sigma=1.5, use_sample_covariance=False,
//! data_range=1.0, channel_axis=…)`: an 11 × 11 Gaussian (σ = 1.5, truncated at 3.5σ) applied with
//! half-sample symmetric ("reflect") borders, `K1 = 0.01`, `K2 = 0.03`, the SSIM map cropped by 5
//! pixels on every side before averaging, and the channels averaged. PSNR is
//! `10·log10(1 / MSE)` over all channels, images in `[0, 1]`.

use anyhow::{Result, ensure};
use pnvs_core::FeatureMapRef;

/// σ of the SSIM window, pixels.
pub const SSIM_SIGMA: f64 = 1.5;
/// Window radius: `⌊3.5σ + ½⌋`.
const RADIUS: usize = 5;

fn check(a: &FeatureMapRef<'_>, b: &FeatureMapRef<'_>) -> Result<()> {
    ensure!(
        a.channels() == b.channels() && a.height() == b.height() && a.width() == b.width(),
        "images differ in shape: {}×{}×{} vs {}×{}×{}",
        a.channels(),
        a.height(),
        a.width(),
        b.channels(),
        b.height(),
        b.width()
    );
    Ok(())
}

/// PSNR in dB of `image` against `reference` (values in `[0, 1]`); infinite for equal images.
///
/// # Errors
/// When the shapes differ.
///
/// # Examples
/// ```
/// let a = vec![0.5f32; 3 * 4 * 8];
/// let b: Vec<f32> = a.iter().map(|x| x + 0.1).collect();
/// let (a, b) = (pnvs_core::FeatureMapRef::from_slice(&a, 3, 4, 8).unwrap(), pnvs_core::FeatureMapRef::from_slice(&b, 3, 4, 8).unwrap());
/// assert!((pnvs_tools::metrics::psnr(a, b).unwrap() - 20.0).abs() < 1e-4);
/// ```
pub fn psnr(reference: FeatureMapRef<'_>, image: FeatureMapRef<'_>) -> Result<f64> {
    check(&reference, &image)?;
    let n = reference.as_slice().len() as f64;
    let mse = reference
        .as_slice()
        .iter()
        .zip(image.as_slice())
        .map(|(&a, &b)| f64::from(a - b).powi(2))
        .sum::<f64>()
        / n;
    Ok(10.0 * (1.0 / mse).log10())
}

fn kernel() -> [f64; 2 * RADIUS + 1] {
    let mut k = [0.0; 2 * RADIUS + 1];
    for (i, w) in k.iter_mut().enumerate() {
        let x = i as f64 - RADIUS as f64;
        *w = (-0.5 * x * x / (SSIM_SIGMA * SSIM_SIGMA)).exp();
    }
    let sum: f64 = k.iter().sum();
    k.map(|w| w / sum)
}

/// Half-sample symmetric index ("reflect": `d c b a | a b c d | d c b a`).
fn reflect(i: isize, n: usize) -> usize {
    let n = n as isize;
    let period = 2 * n;
    let m = i.rem_euclid(period);
    (if m < n { m } else { period - 1 - m }) as usize
}

/// Separable Gaussian filter of an `h × w` plane.
fn blur(plane: &[f64], h: usize, w: usize, k: &[f64]) -> Vec<f64> {
    let r = RADIUS as isize;
    let mut tmp = vec![0.0; h * w];
    for j in 0..h {
        for i in 0..w {
            tmp[j * w + i] = k
                .iter()
                .enumerate()
                .map(|(t, &kw)| kw * plane[reflect(j as isize + t as isize - r, h) * w + i])
                .sum();
        }
    }
    let mut out = vec![0.0; h * w];
    for j in 0..h {
        let row = &tmp[j * w..(j + 1) * w];
        for i in 0..w {
            out[j * w + i] = k
                .iter()
                .enumerate()
                .map(|(t, &kw)| kw * row[reflect(i as isize + t as isize - r, w)])
                .sum();
        }
    }
    out
}

/// Mean SSIM of `image` against `reference` (module docs for the exact definition).
///
/// # Errors
/// When the shapes differ or the image is smaller than the 11 × 11 window.
///
/// # Examples
/// ```
/// let a: Vec<f32> = (0..3 * 16 * 32).map(|k| (k % 7) as f32 / 7.0).collect();
/// let a = pnvs_core::FeatureMapRef::from_slice(&a, 3, 16, 32).unwrap();
/// assert!((pnvs_tools::metrics::ssim(a, a).unwrap() - 1.0).abs() < 1e-12);
/// ```
pub fn ssim(reference: FeatureMapRef<'_>, image: FeatureMapRef<'_>) -> Result<f64> {
    check(&reference, &image)?;
    let (h, w) = (reference.height(), reference.width());
    ensure!(
        h > 2 * RADIUS && w > 2 * RADIUS,
        "SSIM needs images of at least 11×11 pixels, got {w}×{h}"
    );
    let k = kernel();
    let (c1, c2) = ((0.01f64).powi(2), (0.03f64).powi(2));
    let mut total = 0.0;
    for c in 0..reference.channels() {
        let x: Vec<f64> = reference
            .channel(c)
            .expect("channel exists")
            .iter()
            .map(|&v| f64::from(v))
            .collect();
        let y: Vec<f64> = image
            .channel(c)
            .expect("channel exists")
            .iter()
            .map(|&v| f64::from(v))
            .collect();
        let product =
            |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).collect::<Vec<f64>>();
        let (ux, uy) = (blur(&x, h, w, &k), blur(&y, h, w, &k));
        let (uxx, uyy, uxy) = (
            blur(&product(&x, &x), h, w, &k),
            blur(&product(&y, &y), h, w, &k),
            blur(&product(&x, &y), h, w, &k),
        );
        let mut sum = 0.0;
        for j in RADIUS..h - RADIUS {
            for i in RADIUS..w - RADIUS {
                let p = j * w + i;
                let (mx, my) = (ux[p], uy[p]);
                let (vx, vy, vxy) = (uxx[p] - mx * mx, uyy[p] - my * my, uxy[p] - mx * my);
                sum += ((2.0 * mx * my + c1) * (2.0 * vxy + c2))
                    / ((mx * mx + my * my + c1) * (vx + vy + c2));
            }
        }
        total += sum / ((h - 2 * RADIUS) * (w - 2 * RADIUS)) as f64;
    }
    Ok(total / reference.channels() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflect_is_half_sample_symmetric() {
        let idx: Vec<usize> = (-3..7).map(|i| reflect(i, 4)).collect();
        assert_eq!(idx, [2, 1, 0, 0, 1, 2, 3, 3, 2, 1]);
    }

    #[test]
    fn ssim_drops_with_noise_and_rejects_small_images() {
        let a: Vec<f32> = (0..32 * 64)
            .map(|k| ((k as f32) * 0.37).sin() * 0.5 + 0.5)
            .collect();
        let b: Vec<f32> = a
            .iter()
            .enumerate()
            .map(|(k, x)| x + if k % 3 == 0 { 0.2 } else { -0.1 })
            .collect();
        let (ra, rb) = (
            FeatureMapRef::from_slice(&a, 1, 32, 64).unwrap(),
            FeatureMapRef::from_slice(&b, 1, 32, 64).unwrap(),
        );
        let s = ssim(ra, rb).unwrap();
        assert!(s < 0.95 && s > 0.0, "{s}");
        let tiny = vec![0.0f32; 8 * 16];
        let t = FeatureMapRef::from_slice(&tiny, 1, 8, 16).unwrap();
        assert!(ssim(t, t).is_err());
    }
}

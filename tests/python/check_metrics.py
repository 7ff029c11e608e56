"""Checks `pnvs metrics` (PSNR, Gaussian SSIM) against scikit-image on a few image pairs.

Usage: python check_metrics.py PNVS_BINARY
The reference is skimage.metrics.structural_similarity(a, b, gaussian_weights=True, sigma=1.5,
use_sample_covariance=False, data_range=1.0, channel_axis=2) and peak_signal_noise_ratio(a, b,
data_range=1.0), both on the 8-bit images scaled to [0, 1].
"""

import json
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
from skimage import filters, io
from skimage.metrics import peak_signal_noise_ratio, structural_similarity

ROOT = pathlib.Path(__file__).resolve().parents[2]


def pairs():
    rng = np.random.default_rng(2026)
    h, w = 64, 128
    noise = rng.random((h, w, 3))
    yield "noise vs noise + perturbation", noise, np.clip(noise + 0.1 * rng.standard_normal((h, w, 3)), 0, 1)
    x, y = np.meshgrid(np.linspace(0, 1, w), np.linspace(0, 1, h))
    smooth = np.stack([x, y, 0.5 * (x + y)], axis=2)
    yield "gradient vs blurred gradient", smooth, filters.gaussian(smooth, sigma=2, channel_axis=2)
    yield "gradient vs constant", smooth, np.full_like(smooth, 0.5)
    sample = ROOT / "tests/data/pnvs/hard"
    source = sorted((sample / "source_image").glob("*.png"))[0]
    target = sorted((sample / "target_image").glob(source.stem + "_*.png"))[0]
    yield "synthetic source vs its hard target", io.imread(source) / 255.0, io.imread(target) / 255.0
    real = io.imread(ROOT / "tests/fixtures/bedroom.png")[:, :, :3] / 255.0
    yield "real panorama vs rolled by 3 columns", real, np.roll(real, 3, axis=1)


def main():
    binary = sys.argv[1]
    passed = failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name, a, b in pairs():
            a8, b8 = (np.round(np.clip(v, 0, 1) * 255).astype(np.uint8) for v in (a, b))
            pa, pb = pathlib.Path(tmp) / "a.png", pathlib.Path(tmp) / "b.png"
            io.imsave(pa, a8, check_contrast=False)
            io.imsave(pb, b8, check_contrast=False)
            out = subprocess.run([binary, "metrics", "--reference", str(pa), "--image", str(pb)], check=True, capture_output=True, text=True)
            ours = json.loads(out.stdout)
            fa, fb = a8 / 255.0, b8 / 255.0
            ssim = structural_similarity(fa, fb, gaussian_weights=True, sigma=1.5, use_sample_covariance=False, data_range=1.0, channel_axis=2)
            psnr = peak_signal_noise_ratio(fa, fb, data_range=1.0)
            ok = abs(ours["ssim"] - ssim) <= 1e-5 and abs(ours["psnr"] - psnr) <= 1e-4
            print(f"{'ok  ' if ok else 'FAIL'} {name}: SSIM {ours['ssim']:.6f} (skimage {ssim:.6f}), PSNR {ours['psnr']:.4f} (skimage {psnr:.4f})")
            passed += ok
            failed += not ok
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()

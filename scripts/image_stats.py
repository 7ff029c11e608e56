"""Image statistics of panorama sets against a real panorama, and a contact sheet of samples.

    python scripts/image_stats.py --size 256x512 --set NAME=GLOB [--set NAME=GLOB ...] \
        [--sheet docs/synthetic_rooms.jpg --sheet-per-set 4]

Every image is area-averaged to --size (a whole factor of its own size) and converted to luma
(Rec. 709 weights on the sRGB values). Per set, averaged over its images:

- gradient magnitude |(dx, dy)| of the luma (forward differences, x wrapping across the seam),
  in 8-bit levels: median, 90th and 99th percentile;
- near-flat pixels: the fraction with a gradient below 1 level (what push–pull fills perfectly);
- saturation: mean of (max − min) / max of the RGB values (HSV saturation);
- dynamic range: the 99th minus the 1st percentile of the luma, in 8-bit levels, and the fraction
  of clipped pixels (luma above 250 or below 5).

Prints a Markdown table; with --sheet, writes the first --sheet-per-set images of every set
(labelled, from the files at their own resolution) as one JPEG.
"""

import argparse
import glob

import numpy as np
from PIL import Image, ImageDraw


def load(path, size):
    a = np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)
    h, w = size
    fy, fx = a.shape[0] // h, a.shape[1] // w
    if fy * h != a.shape[0] or fx * w != a.shape[1] or fx != fy:
        raise SystemExit(f"{path}: {a.shape[1]}x{a.shape[0]} is not a whole multiple of {w}x{h}")
    return a.reshape(h, fy, w, fx, 3).mean(axis=(1, 3))


def stats(a):
    luma = a @ np.array([0.2126, 0.7152, 0.0722])
    dx = np.roll(luma, -1, axis=1) - luma
    dy = np.zeros_like(luma)
    dy[:-1] = luma[1:] - luma[:-1]
    g = np.hypot(dx, dy)
    mx, mn = a.max(axis=2), a.min(axis=2)
    sat = np.where(mx > 0, (mx - mn) / np.maximum(mx, 1e-9), 0.0)
    p1, p99 = np.percentile(luma, [1, 99])
    return {
        "grad p50": np.percentile(g, 50),
        "grad p90": np.percentile(g, 90),
        "grad p99": np.percentile(g, 99),
        "flat": float((g < 1.0).mean()),
        "saturation": float(sat.mean()),
        "range p1–p99": p99 - p1,
        "clipped": float(((luma > 250) | (luma < 5)).mean()),
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", default="256x512")
    p.add_argument("--set", action="append", required=True, help="NAME=GLOB")
    p.add_argument("--sheet")
    p.add_argument("--sheet-per-set", type=int, default=4)
    a = p.parse_args()
    h, w = (int(x) for x in a.size.split("x"))
    rows, sheet_rows = [], []
    for spec in a.set:
        name, pattern = spec.split("=", 1)
        paths = sorted(glob.glob(pattern))
        if not paths:
            raise SystemExit(f"{name}: no file matches {pattern}")
        images = [load(f, (h, w)) for f in paths]
        per = [stats(x) for x in images]
        rows.append((name, len(paths), {k: float(np.mean([s[k] for s in per])) for k in per[0]}))
        sheet_rows.append((name, paths[: a.sheet_per_set]))
    keys = list(rows[0][2])
    cols = max(len(p) for _, p in sheet_rows)
    print("| set | images | " + " | ".join(keys) + " |")
    print("|---|---|" + "---|" * len(keys))
    for name, n, s in rows:
        cells = [f"{100 * s[k]:.1f} %" if k in ("flat", "clipped") else f"{s[k]:.2f}" for k in keys]
        print(f"| {name} | {n} | " + " | ".join(cells) + " |")
    if a.sheet:
        tw, th = 384, 192
        label = 18
        sheet = Image.new("RGB", (cols * tw, len(sheet_rows) * (th + label)), "white")
        draw = ImageDraw.Draw(sheet)
        for r, (name, paths) in enumerate(sheet_rows):
            y = r * (th + label)
            draw.text((4, y + 3), name, fill="black")
            for c, path in enumerate(paths):
                # Tiles from the files at their own resolution.
                tile = Image.open(path).convert("RGB").resize((tw, th), Image.BOX)
                sheet.paste(tile, (c * tw, y + label))
        sheet.save(a.sheet, quality=88)
        print(f"\nwrote {a.sheet}")


if __name__ == "__main__":
    main()

"""The pictures of docs/real.md: every example room of the page moved 0.5 m and 1 m forward and
0.8 m to the side, by a previous build of pnvs and by this one, and the layout this one
estimates drawn over each source.

    python scripts/real_pictures.py BEFORE_PNVS AFTER_PNVS [--out docs/real]

BEFORE_PNVS and AFTER_PNVS are `pnvs` binaries (build the previous one from its commit in a git
worktree). Every view is `pnvs synthesize --full-resolution` with the estimated depth and layout,
what the page shows. Writes OUT/{example}_{move}.jpg (before above after, each under a caption)
and OUT/{example}_layout.jpg.
"""

import argparse
import json
import os
import subprocess
import tempfile

from PIL import Image, ImageDraw

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIXTURES = os.path.join(ROOT, "tests", "fixtures")
MOVES = (("forward-0.5", "0.5 m forward", "0,0.5,0"), ("forward-1", "1 m forward", "0,1,0"),
         ("side-0.8", "0.8 m to the side", "0.8,0,0"))
CAPTION_H = 20
QUALITY = 82


def synthesize(pnvs, image, height, translation, out, extra=()):
    """Writes the view to `out`, or, when pnvs refuses the move, a grey panel of the source's
    size that says why."""
    done = subprocess.run([pnvs, "synthesize", "--image", image, "--translation", translation,
                           "--camera-height", str(height), "--full-resolution", "--out", out,
                           *extra], capture_output=True, text=True)
    if done.returncode != 0:
        size = Image.open(image).size
        panel = Image.new("RGB", size, (128, 128, 128))
        # The error's first line (a backtrace, when RUST_BACKTRACE is set, follows it).
        message = (done.stderr.strip().splitlines() or ["failed"])[0]
        ImageDraw.Draw(panel).text((12, 12), message[:160], fill="white")
        panel.save(out)


def captioned(path, caption):
    image = Image.open(path).convert("RGB")
    out = Image.new("RGB", (image.width, image.height + CAPTION_H), "white")
    out.paste(image, (0, CAPTION_H))
    ImageDraw.Draw(out).text((6, 4), caption, fill="black")
    return out


def stack(panels):
    width = max(p.width for p in panels)
    out = Image.new("RGB", (width, sum(p.height for p in panels)), "white")
    y = 0
    for p in panels:
        out.paste(p, (0, y))
        y += p.height
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("--out", default=os.path.join(ROOT, "docs", "real"))
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(FIXTURES, "examples.json")) as f:
        examples = json.load(f)
    with tempfile.TemporaryDirectory() as tmp:
        for example in examples:
            name = example["id"]
            image = os.path.join(FIXTURES, os.path.basename(example["image"]))
            height = example["cameraHeight"]
            layout = os.path.join(tmp, f"{name}_layout.png")
            for key, caption, t in MOVES:
                before = os.path.join(tmp, f"{name}_{key}_before.png")
                after = os.path.join(tmp, f"{name}_{key}_after.png")
                synthesize(args.before, image, height, t, before)
                extra = ("--draw-layout", layout) if key == MOVES[0][0] else ()
                synthesize(args.after, image, height, t, after, extra)
                stack([captioned(before, f"{example['name']}, {caption}: before"),
                       captioned(after, f"{example['name']}, {caption}: after")]).save(
                    os.path.join(args.out, f"{name}_{key}.jpg"), quality=QUALITY)
            captioned(layout, f"{example['name']}: the estimated layout").save(
                os.path.join(args.out, f"{name}_layout.jpg"), quality=QUALITY)
            print(f"{name}: done")


if __name__ == "__main__":
    main()

"""The README's before/after pictures of the real bedroom moved 1 m forward and 1 m to the side.

    python scripts/fixture_pictures.py PNVS_BINARY [--before-commit ba83e07] [--out docs]

Each picture stacks two `pnvs synthesize --full-resolution` views with the estimated depth and
layout (what the page shows): the networks of the commit given as "before" (checked out of git
into a temporary folder) above the networks in models/, each under a one-line caption. Writes
docs/fixture_forward.jpg and docs/fixture_side.jpg. The default "before", the release before the
layout-guided G_D, has no depth.onnx, which today's pipeline needs: its panels are then kept from
the pictures already in docs/ (they were rendered by that release's own pipeline).
"""

import argparse
import os
import subprocess
import tempfile

from PIL import Image, ImageDraw, ImageFont

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PANORAMA = os.path.join(ROOT, "tests", "fixtures", "bedroom.png")
MODEL_FILES = ("encoder.onnx", "depth.onnx", "upsample.onnx", "synth.onnx", "model.json")
MOVES = (("forward", "1 m forward", "0,1,0"), ("side", "1 m to the side", "-1,0,0"))
CAPTION_H = 20


def models_at(commit, folder):
    """Writes the model files that exist at `commit` into `folder`."""
    os.makedirs(folder, exist_ok=True)
    for name in MODEL_FILES:
        shown = subprocess.run(["git", "show", f"{commit}:models/{name}"], cwd=ROOT,
                               capture_output=True)
        if shown.returncode == 0:
            with open(os.path.join(folder, name), "wb") as f:
                f.write(shown.stdout)


def view(pnvs, models, translation, out):
    subprocess.run([pnvs, "synthesize", "--image", PANORAMA, "--translation", translation,
                    "--models", models, "--full-resolution", "--out", out], check=True,
                   stdout=subprocess.DEVNULL)
    return Image.open(out).convert("RGB")


def captioned(image, text):
    panel = Image.new("RGB", (image.width, image.height + CAPTION_H), "white")
    ImageDraw.Draw(panel).text((4, 3), text, fill="black", font=ImageFont.load_default(size=12))
    panel.paste(image, (0, CAPTION_H))
    return panel


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("pnvs", help="the pnvs binary")
    p.add_argument("--before-commit", default="ba83e07",
                   help="the release shown as 'before' (default: the one before the "
                        "layout-guided depth)")
    p.add_argument("--before-label", default="the previous release (pastel training rooms, "
                                             "G_D without the layout)")
    p.add_argument("--after-label", default="this release (realistic training rooms, "
                                            "layout-guided G_D)")
    p.add_argument("--out", default=os.path.join(ROOT, "docs"))
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        before = os.path.join(tmp, "before")
        models_at(a.before_commit, before)
        after = os.path.join(ROOT, "models")
        for stem, words, t in MOVES:
            label = f"{words}, t = ({t.replace(',', ', ')})"
            path = os.path.join(a.out, f"fixture_{stem}.jpg")
            bottom = view(a.pnvs, after, t, os.path.join(tmp, f"{stem}_after.png"))
            if os.path.exists(os.path.join(before, "depth.onnx")):
                top = view(a.pnvs, before, t, os.path.join(tmp, f"{stem}_before.png"))
                top = captioned(top, f"{label} - before: {a.before_label}")
            else:
                top = Image.open(path).convert("RGB").crop((0, 0, bottom.width,
                                                            bottom.height + CAPTION_H))
            panels = [top, captioned(bottom, f"{label} - after: {a.after_label}")]
            sheet = Image.new("RGB", (bottom.width, sum(x.height for x in panels)), "white")
            y = 0
            for panel in panels:
                sheet.paste(panel, (0, y))
                y += panel.height
            sheet.save(path, quality=85)
            print(path)


if __name__ == "__main__":
    main()

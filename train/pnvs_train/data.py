"""PNVS-format datasets (ours from `pnvs dataset`, and the real one) and panorama augmentations.

A set folder holds `train.txt` / `val.txt` ("scene room index" lines), `source_image/`,
`source_depth/` (16-bit PNG, millimetres, 0 = no reading), `source_camera/` and
`target_camera/` ("x y z", millimetres), `target_image/`, and the layout maps that
`pnvs layout-maps` draws with pnvs-core: `source_boundary/`, `source_corner/`,
`target_boundary/`, `target_corner/` (8-bit PNGs), and the layout depth of each source: of the
true room (`source_layout_depth/`), of a perturbed one (`source_perturbed_depth/`), of one with
its walls moved out or in (`source_scaled_depth/`) and, when
`pnvs layout-maps --fitted` drew it, of the room fitted to G_L's maps (`source_fitted_depth/`),
all 16-bit millimetre PNGs. The maps are never recomputed here: the geometry lives in the Rust
core only.

Augmentations keep the geometry consistent: a horizontal roll by k columns turns the camera about
the vertical axis, so the translation turns with it; a left-right flip mirrors x.
"""

import math
import os

import numpy as np
import torch
from PIL import Image

AXES_IDENTITY = ((0, 1.0), (1, 1.0), (2, 1.0))


def parse_axes(text):
    """'x,y,z'-style world-to-camera axis mapping, e.g. '-y,x,z' (camera x = -world y)."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 3:
        raise ValueError(f"axes {text!r}: expected three comma-separated axes like -y,x,z")
    out = []
    for p in parts:
        sign = -1.0 if p.startswith("-") else 1.0
        name = p.lstrip("+-")
        if name not in ("x", "y", "z"):
            raise ValueError(f"axes {text!r}: {p!r} is not +-x, +-y or +-z")
        out.append(("xyz".index(name), sign))
    if sorted(a for a, _ in out) != [0, 1, 2]:
        raise ValueError(f"axes {text!r}: each of x, y, z must appear once")
    return tuple(out)


def read_split(folder, split):
    """(source name, target index) pairs of `split.txt`."""
    path = os.path.join(folder, f"{split}.txt")
    pairs = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            fields = line.split()
            if not fields:
                continue
            if len(fields) != 3:
                raise ValueError(f"{path}:{n}: expected 'scene room index', got {line!r}")
            pairs.append((f"{fields[0]}_{fields[1]}", int(fields[2])))
    return pairs


def read_camera(path):
    """Camera position, metres."""
    with open(path) as f:
        values = [float(x) for x in f.read().split()[:3]]
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"{path}: expected 'x y z' in millimetres")
    return np.array(values) / 1000.0


def block_mean(a, factor):
    """Area-average an (H, W, ...) array by a whole factor: pnvs-core's `downsample_area`."""
    if factor == 1:
        return a
    h, w = a.shape[:2]
    if h % factor or w % factor:
        raise ValueError(f"{w}x{h} is not divisible by {factor}")
    return a.reshape(h // factor, factor, w // factor, factor, *a.shape[2:]).mean(axis=(1, 3))


def depth_median(a, factor):
    """Reduce an (H, W) float32 depth map by a whole factor: pnvs-core's `downsample_depth`.

    Each block becomes the lower median of its valid readings (finite and positive), 0 when it
    has none: a reading of the surface covering most of the block, never a point floating between
    a foreground edge and the wall behind it (the mean) nor a foreground-biased one (the minimum).
    """
    a = np.asarray(a, dtype=np.float32)
    if factor == 1:
        return a
    h, w = a.shape
    if h % factor or w % factor:
        raise ValueError(f"{w}x{h} is not divisible by {factor}")
    blocks = a.reshape(h // factor, factor, w // factor, factor).transpose(0, 2, 1, 3)
    blocks = blocks.reshape(h // factor, w // factor, factor * factor)
    valid = np.isfinite(blocks) & (blocks > 0)
    count = valid.sum(axis=2)
    ordered = np.sort(np.where(valid, blocks, np.inf), axis=2)
    pick = np.maximum(count - 1, 0) // 2
    median = np.take_along_axis(ordered, pick[..., None], axis=2)[..., 0]
    return np.where(count > 0, median, 0.0).astype(np.float32)


def free_floor_mask(depth, camera_height):
    """The free floor of a view, (1, H, W) float32 in {0, 1}: per column, the pixels from the
    bottom row up to the first one that is not on the floor plane (`camera_height` below the
    camera, within 3 cm or 2 % of the distance: a reduced map's reading comes from anywhere in
    its block). Pixels without a reading end the floor."""
    d = depth[0].astype(np.float64)
    h = d.shape[0]
    lat = (0.5 - (np.arange(h) + 0.5) / h) * np.pi
    z = d * np.sin(lat)[:, None]
    floor = (d > 0) & (np.abs(z + camera_height) < np.maximum(0.03, 0.02 * d)) & (lat[:, None] < 0)
    run = np.cumprod(floor[::-1], axis=0)[::-1]
    return run.astype(np.float32)[None]


def read_image(path, size):
    """RGB image as float32 (3, H, W) in [0, 1], block-averaged down to `size` (H, W)."""
    a = np.asarray(Image.open(path).convert("RGB"), dtype=np.float32) / 255.0
    a = block_mean(a, _factor(path, a.shape, size))
    return a.transpose(2, 0, 1)


def read_map(path, channels, size):
    """A layout map PNG (RGB boundary or grey corner map) as float32 (C, H, W) in [0, 1]."""
    img = Image.open(path)
    a = np.asarray(img.convert("RGB" if channels == 3 else "L"), dtype=np.float32) / 255.0
    a = block_mean(a, _factor(path, a.shape, size))
    return a.transpose(2, 0, 1) if channels == 3 else a[None]


def read_depth(path, size):
    """16-bit millimetre depth PNG as metres (1, H, W), reduced by `depth_median`; 0 = none."""
    a = np.asarray(Image.open(path), dtype=np.float32) / np.float32(1000.0)
    return depth_median(a, _factor(path, a.shape, size))[None]


def _factor(path, shape, size):
    h = shape[0]
    if h % size[0] or shape[1] * size[0] != size[1] * h:
        raise ValueError(f"{path}: {shape[1]}x{h} cannot be reduced to {size[1]}x{size[0]}")
    return h // size[0]


class PanoramaPairs(torch.utils.data.Dataset):
    """Source/target pairs of one or more PNVS set folders, loaded once into memory.

    Each item is a dict of float32 tensors: `source` (3, H, W), `source_depth` (1, H, W),
    `source_boundary` (3, H, W), `source_corner` (1, H, W), `target` (3, H, W),
    `target_depth` (1, H, W) when the set has it, `target_boundary`, `target_corner`, and
    `translation` (3,), metres, in the source camera frame, and the source's layout depths
    `source_layout_depth`, `source_perturbed_depth`, `source_scaled_depth`,
    `source_fitted_depth` (1, H, W) where the
    set has them, and the free floor of the source and (with its depth) the target,
    `source_free_floor`, `target_free_floor` (`free_floor_mask`).

    With `sources_only` the items keep the source's maps and the translation and leave the
    target's out: what G_D alone trains on, in a third of the memory (a source's maps are shared
    by its targets' items, each target's are its own), so three times the rooms fit.
    """

    def __init__(self, folders, split, size, axes=AXES_IDENTITY, augment=False, limit=None, seed=0,
                 photometric=False, sources_only=False):
        self.size = tuple(size)
        self.augment = augment
        self.photometric = photometric
        self.sources_only = sources_only
        self.rng = np.random.default_rng(seed)
        self.items = []
        self._sources = {}
        for folder in folders:
            pairs = read_split(folder, split)
            for source, index in pairs[:limit]:
                self.items.append(self._load(folder, source, index, axes))
        if not self.items:
            raise ValueError(f"no {split} samples in {folders}")

    def _load(self, folder, source, index, axes):
        p = lambda kind, name: os.path.join(folder, kind, name + ".png")  # noqa: E731
        name = f"{source}_{index}"
        src_cam = read_camera(os.path.join(folder, "source_camera", source + ".txt"))
        dst_cam = read_camera(os.path.join(folder, "target_camera", name + ".txt"))
        world = dst_cam - src_cam
        t = np.array([world[a] * s for a, s in axes], dtype=np.float32)
        key = (folder, source)
        if key not in self._sources:
            # A source has several targets: its maps are loaded (and kept) once.
            source_depth = read_depth(p("source_depth", source), self.size)
            self._sources[key] = {
                "source": read_image(p("source_image", source), self.size),
                "source_depth": source_depth,
                "source_free_floor": free_floor_mask(source_depth, src_cam[2]),
                "source_boundary": read_map(p("source_boundary", source), 3, self.size),
                "source_corner": read_map(p("source_corner", source), 1, self.size),
            }
            for prior in PRIORS:
                if os.path.exists(p(f"source_{prior}", source)):
                    self._sources[key][f"source_{prior}"] = read_depth(p(f"source_{prior}", source), self.size)
            self._sources[key] = {k: torch.from_numpy(v).half() for k, v in self._sources[key].items()}
        if self.sources_only:
            return {"name": name, **self._sources[key], "translation": t,
                    "camera_height": np.float32(src_cam[2])}
        item = {
            "name": name,
            **self._sources[key],
            "target": read_image(p("target_image", name), self.size),
            "target_boundary": read_map(p("target_boundary", name), 3, self.size),
            "target_corner": read_map(p("target_corner", name), 1, self.size),
            "translation": t,
            "camera_height": np.float32(src_cam[2]),
        }
        if os.path.exists(p("target_depth", name)):
            item["target_depth"] = read_depth(p("target_depth", name), self.size)
            item["target_free_floor"] = free_floor_mask(item["target_depth"], dst_cam[2])
        # Half precision keeps large sets in memory; maps and images are 8-bit anyway.
        return {k: (torch.from_numpy(v).half() if isinstance(v, np.ndarray) and v.ndim == 3 else v)
                for k, v in item.items()}

    def __len__(self):
        return len(self.items)

    def __getitem__(self, i):
        item = {k: (v.float() if torch.is_tensor(v) else v) for k, v in self.items[i].items()}
        item["translation"] = torch.as_tensor(item["translation"], dtype=torch.float32)
        if self.augment:
            k = int(self.rng.integers(self.size[1]))
            flip = bool(self.rng.integers(2))
            item = augment(item, k, flip)
        if self.photometric:
            item = photometric(item, self.rng)
        return item


PRIORS = ("layout_depth", "perturbed_depth", "scaled_depth", "fitted_depth")
IMAGE_KEYS = ("source", "source_depth", "source_boundary", "source_corner", "source_free_floor",
              "target", "target_depth", "target_boundary", "target_corner",
              "target_free_floor") + tuple(f"source_{p}" for p in PRIORS)


def augment(item, roll, flip):
    """Rolls every map of `item` by `roll` columns and optionally mirrors it left-right, turning
    the translation to match (a roll by k turns the camera by 2 pi k / W about the vertical)."""
    out = dict(item)
    t = item["translation"].clone()
    if flip:
        for key in IMAGE_KEYS:
            if key in out:
                out[key] = torch.flip(out[key], dims=(-1,))
        t[0] = -t[0]
    if roll:
        width = item["source"].shape[-1]
        for key in IMAGE_KEYS:
            if key in out:
                out[key] = torch.roll(out[key], roll, dims=-1)
        delta = 2 * math.pi * roll / width
        x, y = float(t[0]), float(t[1])
        t[0] = x * math.cos(delta) + y * math.sin(delta)
        t[1] = y * math.cos(delta) - x * math.sin(delta)
    out["translation"] = t
    return out


PHOTOMETRIC_KEYS = ("source", "target")


def photometric(item, rng):
    """The source and target images of `item` as another camera might have taken them: one
    exposure gain, white balance, gamma and contrast for both (they show the same room under the
    same light), then sensor noise of its own for each, clamped to [0, 1]. The maps the losses
    read (depth, layout, masks) are left as they are. For the structure stage: G_D and G_L
    should read a room's shape, not the renderer's exact colours; the synthesis stage's target
    is the ground truth and must not be changed."""
    gain = math.exp(rng.uniform(-0.3, 0.3))
    balance = np.exp(rng.uniform(-0.08, 0.08, size=3)).astype(np.float32)
    gamma = math.exp(rng.uniform(-0.25, 0.25))
    contrast = math.exp(rng.uniform(-0.2, 0.2))
    noise = rng.uniform(0.0, 0.015) if rng.random() < 0.5 else 0.0
    out = dict(item)
    for key in PHOTOMETRIC_KEYS:
        if key not in out:
            continue
        x = out[key].clamp(0.0, 1.0) ** gamma
        x = x * gain * torch.from_numpy(balance)[:, None, None]
        mean = x.mean()
        x = mean + contrast * (x - mean)
        if noise > 0.0:
            generator = torch.Generator().manual_seed(int(rng.integers(2**31)))
            x = x + noise * torch.randn(x.shape, generator=generator)
        out[key] = x.clamp(0.0, 1.0)
    return out

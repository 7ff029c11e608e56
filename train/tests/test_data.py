"""The dataset reader and the panorama augmentations keep the geometry consistent."""

import os


import numpy as np
import pytest
import torch

from pnvs_train import data
from pnvs_train.data import block_mean, depth_median
from pnvs_train.splat import splat


def warped_error(item):
    """Mean absolute error of the ground-truth-depth splat against the target, where covered."""
    out, w = splat(item["source"][None], item["source_depth"][None], item["translation"][None],
                   item["target"].shape[-2:])
    mask = (w[0, 0] > 0.05)
    return (out[0] - item["target"]).abs().mean(0)[mask].mean().item(), mask.float().mean().item()


def test_reader_loads_the_sample(sample_sets):
    ds = data.PanoramaPairs(sample_sets, "train", (128, 256))
    item = ds[0]
    assert item["source"].shape == (3, 128, 256) and item["target_boundary"].shape == (3, 128, 256)
    assert 0.0 <= float(item["source"].min()) and float(item["source"].max()) <= 1.0
    assert float(item["source_depth"].max()) > 1.0
    assert float(item["target_corner"].max()) > 0.9
    # The downsampled reader works on the same files.
    small = data.PanoramaPairs(sample_sets[:1], "train", (64, 128), limit=1)
    assert small[0]["source"].shape == (3, 64, 128)
    with pytest.raises(ValueError):
        data.PanoramaPairs(sample_sets[:1], "train", (100, 200))


def test_sources_only_keeps_the_sources_maps_and_no_target(sample_sets):
    full = data.PanoramaPairs(sample_sets, "train", (128, 256))
    lean = data.PanoramaPairs(sample_sets, "train", (128, 256), sources_only=True)
    assert len(lean) == len(full)
    for i in (0, len(full) - 1):
        a, b = full[i], lean[i]
        assert not any(k.startswith("target") for k in b)
        assert set(b) == {k for k in a if not k.startswith("target")}
        for k in b:
            if torch.is_tensor(b[k]):
                assert torch.equal(a[k], b[k]), k


@pytest.mark.parametrize("roll,flip", [(37, False), (0, True), (200, True)])
def test_augmentations_keep_source_and_target_consistent(sample_sets, roll, flip):
    ds = data.PanoramaPairs(sample_sets[1:], "train", (128, 256), limit=1)
    item = ds[0]
    before, coverage = warped_error(item)
    after, coverage_after = warped_error(data.augment(item, roll, flip))
    assert before < 0.08
    assert abs(after - before) < 0.01 and abs(coverage - coverage_after) < 0.01
    # A wrong turn of the translation breaks the agreement (the test can fail).
    wrong = data.augment(item, roll, flip)
    wrong["translation"] = item["translation"].clone()
    wrong["translation"][0] += 0.8
    assert warped_error(wrong)[0] > before + 0.01


def test_axes():
    assert data.parse_axes("-y,x,z") == ((1, -1.0), (0, 1.0), (2, 1.0))
    for bad in ("x,y", "x,x,z", "x,y,w"):
        with pytest.raises(ValueError):
            data.parse_axes(bad)


def _golden(name):
    path = os.path.join(os.path.dirname(__file__), "golden", f"downsample_{name}.npy")
    return np.load(path)


@pytest.mark.parametrize("factor", [2, 4])
def test_downsampling_matches_the_core(factor):
    """Colour and depth are reduced exactly as pnvs-core does (golden files the Rust tests write)."""
    colour = _golden("colour_input")  # (3, H, W)
    ours = block_mean(colour.transpose(1, 2, 0), factor).transpose(2, 0, 1)
    assert np.abs(ours - _golden(f"colour_x{factor}")).max() <= 1e-6
    depth = _golden("depth_input")[0]
    expected = _golden(f"depth_x{factor}")[0]
    assert np.array_equal(depth_median(depth, factor), expected)
    # The files are not trivial: some blocks have no reading, and the median is not the mean.
    assert (expected == 0).any() and (expected > 0).mean() > 0.9
    valid = np.where(depth > 0, depth, np.nan).reshape(
        depth.shape[0] // factor, factor, depth.shape[1] // factor, factor
    )
    with np.errstate(all="ignore"):
        mean = np.nanmean(valid, axis=(1, 3))
    assert np.nanmax(np.abs(np.nan_to_num(mean) - expected)) > 0.1


def test_photometric_changes_the_images_only(sample_sets):
    item = data.PanoramaPairs(sample_sets[:1], "train", (128, 256), limit=1)[0]
    rng = np.random.default_rng(3)
    changed = [data.photometric(item, rng) for _ in range(8)]
    for out in changed:
        for key in ("source", "target"):
            assert 0.0 <= float(out[key].min()) and float(out[key].max()) <= 1.0
            assert out[key].shape == item[key].shape
        for key in ("source_depth", "source_boundary", "target_corner"):
            assert torch.equal(out[key], item[key])
    # Each draw is another camera; the same seed draws the same ones.
    diffs = [float((out["source"] - item["source"]).abs().mean()) for out in changed]
    assert min(diffs) > 1e-3 and max(diffs) > 0.02
    again = data.photometric(item, np.random.default_rng(3))
    assert torch.equal(again["source"], changed[0]["source"])
    # Source and target share the exposure: their mean brightness moves the same way.
    gain = [float(out["source"].mean() / item["source"].mean()) for out in changed]
    gain_t = [float(out["target"].mean() / item["target"].mean()) for out in changed]
    assert np.corrcoef(gain, gain_t)[0, 1] > 0.9


def test_photometric_is_for_the_structure_stage_only():
    from pnvs_train import train
    with pytest.raises(SystemExit):
        train.arguments(["synthesis", "--data", "x", "--out", "y", "--photometric"])
    assert train.arguments(["structure", "--data", "x", "--out", "y", "--photometric"]).photometric


def test_sources_only_is_for_g_d_alone():
    from pnvs_train import train
    with pytest.raises(SystemExit):
        train.arguments(["structure", "--data", "x", "--out", "y", "--sources-only"])
    args = train.arguments(["structure", "--data", "x", "--out", "y", "--depth-only",
                            "--sources-only"])
    assert args.sources_only and "sources_only" in train.config(args)

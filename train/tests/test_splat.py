"""The training splat equals pnvs-core's on the golden files the Rust tests write."""

import os

import numpy as np
import pytest
import torch

from pnvs_train.splat import splat

GOLDEN = os.path.join(os.path.dirname(__file__), "golden")


def cases():
    with open(os.path.join(GOLDEN, "cases.txt")) as f:
        return [line.split() for line in f if line.strip()]


def load(name, what):
    return torch.from_numpy(np.load(os.path.join(GOLDEN, f"{name}_{what}.npy")))


@pytest.mark.parametrize("name,height,width,weight_depth", cases())
def test_matches_the_core(name, height, width, weight_depth):
    features = load(name, "features")[None]
    depth = load(name, "depth")[None]
    t = load(name, "translation")[None].double()
    out, total = splat(features, depth, t, (int(height), int(width)), weight_depth=weight_depth)
    assert (out[0] - load(name, "splat")).abs().max().item() <= 1e-5
    # Sums of up to ~16 weights in float32, accumulated in different orders: relative 1e-5.
    expected = load(name, "weights")
    assert ((total[0] - expected).abs() / expected.clamp_min(1.0)).max().item() <= 1e-5
    # The files are not trivial: something landed, and something did not.
    assert (total > 0).float().mean() > 0.3


def test_gradients_reach_features_and_depth():
    name = "diagonal"
    features = load(name, "features")[None].requires_grad_()
    depth = load(name, "depth")[None].requires_grad_()
    t = load(name, "translation")[None]
    out, _ = splat(features, depth, t, (32, 64))
    out.square().sum().backward()
    assert features.grad.abs().sum() > 0 and depth.grad.abs().sum() > 0
    assert torch.isfinite(depth.grad).all()


def test_bad_depth_is_skipped_and_bad_shapes_fail():
    f = torch.ones(1, 2, 4, 8)
    d = torch.ones(1, 1, 4, 8)
    d[0, 0, 0, :4] = float("nan")
    d[0, 0, 1, :4] = 0.0
    out, total = splat(f, d, torch.zeros(1, 3), (4, 8))
    assert torch.isfinite(out).all() and torch.isfinite(total).all()
    with pytest.raises(ValueError):
        splat(torch.ones(1, 2, 4, 6), torch.ones(1, 1, 4, 6), torch.zeros(1, 3), (4, 8))
    with pytest.raises(ValueError):
        splat(f, d, torch.zeros(2, 3), (4, 8))

"""The free floor: the label read from a depth map, and the rows and prior held to pnvs-core by
golden files (`tests/tests/splat_golden.rs` writes them)."""

import math
import os

import numpy as np
import torch

from pnvs_train import data, nets

GOLDEN = os.path.join(os.path.dirname(__file__), "golden")


def _golden(name):
    return torch.from_numpy(np.load(os.path.join(GOLDEN, f"free_floor_{name}.npy")))


def test_rows_and_depth_match_the_core():
    mask, room = _golden("mask"), _golden("room")
    rows = nets.free_floor_rows(mask[None])
    assert torch.abs(rows[0] - _golden("rows")).max() <= 1e-4
    prior = nets.free_floor_depth(room[None], rows, torch.tensor([1.5]))
    worst = torch.abs(prior[0] - _golden("depth")).max()
    assert worst <= 1e-4, f"differs from pnvs-core by {worst}"
    assert (prior[0] < room).any(), "the golden case stands something on the floor"


def test_mask_of_a_box_on_the_floor():
    # A flat floor 1.5 m below the camera, and in columns 10..20 a box whose front face stands
    # 2 m away: the free floor ends at the row whose floor point is 2 m away.
    h, w, cam = 64, 128, 1.5
    lat = (0.5 - (np.arange(h) + 0.5) / h) * np.pi
    depth = np.full((h, w), 5.0, dtype=np.float32)
    below = lat < 0
    depth[below] = np.minimum(5.0, cam / np.sin(-lat[below]))[:, None]
    face = 2.0 / np.cos(lat)
    depth[:, 10:20] = np.where((lat[:, None] < 0) & (face[:, None] < cam / np.sin(-np.minimum(lat, -1e-9))[:, None]),
                               face[:, None], depth[:, 10:20])
    mask = data.free_floor_mask(depth[None], cam)
    rows = nets.free_floor_rows(torch.from_numpy(mask)[None])[0].numpy()
    contact = h * (0.5 + math.atan(cam / 2.0) / math.pi)  # the row of the floor 2 m away
    assert np.all(np.abs(rows[10:20] - contact) <= 1.0)
    # Elsewhere the floor is seen up to the wall 5 m away.
    wall = h * (0.5 + math.atan(cam / math.sqrt(25.0 - cam * cam)) / math.pi)
    assert np.all(np.abs(rows[30:] - wall) <= 1.0)
    prior = nets.free_floor_depth(torch.from_numpy(depth)[None, None], torch.from_numpy(rows)[None],
                                  torch.tensor([cam]))[0, 0].numpy()
    j = int(contact) - 2  # on the face, just above its foot
    assert abs(prior[j, 15] - 2.0 / math.cos(lat[j])) <= 0.1
    assert prior[j, 60] == depth[j, 60]

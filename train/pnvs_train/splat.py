"""Differentiable forward splatting with the soft z-buffer (the paper's Eq. 4).

The same formula as `pnvs_core::splat` with its defaults (`ZBuffer::Soft { d_max }`, either
`WeightDepth`), held equal to it by golden files the Rust tests write (`tests/golden/`): every
source pixel centre, at its depth, moves into the target camera (`P - t`) and lands at a
continuous target position; its features go to the four neighbouring target pixel centres with
bilinear weights times `exp(-D / d_max)`, and `F_t = sum(w F) / (sum(w) + eps)`.

Geometry runs in float64 (float32 cannot place a point to 1e-4 px near u = 1000), weights and
features in the features' dtype. Neighbours wrap across the seam; above the first row of column i
is the first row of column i + W/2 (and likewise below the last row). Points with a non-finite or
non-positive depth, a non-finite feature, or within 1e-9 m of the target camera are skipped.
Gradients flow to the features and, through the positions and the z-buffer weight, to the depth.
"""

import math

import torch

MIN_DISTANCE = 1e-9
MIN_WEIGHT = torch.finfo(torch.float32).tiny


def pixel_directions(height, width, dtype=torch.float64, device=None):
    """Unit directions of the pixel centres, (3, H, W): x right, y forward, z up."""
    u = torch.arange(width, dtype=dtype, device=device) + 0.5
    v = torch.arange(height, dtype=dtype, device=device) + 0.5
    lon = (u / width - 0.5) * (2 * math.pi)
    lat = (0.5 - v / height) * math.pi
    lat, lon = torch.meshgrid(lat, lon, indexing="ij")
    return torch.stack((torch.cos(lat) * torch.sin(lon), torch.cos(lat) * torch.cos(lon), torch.sin(lat)))


def _neighbours(u, v, width, height):
    """The four target pixels around continuous positions (u, v) and their bilinear weights."""
    x = u - 0.5
    y = v - 0.5
    fi = torch.floor(x)
    fj = torch.floor(y)
    fx = x - fi
    fy = y - fj
    i0 = fi.long()
    j0 = fj.long()

    def at(i, j):
        above = j < 0
        below = j >= height
        i = torch.where(above | below, i + width // 2, i)
        j = torch.where(above, -1 - j, torch.where(below, 2 * height - 1 - j, j))
        return j * width + torch.remainder(i, width)

    index = torch.stack((at(i0, j0), at(i0 + 1, j0), at(i0, j0 + 1), at(i0 + 1, j0 + 1)))
    return index, fx, fy


def splat(features, depth, translation, target_size, d_max=10.0, eps=1e-8, weight_depth="target"):
    """Splats source features into the target camera.

    features: (N, C, Hs, Ws); depth: (N, 1, Hs, Ws) or (N, Hs, Ws), metres; translation: (N, 3),
    metres, camera frame (x right, y forward, z up); target_size: (Ht, Wt), Wt = 2 Ht.
    Returns (F_t (N, C, Ht, Wt), sum of weights (N, 1, Ht, Wt)).
    """
    if weight_depth not in ("target", "source"):
        raise ValueError(f"weight_depth must be 'target' or 'source', not {weight_depth!r}")
    n, c, hs, ws = features.shape
    ht, wt = target_size
    if ws != 2 * hs or wt != 2 * ht or hs <= 0 or ht <= 0:
        raise ValueError(f"grids must be W = 2H: source {hs}x{ws}, target {ht}x{wt}")
    depth = depth.reshape(n, hs * ws)
    if translation.shape != (n, 3):
        raise ValueError(f"translation must be ({n}, 3), not {tuple(translation.shape)}")
    dirs = pixel_directions(hs, ws, device=features.device).reshape(3, 1, hs * ws)
    d64 = depth.double()
    points = dirs * d64.unsqueeze(0) - translation.double().t().unsqueeze(-1)  # (3, N, P)
    qx, qy, qz = points[0], points[1], points[2]
    horizontal2 = qx * qx + qy * qy
    distance = torch.sqrt(horizontal2 + qz * qz)
    flat = features.reshape(n, c, hs * ws)
    ok = torch.isfinite(depth) & (depth > 0) & (distance >= MIN_DISTANCE) & torch.isfinite(distance)
    ok &= torch.isfinite(flat).all(dim=1)
    safe = torch.where(ok, distance, torch.ones_like(distance))
    lon = torch.atan2(qx, qy)
    lat = torch.atan2(qz, torch.sqrt(horizontal2))
    u = torch.remainder((lon / (2 * math.pi) + 0.5) * wt, wt)
    v = (0.5 - lat / math.pi) * ht
    u = torch.where(ok, u, torch.zeros_like(u))
    v = torch.where(ok, v, torch.zeros_like(v))
    index, fx, fy = _neighbours(u, v, wt, ht)
    fx = fx.to(features.dtype)
    fy = fy.to(features.dtype)
    bilinear = torch.stack(((1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy))
    d = (safe if weight_depth == "target" else torch.where(ok, d64, torch.ones_like(d64))).to(features.dtype)
    weight = bilinear * torch.exp(-d / d_max).unsqueeze(0)
    weight = torch.where((weight >= MIN_WEIGHT) & ok.unsqueeze(0), weight, torch.zeros_like(weight))
    weight = weight.permute(1, 0, 2).reshape(n, 4 * hs * ws)
    index = index.permute(1, 0, 2).reshape(n, 4 * hs * ws)
    values = torch.where(ok.unsqueeze(1), flat, torch.zeros_like(flat)).repeat(1, 1, 4)
    total = features.new_zeros(n, ht * wt).scatter_add(1, index, weight)
    out = features.new_zeros(n, c, ht * wt).scatter_add(
        2, index.unsqueeze(1).expand(n, c, -1), values * weight.unsqueeze(1)
    )
    out = out / (total.unsqueeze(1) + eps)
    return out.reshape(n, c, ht, wt), total.reshape(n, 1, ht, wt)

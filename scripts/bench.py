"""Reference implementations next to `pnvs bench`, on the same inputs, in the same run.

    python scripts/bench.py DIR        # DIR written by `pnvs bench --out DIR`

Prints a Markdown table: the splat against a direct PyTorch implementation (the index_add_
scatter a researcher would write, float32), the training package's PyTorch splat (float64
geometry like pnvs, scatter_add) and a NumPy one (np.bincount), on one and two threads,
with the largest difference from pnvs's output; the copy bandwidth and the fraction of it the
splat reaches; the layout maps against a Python drawing that samples the 3D boundary segments,
rasterizes them and blurs them (HorizonNet's and LayoutNet's way); each network in tract against
onnxruntime on the same tensors, one thread each, with the largest difference of the outputs.
"""

import json
import math
import statistics
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import onnxruntime as ort
import torch
from scipy.ndimage import gaussian_filter1d

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "train"))
from pnvs_train.splat import splat as splat_training  # noqa: E402  (float64 geometry, scatter_add)
# The bench scene of tools/src/bench.rs.
ROOM = np.array([[-2.0, -1.5], [3.0, -1.5], [3.0, 0.5], [1.0, 0.5], [1.0, 2.5], [-2.0, 2.5]])
FLOOR, CEILING = -1.6, 1.2
T = np.array([0.6, 0.8, 0.0])
SOURCE, TARGET = 512, 256


def timed(runs, f):
    """Median seconds of `runs` calls after one untimed call, and the last result."""
    out = f()
    seconds = []
    for _ in range(runs):
        start = time.perf_counter()
        out = f()
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds), out


def features(c, h):
    k = np.arange(c * h * 2 * h, dtype=np.uint64)
    return ((k * np.uint64(2654435761)) % np.uint64(1000)).astype(np.float32).reshape(c, h, 2 * h) / np.float32(1000)


def footprint(depth, xp):
    """Target pixel indices (4, P) and weights (4, P) of every source pixel, float32 geometry,
    in NumPy (xp = np) or PyTorch (xp = torch)."""
    hs, ws = depth.shape
    ht, wt = TARGET, 2 * TARGET
    f32 = np.float32 if xp is np else torch.float32
    ar = (lambda n: np.arange(n, dtype=np.float32)) if xp is np else (lambda n: torch.arange(n, dtype=f32))
    lon = ((ar(ws) + 0.5) / ws - 0.5) * (2 * math.pi)
    lat = (0.5 - (ar(hs) + 0.5) / hs) * math.pi
    if xp is np:
        lat, lon = np.meshgrid(lat, lon, indexing="ij")
    else:
        lat, lon = torch.meshgrid(lat, lon, indexing="ij")
    x = xp.cos(lat) * xp.sin(lon) * depth - float(T[0])
    y = xp.cos(lat) * xp.cos(lon) * depth - float(T[1])
    z = xp.sin(lat) * depth - float(T[2])
    dist = xp.sqrt(x * x + y * y + z * z)
    u = ((xp.arctan2(x, y) if xp is np else torch.atan2(x, y)) / (2 * math.pi) + 0.5) * wt
    v = (0.5 - (xp.arctan2(z, xp.sqrt(x * x + y * y)) if xp is np else torch.atan2(z, torch.sqrt(x * x + y * y))) / math.pi) * ht
    fu, fv = xp.floor(u - 0.5), xp.floor(v - 0.5)
    fx, fy = u - 0.5 - fu, v - 0.5 - fv
    i0 = fu.astype(np.int64) if xp is np else fu.long()
    j0 = fv.astype(np.int64) if xp is np else fv.long()
    index, weight = [], []
    z_weight = xp.exp(-dist / 10.0)
    for di, dj, b in ((0, 0, (1 - fx) * (1 - fy)), (1, 0, fx * (1 - fy)), (0, 1, (1 - fx) * fy), (1, 1, fx * fy)):
        i, j = i0 + di, j0 + dj
        # Across a pole: the opposite column; across the seam: wrap.
        above, below = j < 0, j >= ht
        i = xp.where(above | below, i + wt // 2, i)
        j = xp.where(above, -1 - j, xp.where(below, 2 * ht - 1 - j, j))
        index.append((j * wt + i % wt).reshape(-1))
        weight.append((b * z_weight).reshape(-1))
    return xp.stack(index), xp.stack(weight)


def splat_torch(feat, depth):
    index, weight = footprint(depth, torch)
    c = feat.shape[0]
    n = TARGET * 2 * TARGET
    flat = feat.reshape(c, -1)
    out = torch.zeros(c, n)
    total = torch.zeros(n)
    for k in range(4):
        total.index_add_(0, index[k], weight[k])
        out.index_add_(1, index[k], flat * weight[k])
    return out / (total + 1e-8), total


def splat_numpy(feat, depth, threads):
    index, weight = footprint(depth, np)
    c = feat.shape[0]
    n = TARGET * 2 * TARGET
    flat_index = index.reshape(-1)
    flat_weight = weight.reshape(-1)
    total = np.bincount(flat_index, weights=flat_weight, minlength=n)

    def channel(k):
        values = np.tile(feat[k].reshape(-1), 4)
        return np.bincount(flat_index, weights=values * flat_weight, minlength=n)

    with ThreadPoolExecutor(threads) as pool:
        out = np.stack(list(pool.map(channel, range(c))))
    return (out / (total + 1e-8)).astype(np.float32), total.astype(np.float32)


def project(p):
    """(u, v) of camera-frame points (..., 3) on the 256x512 grid."""
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    u = (np.arctan2(x, y) / (2 * math.pi) + 0.5) * 2 * TARGET
    v = (0.5 - np.arctan2(z, np.hypot(x, y)) / math.pi) * TARGET
    return u, v


def maps_reference(sigma=1.5, samples=512):
    """B (3, H, W) and C (H, W) of the moved room: sample every boundary segment in 3D, project,
    rasterize, blur by sigma (wrapping in u), peak 1."""
    h, w = TARGET, 2 * TARGET
    corners = ROOM - T[:2]
    fz, cz = FLOOR - T[2], CEILING - T[2]
    maps = np.zeros((4, h, w), np.float32)
    s = np.linspace(0.0, 1.0, samples)[:, None]
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        xy = a + s * (b - a)
        for channel, zc in ((1, cz), (2, fz)):
            u, v = project(np.column_stack([xy, np.full(samples, zc)]))
            maps[channel, np.clip(v.astype(int), 0, h - 1), u.astype(int) % w] = 1
    for a in corners:
        zs = np.linspace(fz, cz, samples)
        u, v = project(np.column_stack([np.tile(a, (samples, 1)), zs]))
        maps[0, np.clip(v.astype(int), 0, h - 1), u.astype(int) % w] = 1
        for zc in (cz, fz):
            u, v = project(np.array([a[0], a[1], zc]))
            maps[3, min(int(v), h - 1), int(u) % w] = 1
    maps = gaussian_filter1d(maps, sigma, axis=2, mode="wrap", truncate=4.0)
    maps = gaussian_filter1d(maps, sigma, axis=1, mode="constant", truncate=4.0)
    peak = maps.reshape(4, -1).max(axis=1)
    return maps / np.maximum(peak, 1e-12)[:, None, None]


def main():
    out = Path(sys.argv[1])
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    pnvs = json.loads((out / "pnvs.json").read_text())
    depth = np.load(out / "splat_depth.npy")
    rows = []
    bw = pnvs["bandwidth"]
    rows.append(("copy bandwidth (read + write), 1 / 2 threads", f"{bw['1'] / 1e9:.1f} / {bw['2'] / 1e9:.1f} GB/s", "", "", "", ""))

    for c in (1, 3, 64):
        p = pnvs["splat"][str(c)]
        feat = features(c, SOURCE)
        ours = np.load(out / f"splat_c{c}.npy").reshape(c, -1)
        ours_w = np.load(out / f"splat_c{c}_weights.npy").reshape(-1)
        for threads in (1, 2):
            torch.set_num_threads(threads)
            ft, dt = torch.from_numpy(feat), torch.from_numpy(depth)
            s_torch, (o_torch, w_torch) = timed(runs, lambda: splat_torch(ft, dt))
            s_np, (o_np, w_np) = timed(runs, lambda: splat_numpy(feat, depth, threads))
            t64 = torch.from_numpy(T[None].copy())
            s_64, (o_64, _) = timed(runs, lambda: splat_training(ft[None], dt[None], t64, (TARGET, 2 * TARGET)))
            # Differences where a target pixel has weight (float32 geometry moves points by
            # ~1e-4 px near the seam: the normalized values differ by about as much).
            mask = ours_w > 1e-3
            d_torch = float(np.abs(o_torch.numpy()[:, mask] - ours[:, mask]).max())
            d_np = float(np.abs(o_np[:, mask] - ours[:, mask]).max())
            d_64 = float(np.abs(o_64[0].reshape(c, -1).numpy()[:, mask] - ours[:, mask]).max())
            mine = p[str(threads)]
            achieved = p["bytes"] / mine / 1e9
            rows.append((
                f"splat C = {c}, {threads} thread{'s' if threads > 1 else ''} (pnvs {achieved:.1f} GB/s, {100 * p['bytes'] / mine / bw[str(threads)]:.0f} % of copy)",
                f"{1e3 * mine:.1f} ms",
                f"{1e3 * s_torch:.1f} ms ({s_torch / mine:.1f}×; max diff {d_torch:.1e})",
                f"{1e3 * s_64:.1f} ms ({s_64 / mine:.1f}×; max diff {d_64:.1e})",
                f"{1e3 * s_np:.1f} ms ({s_np / mine:.1f}×; max diff {d_np:.1e})",
                "",
            ))

    s_maps, ref = timed(runs, maps_reference)
    b = np.load(out / "maps_boundary.npy")
    c_map = np.load(out / "maps_corner.npy")
    ours_maps = np.concatenate([b, c_map[None]])
    corr = [float(np.corrcoef(ours_maps[k].ravel(), ref[k].ravel())[0, 1]) for k in range(4)]
    m = pnvs["maps"]
    rows.append((
        "layout maps B + C, 256×512 (1 / 2 threads)",
        f"{1e3 * m['1']:.2f} / {1e3 * m['2']:.2f} ms",
        "",
        "",
        f"{1e3 * s_maps:.1f} ms ({s_maps / m['1']:.0f}×; correlation {min(corr):.2f}–{max(corr):.2f})",
        "",
    ))

    for name, net in pnvs["networks"].items():
        options = ort.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        session = ort.InferenceSession(str(ROOT / "models" / f"{name}.onnx"), options, providers=["CPUExecutionProvider"])
        feeds = {i.name: np.load(out / f"{name}_in{k}.npy") for k, i in enumerate(session.get_inputs())}
        s_ort, outputs = timed(runs, lambda: session.run(None, feeds))
        diff = max(float(np.abs(o - np.load(out / f"{name}_out{k}.npy")).max()) for k, o in enumerate(outputs))
        rows.append((
            f"{name}.onnx, 1 thread",
            f"{1e3 * net['seconds']:.1f} ms (tract)",
            "",
            "",
            "",
            f"{1e3 * s_ort:.1f} ms (tract {net['seconds'] / s_ort:.2f}×; max diff {diff:.1e})",
        ))

    print(f"torch {torch.__version__}, numpy {np.__version__}, onnxruntime {ort.__version__}; medians of {runs} (pnvs: of {pnvs['runs']})\n")
    print("| benchmark | pnvs | PyTorch, float32 (index_add_) | PyTorch, float64 geometry (training splat) | NumPy / Python | onnxruntime |")
    print("|---|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()

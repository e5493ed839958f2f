"""numpy reference timings for the operations benchmarked in crates/taxpose-core/benches.

Same sizes as the criterion benches: weighted Procrustes on 512 points (single and a batch of
10,000), FPS 100k -> 512 and 20k -> 1024, voxel grid and radius outlier removal on 100k points.
Run: python benchmarks/numpy_core_ops.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np


def surface_cloud(n: int, rng: np.random.Generator) -> np.ndarray:
    """A table plane, box surfaces and a sphere with 1 mm noise, like the Rust bench."""
    plane = np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(-0.4, 0.4, n), rng.normal(0, 1e-3, n)])
    k = n // 5
    d = rng.normal(size=(k, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    sphere = np.array([0.2, -0.2, 0.04]) + 0.04 * d
    pts = plane.copy()
    pts[:k] = sphere
    return pts.astype(np.float32)


def procrustes(src: np.ndarray, dst: np.ndarray, w: np.ndarray) -> np.ndarray:
    w = w / w.sum()
    cs, cd = w @ src, w @ dst
    h = (src - cs).T @ ((dst - cd) * w[:, None])
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = r, cd - r @ cs
    return t


def procrustes_batch(src: np.ndarray, dst: np.ndarray, w: np.ndarray) -> np.ndarray:
    w = w / w.sum(axis=1, keepdims=True)
    cs = np.einsum("bn,bnk->bk", w, src)
    cd = np.einsum("bn,bnk->bk", w, dst)
    h = np.einsum("bn,bni,bnj->bij", w, src - cs[:, None], dst - cd[:, None], optimize=True)
    u, _, vt = np.linalg.svd(h)
    v = np.transpose(vt, (0, 2, 1))
    d = np.sign(np.linalg.det(v @ np.transpose(u, (0, 2, 1))))
    diag = np.ones((len(h), 3))
    diag[:, 2] = d
    return (v * diag[:, None, :]) @ np.transpose(u, (0, 2, 1))


def fps(points: np.ndarray, k: int, start: int = 0) -> np.ndarray:
    x, y, z = (np.ascontiguousarray(points[:, i]) for i in range(3))
    dist = np.full(len(points), np.inf, dtype=np.float32)
    tmp = np.empty_like(dist)
    out = np.empty(k, dtype=np.int64)
    cur = start
    for i in range(k):
        out[i] = cur
        np.subtract(x, x[cur], out=tmp)
        d = tmp * tmp
        np.subtract(y, y[cur], out=tmp)
        d += tmp * tmp
        np.subtract(z, z[cur], out=tmp)
        d += tmp * tmp
        np.minimum(dist, d, out=dist)
        cur = int(np.argmax(dist))
    return out


def voxel(points: np.ndarray, size: float) -> np.ndarray:
    keys = np.floor(points / size).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return np.sort(first)


def outliers(points: np.ndarray, radius: float) -> np.ndarray:
    # A grid hash of cell size `radius`: a point is kept if any other point lies within radius
    # in its 27-cell neighbourhood. Pure numpy has no k-d tree, this is the usual workaround.
    cells = np.floor(points / radius).astype(np.int64)
    order = np.lexsort(cells.T[::-1])
    sorted_cells = cells[order]
    keep = np.zeros(len(points), dtype=bool)
    uniq, start, counts = np.unique(sorted_cells, axis=0, return_index=True, return_counts=True)
    lookup = {tuple(c): (s, n) for c, s, n in zip(uniq, start, counts, strict=True)}
    offsets = np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1])).T.reshape(-1, 3)
    for c, s, n in zip(uniq, start, counts, strict=True):
        idx = order[s : s + n]
        near = [lookup[t] for t in map(tuple, c + offsets) if t in lookup]
        cand = [order[s0 : s0 + n0] for s0, n0 in near]
        others = points[np.concatenate(cand)]
        d2 = ((points[idx, None, :] - others[None, :, :]) ** 2).sum(-1)
        keep[idx] = (d2 <= radius * radius).sum(1) > 1
    return np.nonzero(keep)[0]


def repeat_times(fn: Callable[[], object], repeats: int) -> list[float]:
    """Seconds of ``repeats`` calls of ``fn`` after one warm-up call."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return times


def timeit(name: str, fn: Callable[[], object], repeats: int) -> None:
    times = repeat_times(fn, repeats)
    print(f"{name:<32} median {np.median(times) * 1e3:9.3f} ms  (min {min(times) * 1e3:.3f} ms)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    src = rng.uniform(-0.1, 0.1, (512, 3))
    dst = src + 0.1
    w = rng.uniform(0, 1, 512)
    timeit("procrustes single 512", lambda: procrustes(src, dst, w), args.repeats * 100)
    bs = rng.uniform(-0.1, 0.1, (10_000, 512, 3))
    bd = bs + 0.1
    bw = rng.uniform(0, 1, (10_000, 512))
    timeit("procrustes batch 10000x512", lambda: procrustes_batch(bs, bd, bw), args.repeats)
    cloud = surface_cloud(100_000, rng)
    timeit("fps 100k -> 512", lambda: fps(cloud, 512), args.repeats)
    timeit("fps 20k -> 1024", lambda: fps(cloud[:20_000], 1024), args.repeats)
    timeit("voxel 5 mm 100k", lambda: voxel(cloud, 0.005), args.repeats)
    timeit("outliers r=1 cm 100k", lambda: outliers(cloud, 0.01), args.repeats)


if __name__ == "__main__":
    main()

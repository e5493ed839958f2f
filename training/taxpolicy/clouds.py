"""Raw clouds -> exactly ``n`` points: the down-sampling shared by training and prediction.

It follows the authors (taxpose-facts.md 3.2): FPS to 2N, radius outlier removal (radius 0.1 m, at
least one neighbour), FPS to N; a cloud with fewer than N points left is padded by seeded resampling
with replacement (``pytax.downsample``). With a per-label budget (``label_budget`` in the configs) each
label is down-sampled on its own to a share of the N points (``label_budgets``).
"""

from __future__ import annotations

from typing import Any

import numpy as np


def downsample_indices(
    points: np.ndarray, n: int, seed: int = 0, radius: float = 0.1, min_neighbors: int = 1
) -> np.ndarray:
    """Indices (n,) of the two-stage FPS with outlier removal, padded with seeded repeats
    (``pytax.downsample``)."""
    import pytax

    return np.asarray(pytax.downsample(points, n, seed, radius, min_neighbors), dtype=np.int64)


def rgb01(rgb: Any, n: int) -> np.ndarray:
    if rgb is None:
        return np.zeros((n, 3), np.float32)
    rgb = np.asarray(rgb)
    if rgb.dtype == np.uint8:
        return rgb.astype(np.float32) / 255.0
    return rgb.astype(np.float32)


def label_budgets(labels: np.ndarray, n: int) -> dict[int, int]:
    """Points per label, summing to ``min(n, len(labels))``: every label gets an equal share, and a
    label with fewer points than its share keeps all of them, the rest being shared again among the
    others (water-filling). Farthest-point sampling spends points by extent, so next to the hand (a
    third of a gripper-phase anchor's pixels) a target block kept 14-20 of 256 points and a finger
    4-5; with shares each keeps a fixed part of the cloud."""
    ids, counts = np.unique(np.asarray(labels), return_counts=True)
    budget = dict.fromkeys(ids.tolist(), 0)
    left, still = min(n, int(counts.sum())), list(zip(ids.tolist(), counts.tolist(), strict=True))
    while left > 0 and still:
        share, next_round = max(1, left // len(still)), []
        for label, count in still:
            take = min(count - budget[label], share, left)
            budget[label] += take
            left -= take
            if budget[label] < count:
                next_round.append((label, count))
        still = next_round
    return budget


def _labelled_indices(
    points: np.ndarray, labels: np.ndarray, n: int, seed: int, radius: float, min_neighbors: int
) -> np.ndarray:
    """The two-stage down-sampling run per label on its ``label_budgets`` share, padded to n by
    seeded repeats when the labels' points (after outlier removal) fall short."""
    parts = []
    for label, count in label_budgets(labels, n).items():
        if count:
            members = np.flatnonzero(labels == label)
            sub = downsample_indices(points[members], count, seed, radius, min_neighbors)
            # A label kept whole is not padded inside itself: the padding is spread over all.
            parts.append(members[np.unique(sub)] if count == len(members) else members[sub])
    idx = np.concatenate(parts)
    if len(idx) < n:
        idx = np.concatenate([idx, np.random.default_rng(seed).choice(idx, n - len(idx))])
    return idx


def cloud_indices(
    points: np.ndarray,
    n: int,
    seed: int,
    radius: float,
    min_neighbors: int,
    labels: np.ndarray | None = None,
) -> np.ndarray | slice:
    """``downsample_indices`` (per label with ``labels``), except that a cloud of exactly n points is
    used as is."""
    if len(points) == n:
        return slice(None)
    if labels is None:
        return downsample_indices(points, n, seed, radius, min_neighbors)
    if len(labels) != len(points):
        raise ValueError(f"{len(labels)} labels for {len(points)} points")
    if len(points) == 0:
        raise ValueError("cannot down-sample an empty cloud")
    return _labelled_indices(points, labels, n, seed, radius, min_neighbors)


def shape_features(points: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """(N, 4) float32: for each point, the shape of its label's points (its object). Columns: the
    horizontal elongation a cos 2t and a sin 2t (t the yaw of the long horizontal axis, a = (l1 - l2) /
    (l1 + l2) of the horizontal covariance's eigenvalues; doubled so that the sign of the axis does not
    matter), the vertical share of the variance, and the RMS radius in units of 10 cm. A label with
    fewer than 3 points gets zeros.

    Why: the yaw of a small object (a 16 x 26 mm knife handle among 85 points) is what a grasp needs,
    and the network did not learn to read it from the points alone."""
    pts = np.asarray(points, np.float64).reshape(-1, 3)
    lab = np.asarray(labels).reshape(-1)
    if len(lab) != len(pts):
        raise ValueError(f"{len(lab)} labels for {len(pts)} points")
    # Per-label moments in one pass (the training loop calls this for every sample of every batch).
    _, inverse, counts = np.unique(lab, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    mean = np.stack([np.bincount(inverse, pts[:, i]) for i in range(3)], axis=1) / counts[:, None]
    d = pts - mean[inverse]
    xx, yy, zz, xy = (
        np.bincount(inverse, u * v) / counts
        for u, v in ((d[:, 0], d[:, 0]), (d[:, 1], d[:, 1]), (d[:, 2], d[:, 2]), (d[:, 0], d[:, 1]))
    )
    horizontal, total = xx + yy, xx + yy + zz

    def ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
        return np.divide(num, den, out=np.zeros_like(num), where=den > 1e-12)

    rows = np.stack(
        [ratio(xx - yy, horizontal), ratio(2 * xy, horizontal), ratio(zz, total), np.sqrt(total) / 0.1],
        axis=1,
    )
    rows[(counts < 3) | (total <= 1e-12)] = 0.0
    return rows[inverse].astype(np.float32)


def prepare_cloud(
    points: Any,
    rgb: Any,
    n: int,
    seed: int = 0,
    radius: float = 0.1,
    min_neighbors: int = 1,
    labels: Any = None,
    shape: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """A raw (M, 3) cloud (+ optional RGB) -> (n, 3) float32 points and (n, 3) float32 RGB in [0, 1].
    With ``labels`` (M,) each label is down-sampled to its ``label_budgets`` share. A cloud that
    already has exactly n points is used as is. ``shape`` appends the kept points' ``shape_features``
    to the colours ((n, 3 + SHAPE_CHANNELS); it needs ``labels``)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    lab = None if labels is None else np.asarray(labels).reshape(-1)
    if shape and lab is None:
        raise ValueError("shape features need the points' labels")
    idx = cloud_indices(pts, n, seed, radius, min_neighbors, lab)
    colors = None if rgb is None else np.asarray(rgb).reshape(-1, 3)[idx]  # convert the kept points only
    kept = pts[idx]
    rgb_out = rgb01(colors, len(kept))
    if shape and lab is not None:
        rgb_out = np.concatenate([rgb_out, shape_features(kept, lab[idx])], axis=1)
    return kept.astype(np.float32), rgb_out

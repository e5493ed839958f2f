"""Keyframe samples -> down-sampled cached arrays -> an augmented torch Dataset.

A *sample dict* is what ``pytax.keyframe_samples(episode)`` returns per phase: ``phase``,
``phase_index``, ``action_points`` (N, 3), ``action_rgb`` (N, 3) uint8, ``anchor_points``, ``anchor_rgb``,
``T_action`` (the action pose at h), ``T_next`` (at h + 1), ``T_star = T_next @ inv(T_action)`` and
``symmetry``, the goal's rotational symmetry about the TCP's own z axis (1 none, n >= 2 n-fold,
``SYMMETRY_CONTINUOUS`` = -1 any yaw; missing means 1).

Each cloud is down-sampled by ``taxpolicy.clouds`` (seeded per sample); the points' segmentation
labels stay with them.

Augmentation (taxpose-facts.md 1.11) draws an independent rigid T0 for the action cloud and T1 for the
anchor cloud (rotations are about each cloud's centroid so it stays in the workspace). The target then
becomes T_gt = T1 T* T0^-1, which maps the augmented action onto the augmented goal T1 T* x; the poses
become T_action' = T0 T_action and T_next' = T1 T_next (so T_gt = T_next' T_action'^-1 still holds).

Symmetry: the expert picks one of a phase's equivalent goals T_next Rz(theta) (the one nearest its home
yaw). Once T0 turns the action independently of the anchor, which one it picked no longer shows in the
sample, so the augmented target is re-chosen as the equivalent nearest (in rotation angle) to T_action':
T_next' -> T_next' Rz(theta*), and T_gt = T_next' T_action'^-1 with that T_next'. Un-augmented samples
keep the expert's choice.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from taxpolicy.clouds import cloud_indices, rgb01, shape_features
from taxpolicy.config import AUGMENTATIONS, DataConfig

ARRAY_KEYS = (
    "action_points",
    "action_rgb",
    "action_labels",
    "anchor_points",
    "anchor_rgb",
    "anchor_labels",
    "T_action",
    "T_next",
    "T_star",
)
# 3: the points' labels are kept (action_labels, anchor_labels) and padding is pytax.downsample's.
CACHE_VERSION = 3
SYMMETRY_CONTINUOUS = -1


def preprocess_samples(samples: Sequence[dict[str, Any]], cfg: DataConfig) -> dict[str, np.ndarray]:
    """Sample dicts -> stacked arrays: points/rgb (S, N, 3) float32, ``action_labels`` and
    ``anchor_labels`` (S, N) int32 (the points' segmentation labels, -1 where a sample has none),
    poses (S, 4, 4) float64, ``phase_index`` (S,) int64, ``symmetry`` (S,) int64 (the sample's key,
    else 1) and ``demo`` (S,) int64 (the sample's ``demo`` key, else its position)."""
    if not samples:
        raise ValueError("no samples to preprocess")
    out: dict[str, list[np.ndarray]] = {k: [] for k in ARRAY_KEYS}
    phases, symmetries, demos = [], [], []
    for i, s in enumerate(samples):
        seed = cfg.seed + i
        for side in ("action", "anchor"):
            pts = np.asarray(s[f"{side}_points"], dtype=np.float64).reshape(-1, 3)
            labels = s.get(f"{side}_labels")
            labels = np.full(len(pts), -1, np.int32) if labels is None else np.asarray(labels, np.int32)
            idx = cloud_indices(
                pts,
                cfg.n_points,
                seed,
                cfg.outlier_radius,
                cfg.outlier_min_neighbors,
                labels if cfg.label_budget else None,
            )
            out[f"{side}_points"].append(pts[idx].astype(np.float32))
            rgb = s.get(f"{side}_rgb")
            out[f"{side}_rgb"].append(rgb01(None if rgb is None else np.asarray(rgb)[idx], len(pts[idx])))
            out[f"{side}_labels"].append(labels[idx])
        t_action = np.asarray(s["T_action"], np.float64)
        t_next = np.asarray(s["T_next"], np.float64)
        t_star = np.asarray(s["T_star"], np.float64) if "T_star" in s else t_next @ np.linalg.inv(t_action)
        out["T_action"].append(t_action)
        out["T_next"].append(t_next)
        out["T_star"].append(t_star)
        phases.append(int(s["phase_index"]))
        symmetries.append(int(s.get("symmetry", 1)))
        demos.append(int(s.get("demo", i)))
    arrays = {k: np.stack(v) for k, v in out.items()}
    arrays["phase_index"] = np.asarray(phases, np.int64)
    arrays["symmetry"] = np.asarray(symmetries, np.int64)
    arrays["demo"] = np.asarray(demos, np.int64)
    return arrays


# ----------------------------------------------------------------------------- demos and cache


def demo_files(demo_dir: str | Path) -> list[Path]:
    """The demo episodes (``*.mcap``) of a directory, sorted by name."""
    files = sorted(Path(demo_dir).glob("*.mcap"))
    if not files:
        raise FileNotFoundError(f"no .mcap demos in {demo_dir}")
    return files


class UnusableDemo(ValueError):
    """A demo that cannot be split into the task's phases."""


def episode_samples(episode: Any, gripper_only: bool = False) -> list[dict[str, Any]]:
    """``pytax.keyframe_samples(episode)``, raising :class:`UnusableDemo` when the episode's
    keyframes do not match the task's phases (a successful demo in which the keyframe rule saw
    one stop too few or too many: it has no phase labels). ``gripper_only``: the action clouds are
    the gripper alone (the gripper-only ablation; T* unchanged)."""
    import pytax

    try:
        return list(pytax.keyframe_samples(episode, gripper_only=gripper_only))
    except ValueError as exc:
        raise UnusableDemo(str(exc)) from exc


def read_demo_samples(path: str | Path, gripper_only: bool = False) -> list[dict[str, Any]]:
    """The keyframe sample dicts of one demo file (``pytax.read_episode`` + ``pytax.keyframe_samples``)."""
    import pytax

    return episode_samples(pytax.read_episode(str(path)), gripper_only)


def cache_key(files: Sequence[Path], cfg: DataConfig) -> str:
    """Hash of the files' paths, sizes and mtimes plus the down-sampling settings."""
    h = hashlib.sha256()
    h.update(f"v{CACHE_VERSION}".encode())
    for f in files:
        st = os.stat(f)
        h.update(f"{Path(f).resolve()}|{st.st_size}|{st.st_mtime_ns}\n".encode())
    settings = {k: getattr(cfg, k) for k in ("n_points", "outlier_radius", "outlier_min_neighbors", "seed")}
    if cfg.label_budget:  # only when on, so that caches written before the option stay valid
        settings["label_budget"] = True
    h.update(json.dumps(settings, sort_keys=True).encode())
    return h.hexdigest()[:24]


def load_demos(
    demo_dir: str | Path,
    cfg: DataConfig,
    cache_dir: str | Path | None = None,
    reader: Callable[[Path], list[dict[str, Any]]] | None = None,
) -> tuple[dict[str, np.ndarray], bool]:
    """Down-sampled arrays of every keyframe sample of every demo in ``demo_dir`` (``demo`` = file
    index), cached under ``cache_dir`` (default ``demo_dir/.cache``). Returns (arrays, cache_hit).
    Demos the reader reports as :class:`UnusableDemo` are left out with a warning."""
    files = demo_files(demo_dir)
    cache_dir = Path(cache_dir) if cache_dir is not None else Path(demo_dir) / ".cache"
    path = cache_dir / f"samples-{cache_key(files, cfg)}.npz"
    if path.exists():
        with np.load(path) as z:
            return {k: z[k] for k in z.files}, True
    read = reader or read_demo_samples
    samples = []
    skipped = []
    for d, f in enumerate(files):
        try:
            demo_samples = read(f)
        except UnusableDemo as exc:
            skipped.append(f"{f.name}: {exc}")
            continue
        samples.extend({**s, "demo": d} for s in demo_samples)
    if not samples:
        raise ValueError(f"no usable demos in {demo_dir}: " + "; ".join(skipped))
    if skipped:
        warnings.warn(
            f"left out {len(skipped)} of {len(files)} demos in {demo_dir}:\n  " + "\n  ".join(skipped),
            stacklevel=2,
        )
    arrays = preprocess_samples(samples, cfg)
    cache_dir.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".tmp{os.getpid()}.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, path)
    return arrays, False


def split_by_demo(arrays: dict[str, np.ndarray], val_fraction: float) -> tuple[dict, dict]:
    """Hold out the last demos (at least one when there are two or more) for validation."""
    demos = np.unique(arrays["demo"])
    n_val = 0 if len(demos) < 2 or val_fraction <= 0 else max(1, round(val_fraction * len(demos)))
    val_demos = demos[len(demos) - n_val :]
    is_val = np.isin(arrays["demo"], val_demos)
    return subset(arrays, ~is_val), subset(arrays, is_val)


def subset(arrays: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, np.ndarray]:
    return {k: v[mask] for k, v in arrays.items()}


# ----------------------------------------------------------------------------- augmentation


def axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = np.asarray(axis, np.float64)
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _random_translation(rng: np.random.Generator, max_norm: float) -> np.ndarray:
    d = rng.normal(size=3)
    return d / np.linalg.norm(d) * rng.uniform(0.0, max_norm)


def random_transform(
    rng: np.random.Generator, kind: str, center: np.ndarray, rot_max: float, trans_max: float
) -> np.ndarray:
    """A rigid (4, 4) transform rotating about ``center`` then translating. ``kind``: ``none``,
    ``yaw`` (uniform about world z), ``small_yaw`` (about world z, angle U(-rot_max, rot_max)),
    ``se3`` (random axis, angle U(0, rot_max))."""
    t = np.eye(4)
    if kind == "none":
        return t
    if kind == "yaw":
        r = axis_angle_matrix(np.array([0.0, 0.0, 1.0]), rng.uniform(0.0, 2 * np.pi))
    elif kind == "small_yaw":
        r = axis_angle_matrix(np.array([0.0, 0.0, 1.0]), rng.uniform(-rot_max, rot_max))
    elif kind == "se3":
        r = axis_angle_matrix(rng.normal(size=3), rng.uniform(0.0, rot_max))
    else:
        raise ValueError(f"unknown transform kind {kind!r}")
    c = np.asarray(center, np.float64)
    t[:3, :3] = r
    t[:3, 3] = c - r @ c + _random_translation(rng, trans_max)
    return t


def transform_points(t: np.ndarray, p: np.ndarray) -> np.ndarray:
    return (p.astype(np.float64) @ t[:3, :3].T + t[:3, 3]).astype(np.float32)


def symmetric_yaw(goal: np.ndarray, start: np.ndarray, symmetry: int) -> float:
    """The angle theta allowed by ``symmetry`` that brings ``goal @ Rz(theta)`` nearest (in rotation
    angle) to ``start``; 0 when the symmetry is none or ``goal`` is already the nearest."""
    d = goal[:3, :3].T @ start[:3, :3]
    # trace(Rz(theta)^T d) = cos(theta) a + sin(theta) b + c: the larger, the smaller the angle.
    a, b = d[0, 0] + d[1, 1], d[1, 0] - d[0, 1]
    if symmetry == SYMMETRY_CONTINUOUS:
        return float(np.arctan2(b, a)) if np.hypot(a, b) > 1e-12 else 0.0
    if symmetry < 2:
        return 0.0
    theta = 2 * np.pi * np.arange(symmetry) / symmetry
    score = np.cos(theta) * a + np.sin(theta) * b
    k = int(np.argmax(score))
    # Ties (and rounding) keep the given goal.
    return 0.0 if score[k] <= score[0] + 1e-12 else float(theta[k])


def nearest_symmetric_goal(goal: np.ndarray, start: np.ndarray, symmetry: int) -> np.ndarray:
    """``goal @ Rz(theta)`` for ``symmetric_yaw``'s theta (``goal`` itself when theta is 0)."""
    theta = symmetric_yaw(goal, start, symmetry)
    if theta == 0.0:
        return goal
    rz = np.eye(4)
    rz[:3, :3] = axis_angle_matrix(np.array([0.0, 0.0, 1.0]), theta)
    return goal @ rz


def augment_sample(
    sample: dict[str, np.ndarray],
    rng: np.random.Generator,
    augmentation: str = "se3",
    rot_max: float = np.pi,
    trans_max: float = 0.5,
    phases: Sequence[int] = (),
    prob: float = 1.0,
) -> dict[str, np.ndarray]:
    """Apply T0 to the action cloud and T1 to the anchor cloud; update the target and poses, the
    target re-chosen among the sample's symmetric goals (module docstring).
    ``augmentation``: ``none``, ``yaw`` (both yaw), ``se3`` (action SE(3), anchor yaw), ``drift``
    (the action alone moved by a small yaw and translation, the start-pose drift that later phases
    see at evaluation; the anchor and so the goal stay where they are) or ``start_drift`` (the
    action alone moved by a small rotation about any axis and a translation; by default in every
    phase but the first: the first starts at home in every episode, the later ones where a
    prediction ended, off in any direction). A non-empty ``phases`` limits the augmentation to
    those phase indices (for ``start_drift`` too, in place of its default), and ``prob`` < 1 leaves
    the other samples as recorded."""
    phase = int(sample.get("phase_index", 0))
    default_covered = not (augmentation == "start_drift" and phase == 0)
    covered = phase in phases if phases else default_covered
    skip = (
        augmentation == "none"
        or not covered
        # Drawn only when needed, so prob = 1 keeps the random stream of earlier runs.
        or (prob < 1.0 and rng.uniform() >= prob)
    )
    if skip:
        return dict(sample, T_gt=sample["T_star"])
    action_kind = {"se3": "se3", "drift": "small_yaw", "start_drift": "se3"}.get(augmentation, "yaw")
    anchor_kind = "none" if augmentation in ("drift", "start_drift") else "yaw"
    t0 = random_transform(rng, action_kind, sample["action_points"].mean(0), rot_max, trans_max)
    t1 = random_transform(rng, anchor_kind, sample["anchor_points"].mean(0), rot_max, trans_max)
    out = dict(sample)
    out["action_points"] = transform_points(t0, sample["action_points"])
    out["anchor_points"] = transform_points(t1, sample["anchor_points"])
    out["T_action"] = t0 @ sample["T_action"]
    t_next = t1 @ sample["T_next"]
    out["T_next"] = nearest_symmetric_goal(t_next, out["T_action"], int(sample.get("symmetry", 1)))
    if out["T_next"] is t_next:
        out["T_gt"] = t1 @ sample["T_star"] @ np.linalg.inv(t0)
    else:
        out["T_gt"] = out["T_next"] @ np.linalg.inv(out["T_action"])
    out["T0"], out["T1"] = t0, t1
    return out


def phase_sample_weights(phase_index: np.ndarray, phase_weights: Sequence[float]) -> torch.Tensor | None:
    """Per-sample drawing weights (float64) from per-phase ``phase_weights`` (a phase past the end of the
    list weighs 1); None for an empty list, which the training loop draws uniformly."""
    if not len(phase_weights):
        return None
    w = np.ones(int(np.max(phase_index)) + 1)
    n = min(len(w), len(phase_weights))
    w[:n] = np.asarray(phase_weights, np.float64)[:n]
    per_sample = w[np.asarray(phase_index, np.int64)]
    if per_sample.sum() <= 0:
        raise ValueError(f"phase weights {tuple(phase_weights)} give every training sample weight 0")
    return torch.from_numpy(per_sample)


class KeyframeDataset(torch.utils.data.Dataset):
    """Augmented keyframe samples from ``preprocess_samples``/``load_demos`` arrays.

    ``__getitem__`` is deterministic given (seed, epoch, index); ``batch(indices, generator)`` draws the
    augmentations from a torch generator (used by the training loop). Items hold float32 tensors
    ``action_points``, ``anchor_points``, ``action_rgb``, ``anchor_rgb``, int ``phase_index`` and
    ``symmetry`` and float64 ``T_gt``, ``T_action``, ``T_next``.
    """

    def __init__(
        self,
        arrays: dict[str, np.ndarray],
        augmentation: str = "none",
        seed: int = 0,
        rot_max: float = np.pi,
        trans_max: float = 0.5,
        phases: Sequence[int] = (),
        prob: float = 1.0,
        shape_features: bool = False,
    ) -> None:
        if augmentation not in AUGMENTATIONS:
            raise ValueError(f"unknown augmentation {augmentation!r}")
        if not 0.0 <= prob <= 1.0:
            raise ValueError(f"augmentation probability must be in [0, 1], got {prob}")
        self.arrays, self.augmentation, self.seed = arrays, augmentation, seed
        self.rot_max, self.trans_max = rot_max, trans_max
        self.phases, self.prob = tuple(int(p) for p in phases), prob
        self.shape_features = shape_features
        self.epoch = 0

    def __len__(self) -> int:
        return len(self.arrays["phase_index"])

    def raw(self, i: int) -> dict[str, np.ndarray]:
        return {k: v[i] for k, v in self.arrays.items()}

    def item(self, i: int, rng: np.random.Generator) -> dict[str, Any]:
        s = augment_sample(
            self.raw(i), rng, self.augmentation, self.rot_max, self.trans_max, self.phases, self.prob
        )
        if self.shape_features:
            # After the augmentation, which turns the objects and so their shapes.
            for side in ("action", "anchor"):
                shape = shape_features(s[f"{side}_points"], s[f"{side}_labels"])
                s[f"{side}_rgb"] = np.concatenate([s[f"{side}_rgb"], shape], axis=1)
        out: dict[str, Any] = {
            k: torch.from_numpy(np.ascontiguousarray(s[k], np.float32))
            for k in ("action_points", "anchor_points", "action_rgb", "anchor_rgb")
        }
        for k in ("T_gt", "T_action", "T_next"):
            out[k] = torch.from_numpy(np.ascontiguousarray(s[k], np.float64))
        out["phase_index"] = int(s["phase_index"])
        out["symmetry"] = int(s.get("symmetry", 1))
        return out

    def __getitem__(self, i: int) -> dict[str, Any]:
        return self.item(i, np.random.default_rng([self.seed, self.epoch, int(i)]))

    def batch(self, indices: Sequence[int], generator: torch.Generator | None = None) -> dict[str, Any]:
        """Collated items; augmentation randomness comes from ``generator`` when given."""
        items = []
        for i in indices:
            if generator is None:
                items.append(self[int(i)])
            else:
                seed = int(torch.randint(0, 2**62, (1,), generator=generator))
                items.append(self.item(int(i), np.random.default_rng(seed)))
        return collate(items)


def collate(items: Sequence[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k in items[0]:
        vals = [it[k] for it in items]
        out[k] = torch.tensor(vals) if isinstance(vals[0], int) else torch.stack(vals)
    return out

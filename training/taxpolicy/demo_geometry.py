"""``taxpolicy geometry-demo``: exercises the Rust geometry core end to end on a synthetic
tabletop scene and prints what each step did and how long it took.

It builds a noisy table-plus-cube cloud, runs the authors' two-stage down-sampling
(``pytax.downsample``: FPS to 2N, radius outlier removal, FPS to N), recovers a random rigid
motion of the cube with weighted Procrustes despite down-weighted outliers, and finds the
keyframes of a synthetic reach-grasp-lift joint-velocity profile.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np

import pytax


@dataclass(frozen=True)
class DemoReport:
    points: int
    outliers: int
    outliers_sampled: int
    sampled: int
    rotation_error_deg: float
    translation_error_mm: float
    keyframes: list[int]


def synthetic_scene(rng: np.random.Generator, n_table: int = 20_000) -> tuple[np.ndarray, np.ndarray]:
    """A 0.6 x 0.8 m table at z = 0.752 with a 5 cm cube on it, plus a few floating outliers.
    Returns points (N, 3) float32 and labels (N,) int32 (0 table, 1 cube, 2 outlier)."""
    table = np.column_stack(
        [rng.uniform(-0.05, 0.55, n_table), rng.uniform(-0.4, 0.4, n_table), np.full(n_table, 0.752)]
    )
    faces = rng.integers(0, 5, 3000)
    uv = rng.uniform(-0.025, 0.025, (3000, 2))
    cube = np.empty((3000, 3))
    for f in range(5):
        m = faces == f
        axis, sign = divmod(f, 2) if f < 4 else (2, 0)
        other = [a for a in range(3) if a != axis]
        cube[m, axis] = 0.025 if sign == 0 else -0.025
        cube[m, other[0]], cube[m, other[1]] = uv[m, 0], uv[m, 1]
    cube += [0.3, 0.1, 0.752 + 0.025]
    outliers = rng.uniform([-0.05, -0.4, 1.0], [0.55, 0.4, 1.5], (20, 3))
    pts = np.concatenate([table, cube, outliers]).astype(np.float32)
    pts += rng.normal(0, 5e-4, pts.shape).astype(np.float32)
    labels = np.concatenate([np.zeros(n_table), np.ones(3000), np.full(20, 2)]).astype(np.int32)
    return pts, labels


def random_pose(rng: np.random.Generator) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(0, np.pi)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    t = np.eye(4)
    t[:3, :3] = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
    t[:3, 3] = rng.uniform(-0.3, 0.3, 3)
    return t


def run(seed: int, n_points: int = 512) -> DemoReport:
    rng = np.random.default_rng(seed)
    pts, labels = synthetic_scene(rng)
    final = pytax.downsample(pts, n_points, seed=seed, radius=0.1, min_neighbors=1)

    cube = pts[final][pts[final][:, 2] > 0.76].astype(np.float64)
    truth = random_pose(rng)
    moved = cube @ truth[:3, :3].T + truth[:3, 3]
    weights = np.ones(len(cube))
    corrupt = rng.choice(len(cube), size=max(1, len(cube) // 10), replace=False)
    moved[corrupt] += rng.normal(0, 0.2, (len(corrupt), 3))
    weights[corrupt] = 0.0
    est = pytax.procrustes(cube, moved, weights)
    cos = np.clip((np.trace(est[:3, :3].T @ truth[:3, :3]) - 1) / 2, -1.0, 1.0)

    # reach (moving 20 frames), stop, close the gripper, lift, stop at the end.
    vel = np.concatenate([np.full((20, 7), 0.5), np.zeros((5, 7)), np.full((15, 7), 0.4), np.zeros((3, 7))])
    gripper = np.ones(len(vel), dtype=bool)
    gripper[23:] = False
    keyframes = pytax.detect_keyframes(vel, gripper)
    return DemoReport(
        points=len(pts),
        outliers=int(np.sum(labels == 2)),
        outliers_sampled=int(np.sum(labels[final] == 2)),
        sampled=len(final),
        rotation_error_deg=float(np.degrees(np.arccos(cos))),
        translation_error_mm=float(np.linalg.norm(est[:3, 3] - truth[:3, 3]) * 1000),
        keyframes=list(keyframes),
    )


def _cmd(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    r = run(args.seed, args.points)
    dt = time.perf_counter() - t0
    print(f"pytax {pytax.__version__} geometry demo (seed {args.seed})")
    print(
        f"  scene: {r.points} points -> FPS {2 * args.points} -> outlier removal -> FPS {r.sampled}:"
        f" {r.outliers_sampled} of the {r.outliers} floating outliers left"
    )
    print(
        f"  weighted Procrustes with 10% corrupted, zero-weight correspondences: "
        f"rotation error {r.rotation_error_deg:.2e} deg, translation error {r.translation_error_mm:.2e} mm"
    )
    print(f"  keyframes of a reach / grasp / lift velocity profile: {r.keyframes}")
    print(f"  total {dt * 1000:.1f} ms")
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "geometry-demo",
        help="run the Rust geometry core on a synthetic tabletop scene",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the scene, the samples and the transform")
    p.add_argument("--points", type=int, default=512, help="points per down-sampled cloud (default 512)")
    p.set_defaults(func=_cmd)

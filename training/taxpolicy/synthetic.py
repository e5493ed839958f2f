"""Synthetic keyframe sample dicts (a gripper-like cloud and a box on a table) with a known T*, for
tests and benchmarks. Same keys as ``pytax.keyframe_samples``."""

from __future__ import annotations

from typing import Any

import numpy as np

from taxpolicy.data import axis_angle_matrix


def _box_surface(rng: np.random.Generator, half: np.ndarray, n: int, bottom: bool = True) -> np.ndarray:
    faces = rng.integers(0, 6 if bottom else 5, n)  # face 5 is the bottom (-z)
    p = rng.uniform(-1, 1, (n, 3)) * half
    for f in range(6):
        axis, sign = f // 2, 1.0 if f % 2 == 0 else -1.0
        p[faces == f, axis] = sign * half[axis]
    return p


def gripper_cloud(rng: np.random.Generator, n: int = 300) -> np.ndarray:
    """A palm box and two asymmetric fingers in the TCP frame (origin between the fingertips)."""
    palm = _box_surface(rng, np.array([0.02, 0.05, 0.01]), n // 2) + [0, 0, 0.06]
    left = _box_surface(rng, np.array([0.01, 0.005, 0.025]), n // 4) + [0, 0.04, 0.025]
    right = _box_surface(rng, np.array([0.01, 0.005, 0.02]), n - n // 2 - n // 4) + [0.005, -0.04, 0.03]
    collar = _box_surface(rng, np.array([0.015, 0.015, 0.01]), 40) + [0.02, 0.0, 0.08]
    return np.concatenate([palm, left, right, collar])


def _pose(r: np.ndarray, t: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = r, t
    return out


def synthetic_samples(
    n_demos: int = 2, seed: int = 0, n_action: int = 300, n_anchor: int = 600, n_phases: int = 2
) -> list[dict[str, Any]]:
    """``n_demos`` x ``n_phases`` samples: phase p puts the gripper 0.1 m / (p + 1) above a yawed box."""
    rng = np.random.default_rng(seed)
    down = np.diag([1.0, -1.0, -1.0])  # TCP z pointing down
    samples = []
    for d in range(n_demos):
        box_c = np.array([rng.uniform(0.3, 0.6), rng.uniform(-0.2, 0.2), 0.04])
        yaw = rng.uniform(0, np.pi / 2)
        r_box = axis_angle_matrix(np.array([0.0, 0.0, 1.0]), yaw)
        box = (
            _box_surface(rng, np.array([0.04, 0.025, 0.04]), n_anchor * 2 // 3, bottom=False) @ r_box.T
            + box_c
        )
        table = np.column_stack(
            [
                rng.uniform(0.1, 0.8, n_anchor // 3),
                rng.uniform(-0.4, 0.4, n_anchor // 3),
                np.zeros(n_anchor // 3),
            ]
        )
        anchor = np.concatenate([box, table])
        local = gripper_cloud(rng, n_action)
        t_prev = _pose(
            axis_angle_matrix(rng.normal(size=3), rng.uniform(0, 0.4)) @ down,
            np.array([rng.uniform(0.2, 0.7), rng.uniform(-0.3, 0.3), rng.uniform(0.25, 0.4)]),
        )
        for p in range(n_phases):
            t_next = _pose(r_box @ down, box_c + [0, 0, 0.04 + 0.1 / (p + 1)])
            samples.append(
                {
                    "phase": f"phase{p}",
                    "phase_index": p,
                    "action_points": (local @ t_prev[:3, :3].T + t_prev[:3, 3]).astype(np.float32),
                    "action_rgb": np.full((len(local), 3), 200, np.uint8),
                    "anchor_points": anchor.astype(np.float32),
                    "anchor_rgb": rng.integers(0, 255, (len(anchor), 3)).astype(np.uint8),
                    "T_action": t_prev,
                    "T_next": t_next,
                    "T_star": t_next @ np.linalg.inv(t_prev),
                    "demo": d,
                }
            )
            t_prev = t_next
    return samples

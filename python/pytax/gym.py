"""A real ``gymnasium.Env`` around ``pytax.Env``.

>>> import pytax.gym
>>> env = pytax.gym.make("reach_target")            # doctest: +SKIP
>>> obs, info = env.reset(seed=0)                    # doctest: +SKIP

Observations are a ``Dict`` space: proprioception (``gripper_pose`` as a flattened 4x4,
``joint_positions``, ``joint_velocities``, ``gripper_open``) plus a fixed-size point cloud
(``points``, ``rgb``, ``labels``: ``n_points`` points from ``pytax.downsample``, the training
pipeline's two-stage sampling with outlier removal, padded by seeded repeats when the scene shows
fewer). Actions are a ``Dict`` of the TCP ``position`` (world,
bounded to the reachable workspace), ``quaternion`` (x, y, z, w; normalized here, so any sample
is valid), ``gripper_open`` and ``ignore_collisions``. A 4x4 ``pose`` may be passed instead of
position and quaternion.
"""

from __future__ import annotations

from typing import Any

import numpy as np

import pytax

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without gymnasium
    raise ImportError("pytax.gym needs gymnasium: pip install 'pytax[gym]'") from exc


def _fixed_cloud(obs: dict, n: int, seed: int) -> dict[str, np.ndarray]:
    pts = obs["points"]
    if len(pts) == 0:
        return {
            "points": np.zeros((n, 3), np.float32),
            "rgb": np.zeros((n, 3), np.uint8),
            "labels": np.full(n, -1, np.int32),
        }
    idx = pytax.downsample(pts, n, seed=seed)
    return {"points": pts[idx], "rgb": obs["rgb"][idx], "labels": obs["labels"][idx]}


def pose_from_position_quaternion(position: np.ndarray, quaternion: np.ndarray) -> np.ndarray:
    """4x4 pose from a position and an (x, y, z, w) quaternion, normalized (zero -> identity)."""
    x, y, z, w = np.asarray(quaternion, dtype=np.float64)
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = (0.0, 0.0, 0.0, 1.0) if n < 1e-12 else (x / n, y / n, z / n, w / n)
    t = np.eye(4)
    t[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    t[:3, 3] = np.asarray(position, dtype=np.float64)
    return t


class TaxsimEnv(gymnasium.Env):
    """gymnasium wrapper of ``pytax.Env`` with declared spaces."""

    metadata = {"render_modes": []}

    def __init__(self, task: str, n_points: int = 1024, max_steps: int = 20, **env_kwargs: Any) -> None:
        self._env = pytax.Env(task, **env_kwargs)
        self.task = task
        self.n_points = n_points
        self.max_steps = max_steps
        self._steps = 0
        self._seed = 0
        n_labels = 1 << 16
        self.observation_space = spaces.Dict(
            {
                "points": spaces.Box(-np.inf, np.inf, (n_points, 3), np.float32),
                "rgb": spaces.Box(0, 255, (n_points, 3), np.uint8),
                "labels": spaces.Box(-1, n_labels, (n_points,), np.int32),
                "gripper_pose": spaces.Box(-np.inf, np.inf, (16,), np.float64),
                "joint_positions": spaces.Box(-np.inf, np.inf, (7,), np.float64),
                "joint_velocities": spaces.Box(-np.inf, np.inf, (7,), np.float64),
                "gripper_open": spaces.Discrete(2),
            }
        )
        self.action_space = spaces.Dict(
            {
                "position": spaces.Box(
                    np.array([-0.3, -0.8, 0.75]), np.array([0.9, 0.8, 1.8]), (3,), np.float64
                ),
                "quaternion": spaces.Box(-1.0, 1.0, (4,), np.float64),
                "gripper_open": spaces.Discrete(2),
                "ignore_collisions": spaces.Discrete(2),
            }
        )

    def _convert(self, obs: dict) -> dict[str, Any]:
        out: dict[str, Any] = _fixed_cloud(obs, self.n_points, self._seed)
        out["gripper_pose"] = obs["gripper_pose"].reshape(16)
        out["joint_positions"] = obs["joint_positions"]
        out["joint_velocities"] = obs["joint_velocities"]
        out["gripper_open"] = int(obs["gripper_open"])
        return out

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(0, 2**31))
        self._seed = seed
        self._steps = 0
        obs, info = self._env.reset(seed=seed)
        return self._convert(obs), info

    def step(self, action: dict) -> tuple[dict, float, bool, bool, dict]:
        if "pose" in action:
            pose = np.asarray(action["pose"], dtype=np.float64).reshape(4, 4)
        else:
            pose = pose_from_position_quaternion(action["position"], action["quaternion"])
        obs, reward, terminated, truncated, info = self._env.step(
            {
                "pose": pose,
                "gripper_open": bool(action["gripper_open"]),
                "ignore_collisions": bool(action["ignore_collisions"]),
            }
        )
        self._steps += 1
        truncated = truncated or self._steps >= self.max_steps
        return self._convert(obs), float(reward), bool(terminated), bool(truncated), info

    @property
    def unwrapped_env(self) -> pytax.Env:
        """The underlying ``pytax.Env``."""
        return self._env


def make(task: str, **env_kwargs: Any) -> TaxsimEnv:
    """A ``gymnasium.Env`` for ``task`` (keyword arguments go to ``pytax.Env``)."""
    return TaxsimEnv(task, **env_kwargs)

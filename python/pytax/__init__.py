"""pytax: Python bindings of taxpolicy's Rust core.

Geometry (taxpose-core): ``procrustes``, ``procrustes_batch``, ``two_way_procrustes``,
``farthest_point_sample``, ``voxel_downsample``, ``remove_outliers``, ``downsample`` (the
authors' two-stage sampling), ``knn``, ``detect_keyframes``.

Robot (planner): ``Panda`` with ``fk``, ``fk_link``, ``ik`` and ``joint_limits``.

Simulator (taxsim): ``tasks()``, ``Env`` (Gymnasium calling convention; ``pytax.gym.make``
wraps it as a real ``gymnasium.Env``), ``run_expert``, ``generate_demos``, ``DEFAULT_CAMERAS``.

Episodes (MCAP logs): ``read_episode``, ``Episode.write``, ``episode_summary``,
``keyframe_samples``, ``split_action_anchor`` (its action/anchor rule on any labelled cloud).

Errors: ``SimulationError`` (a ``RuntimeError``) for simulator failures, and its subclass
``PlanningError`` with one subclass per planning failure (``UnreachableError``,
``GoalInCollisionError``, ``StartInCollisionError``, ``NoPathError``, ``OutsideWorkspaceError``,
``StartOutOfLimitsError``, ``LineInfeasibleError``; each has a ``kind`` code). ``Env.step`` does
not raise them for planning failures: ``info["error"]`` holds the class.

Every function takes numpy arrays (float32 or float64 where points are concerned), releases
the GIL for heavy work and raises ``ValueError`` with the Rust message on bad input.

>>> import numpy as np, pytax
>>> pts = np.random.default_rng(0).normal(size=(100, 3))
>>> T = pytax.procrustes(pts, pts + [0.1, 0.0, 0.0])
>>> bool(np.allclose(T[:3, 3], [0.1, 0.0, 0.0]))
True
"""

from pytax._native import (
    DEFAULT_CAMERAS,
    Env,
    Episode,
    GoalInCollisionError,
    LineInfeasibleError,
    NoPathError,
    OutsideWorkspaceError,
    Panda,
    PlanningError,
    SimulationError,
    StartInCollisionError,
    StartOutOfLimitsError,
    UnreachableError,
    __version__,
    detect_keyframes,
    downsample,
    episode_summary,
    farthest_point_sample,
    generate_demos,
    keyframe_samples,
    knn,
    procrustes,
    procrustes_batch,
    read_episode,
    remove_outliers,
    run_expert,
    split_action_anchor,
    tasks,
    two_way_procrustes,
    voxel_downsample,
)

__all__ = [
    "DEFAULT_CAMERAS",
    "Env",
    "Episode",
    "GoalInCollisionError",
    "LineInfeasibleError",
    "NoPathError",
    "OutsideWorkspaceError",
    "Panda",
    "PlanningError",
    "SimulationError",
    "StartInCollisionError",
    "StartOutOfLimitsError",
    "UnreachableError",
    "__version__",
    "detect_keyframes",
    "downsample",
    "episode_summary",
    "farthest_point_sample",
    "generate_demos",
    "keyframe_samples",
    "knn",
    "procrustes",
    "procrustes_batch",
    "read_episode",
    "remove_outliers",
    "run_expert",
    "split_action_anchor",
    "tasks",
    "two_way_procrustes",
    "voxel_downsample",
]

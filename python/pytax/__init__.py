"""pytax: Python bindings of taxpolicy's Rust core.

Geometry (taxpose-core): ``procrustes``, ``procrustes_batch``, ``two_way_procrustes``,
``farthest_point_sample``, ``voxel_downsample``, ``remove_outliers``, ``knn``,
``detect_keyframes``.

Every function takes numpy arrays (float32 or float64 where points are concerned), releases
the GIL for heavy work and raises ``ValueError`` with the Rust message on bad input.

>>> import numpy as np, pytax
>>> pts = np.random.default_rng(0).normal(size=(100, 3))
>>> T = pytax.procrustes(pts, pts + [0.1, 0.0, 0.0])
>>> bool(np.allclose(T[:3, 3], [0.1, 0.0, 0.0]))
True
"""

from pytax._native import (
    __version__,
    detect_keyframes,
    farthest_point_sample,
    knn,
    procrustes,
    procrustes_batch,
    remove_outliers,
    two_way_procrustes,
    voxel_downsample,
)

__all__ = [
    "__version__",
    "detect_keyframes",
    "farthest_point_sample",
    "knn",
    "procrustes",
    "procrustes_batch",
    "remove_outliers",
    "two_way_procrustes",
    "voxel_downsample",
]

"""Type stubs of the native module (crates/pytax)."""

from typing import Literal

import numpy as np
import numpy.typing as npt

__version__: str

def procrustes(
    src: npt.ArrayLike, dst: npt.ArrayLike, weights: npt.ArrayLike | None = None
) -> npt.NDArray[np.float64]:
    """Rigid (4, 4) T minimizing sum w_i |T src_i - dst_i|^2; always det +1."""

def procrustes_batch(
    src: npt.ArrayLike, dst: npt.ArrayLike, weights: npt.ArrayLike | None = None
) -> npt.NDArray[np.float64]:
    """(B, N, 3) inputs, optional (B, N) weights -> (B, 4, 4)."""

def two_way_procrustes(
    action: npt.ArrayLike,
    action_flow: npt.ArrayLike,
    action_weights: npt.ArrayLike,
    anchor: npt.ArrayLike,
    anchor_flow: npt.ArrayLike,
    anchor_weights: npt.ArrayLike,
) -> npt.NDArray[np.float64]:
    """TAX-Pose's two-way weighted SVD (dualflow2pose) -> (4, 4)."""

def farthest_point_sample(points: npt.ArrayLike, n: int, seed: int = 0) -> npt.NDArray[np.int64]:
    """(n,) distinct indices; random start from seed; ValueError when n > N."""

def voxel_downsample(points: npt.ArrayLike, voxel_size: float) -> npt.NDArray[np.int64]:
    """One index per occupied voxel (the point nearest the voxel mean)."""

def remove_outliers(points: npt.ArrayLike, radius: float, min_neighbors: int = 1) -> npt.NDArray[np.int64]:
    """Indices of points with at least min_neighbors others within radius."""

def knn(points: npt.ArrayLike, k: int) -> npt.NDArray[np.int64]:
    """(N, k) nearest-neighbour indices, each row starting with the point itself."""

def detect_keyframes(
    joint_velocities: npt.ArrayLike,
    gripper_open: npt.ArrayLike,
    velocity_threshold: float = 0.1,
    stopped_buffer: int = 4,
    variant: Literal["rlbench", "pregrasp"] = "rlbench",
) -> list[int]:
    """Keyframe indices (RLBench keypoint discovery, clamped look-backs)."""

"""Type stubs of the native module (crates/pytax)."""

import os
from collections.abc import Callable
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

__version__: str

class SimulationError(RuntimeError):
    """The simulator failed (scene, robot model, episode, planner or I/O)."""

class PlanningError(SimulationError):
    """No motion to the goal could be planned; the subclass says why."""

    kind: str

class UnreachableError(PlanningError): ...
class GoalInCollisionError(PlanningError): ...
class StartInCollisionError(PlanningError): ...
class NoPathError(PlanningError): ...
class OutsideWorkspaceError(PlanningError): ...
class StartOutOfLimitsError(PlanningError): ...
class LineInfeasibleError(PlanningError): ...

def procrustes(
    src: npt.ArrayLike, dst: npt.ArrayLike, weights: npt.ArrayLike | None = None
) -> npt.NDArray[np.float64]:
    """Rigid (4, 4) T minimizing sum w_i |T src_i - dst_i|^2; always det +1."""

def procrustes_batch(
    src: npt.ArrayLike, dst: npt.ArrayLike, weights: npt.ArrayLike | None = None
) -> npt.NDArray[np.float64]:
    """(B, N, 3) inputs, optional (B, N) weights -> (B, 4, 4). All-float32 inputs are read in place
    (no float64 copy), with the same poses."""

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

def downsample(
    points: npt.ArrayLike, n: int, seed: int = 0, radius: float = 0.1, min_neighbors: int = 1
) -> npt.NDArray[np.int64]:
    """Exactly n indices: FPS to 2n, radius outlier removal (radius 0 skips it), FPS to n; padded
    with seeded repeats of the survivors when fewer than n are left. ValueError on an empty cloud."""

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

# --- Episodes (taxpose-core log / dataset) -------------------------------------------------------

class Episode:
    """A recorded demonstration or rollout; read with read_episode, write with .write."""

    @property
    def task(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def variation(self) -> int: ...
    @property
    def success(self) -> bool: ...
    @property
    def sim_version(self) -> str: ...
    @property
    def times(self) -> npt.NDArray[np.float64]:
        """(T,) simulation time in seconds."""
    @property
    def joint_positions(self) -> npt.NDArray[np.float64]:
        """(T, 7)."""
    @property
    def joint_velocities(self) -> npt.NDArray[np.float64]:
        """(T, 7)."""
    @property
    def finger_positions(self) -> npt.NDArray[np.float64]:
        """(T, 2)."""
    @property
    def gripper_open(self) -> npt.NDArray[np.bool_]:
        """(T,)."""
    @property
    def gripper_pose(self) -> npt.NDArray[np.float64]:
        """(T, 4, 4) TCP poses."""
    @property
    def actions(self) -> list[dict[str, Any]]:
        """{frame, pose (4, 4), gripper_open, ignore_collisions} per commanded action."""
    @property
    def events(self) -> list[dict[str, Any]]:
        """{kind: keyframe|grasp|release|success, frame[, object]} in recorded order."""
    @property
    def keyframes(self) -> list[int]:
        """The recorded keyframes (the frames the recorder rendered), else RLBench's default rule."""
    def keyframes_with(
        self,
        variant: Literal["rlbench", "pregrasp"] = "rlbench",
        velocity_threshold: float = 0.1,
        stopped_buffer: int = 4,
    ) -> list[int]:
        """Keyframes recomputed under a rule, whatever was recorded."""
    @property
    def observed_frames(self) -> list[int]: ...
    def observation(self, i: int) -> dict[str, Any]:
        """points (N, 3) float32, rgb (N, 3) uint8, labels (N,) int32, images {camera: {...}}.

        IndexError when i is out of range, ValueError when frame i has no observation."""
    def object_poses(self, i: int) -> dict[str, npt.NDArray[np.float64]]: ...
    @property
    def label_names(self) -> dict[int, str]: ...
    @property
    def labels(self) -> list[dict[str, Any]]:
        """The label map: {id, name, kind, graspable} per label."""
    @property
    def label_kinds(self) -> dict[int, str]:
        """{id: "background" | "robot_arm" | "gripper" | "object"}."""
    @property
    def phases(self) -> list[dict[str, Any]]:
        """{name, action_objects, gripper_open, ignore_collisions, symmetry} per phase.

        symmetry (int): the rotations about the goal TCP's own z axis that give an equally good
        goal, G @ Rz(theta): 1 = none (only G), n >= 2 = n-fold (theta = 2 pi k / n, e.g. 2 for
        the gripper's half turn, 4 for a top-down cube grasp), -1 = continuous (any theta).
        Episodes recorded before phases declared it take the task's current table (matched by
        phase name), else 1."""
    def write(
        self,
        path: str | os.PathLike[str],
        observations: Literal["all", "keyframes", "none"] = "all",
        images: bool = True,
        compression_level: int | None = 3,
    ) -> None:
        """Write as a zstd-compressed MCAP file (docs/episode-format.md)."""
    def __len__(self) -> int: ...

def read_episode(path: str | os.PathLike[str]) -> Episode:
    """FileNotFoundError if missing; ValueError if truncated, corrupted or not an episode."""

def episode_summary(path: str | os.PathLike[str]) -> dict[str, Any]:
    """task, seed, variation, success, sim_version, frames, keyframes, channels, bytes, times."""

def keyframe_samples(
    episode: Episode,
    variant: Literal["rlbench", "pregrasp"] = "rlbench",
    teleport: bool = False,
    gripper_only: bool = False,
    recompute: bool = False,
) -> list[dict[str, Any]]:
    """Per phase: phase, phase_index, start_frame, key_frame, action_/anchor_ points/rgb/labels,
    T_action, T_next, T_star (4, 4), and symmetry (int, the phase's goal symmetry as in
    Episode.phases: 1 none, n >= 2 n-fold about the TCP z axis, -1 continuous).

    At the recorded keyframes; recompute=True (or a variant other than "rlbench") recomputes them.
    gripper_only: the action cloud is the gripper alone."""

def split_action_anchor(
    labels: npt.ArrayLike,
    label_map: list[dict[str, Any]],
    phase_index: int,
    action_objects: list[str],
    gripper_only: bool = False,
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """(action indices, anchor indices) of per-point labels under keyframe_samples' rule;
    label_map is Episode.labels or Env.labels. ValueError when a side is empty."""

def _synthetic_episode(seed: int = 0) -> Episode:
    """Test fixture: a small deterministic synthetic episode (not a simulation)."""

class Panda:
    """The Franka Panda of the planner's URDF (base at the origin)."""

    def __init__(self) -> None: ...
    @property
    def joint_limits(self) -> npt.NDArray[np.float64]:
        """(7, 2) lower and upper limits (rad)."""
    @property
    def home(self) -> npt.NDArray[np.float64]: ...
    @property
    def link_names(self) -> list[str]: ...
    def fk(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """(4, 4) TCP pose."""
    def fk_link(self, q: npt.ArrayLike, name: str) -> npt.NDArray[np.float64]:
        """(4, 4) pose of a URDF link."""
    def ik(
        self, target: npt.ArrayLike, q_seed: npt.ArrayLike | None = None, seed: int = 0
    ) -> npt.NDArray[np.float64] | None:
        """Joint values reaching the TCP target, or None when unreachable."""

DEFAULT_CAMERAS: list[str]
"""The cameras an Env renders when not told otherwise, in fusion order."""

def tasks() -> list[str]:
    """Names of the simulator's tasks."""

class Env:
    """A task environment with the Gymnasium calling convention."""

    def __init__(
        self,
        task: str,
        image_size: int = 128,
        cameras: list[str] | None = None,
        images: bool = False,
        action_repeats: int | None = None,
        planner_perturbation_tries: int | None = None,
        planner_z_offset: float | None = None,
    ) -> None:
        """action_repeats: extra executions while the TCP misses by > 5 mm / 1 deg (default 10);
        planner_perturbation_tries: goal perturbations after a planning failure (default 10);
        planner_z_offset: post-grasp waypoint height above the goal in m (default 0.1); 0
        disables either heuristic."""
    def reset(self, seed: int | None = None) -> tuple[dict, dict]:
        """Builds the scene of `seed`; returns (obs, info)."""
    def step(self, action: dict) -> tuple[dict, float, bool, bool, dict]:
        """action = {"pose": (4, 4), "gripper_open": bool, "ignore_collisions": bool}.

        A planning failure is not raised: info["failure"] is its message, info["error"] its
        PlanningError subclass (the class; None when the step planned) and info["failure_kind"]
        that class's kind code (e.g. "outside_workspace"). info["stalled"] says contact held the
        arm short of its planned end (info["stall_rad"], the largest joint gap); the arm then
        holds where it stopped rather than pressing on."""
    def episode(self, images: bool = True) -> Episode:
        """The episode recorded since the last reset."""
    def expert_actions(self) -> list[dict]:
        """The expert's waypoints for the current scene."""
    @property
    def label_names(self) -> dict[int, str]: ...
    @property
    def label_kinds(self) -> dict[int, str]:
        """{id: "background" | "robot_arm" | "gripper" | "object"}."""
    @property
    def labels(self) -> list[dict[str, Any]]:
        """The label map, as Episode.labels."""
    @property
    def phases(self) -> list[dict]:
        """As Episode.phases, symmetry included."""
    @property
    def task(self) -> str: ...
    @property
    def camera_names(self) -> list[str]: ...
    @property
    def image_size(self) -> int: ...

def run_expert(task: str, seed: int, image_size: int = 128, cameras: list[str] | None = None) -> Episode:
    """One expert demonstration in memory (check `.success`)."""

def generate_demos(
    task: str,
    episodes: int,
    seed: int,
    out_dir: str,
    image_size: int = 128,
    jobs: int = 0,
    images: bool = True,
    progress: Callable[[int], object] | None = None,
    cameras: list[str] | None = None,
) -> list[str]:
    """Paths of `episodes` successful expert demos written as MCAP files."""

def taxsim_main(argv: list[str]) -> int:
    """Runs the `taxsim` command line (argv[0] is the program name) and returns its exit code."""

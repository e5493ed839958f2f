"""TAX-Policy rollout (Algorithm 1 of the paper) on a ``pytax.Env``.

Per phase k of the task::

    P_A, P_B, T_grip <- split(o_t)               # pytax.split_action_anchor, the training split rule
    T_hat            <- f_theta(P_A, P_B, k)      # a Predictor
    T'               <- T_hat @ T_grip            # world-frame cross-pose applied to the TCP pose
    a_grip, gamma    <- auxiliary[k]              # gripper open/close and ignore-collisions flags,
                                                  # replayed open loop from one demonstration
    o_t, done        <- env.step(T', a_grip, gamma)

Execution heuristics (reference/taxpose-facts.md section 4), each switchable in ``PolicyConfig``:

* ``action_repeat``: the Env re-plans and re-executes while the TCP misses the target by more than
  5 mm / 1 degree, at most ``max_repeats`` (10) extra times; off creates the Env with
  ``action_repeats=0``.
* ``max_attempts`` (20) prediction/motion attempts per phase; after a failed attempt the phase is
  re-predicted from the current observation and, with ``jitter``, the target translation gets
  N(0, ``jitter_sigma`` = 1 cm) noise per axis (the authors' ``add_random_jitter``). When nothing
  moved in the failed attempt, the observation is unchanged and so is the prediction: with
  ``reuse_unchanged_prediction`` it is taken over instead of computed again.
* ``z_offset_waypoint``: when the gripper holds an object and collisions are checked, first go to the
  target raised by this much (world z), then to the target. 0 (the default) leaves it to the Env: its
  motion planner already inserts the paper's post-grasp z-offset waypoint (0.1 m) and its own goal
  perturbation (10 tries, 1 cm); those two planner-side heuristics are not exposed by ``pytax.Env``.
* ``release_raise`` (ours, not the paper's): in a phase that opens the hand on a held object, each
  attempt that failed because its goal is in collision ("all goal configurations are in collision")
  raises the following attempts' targets by this much more (world z). A place predicted a few cm
  into its support (put_knife's on-edge knife has 8 mm of clearance) then releases from just above
  it instead of using up its attempts on jitter around the same colliding goal.
* ``regrasps`` (ours, not the paper's): after the phase that follows a grasp (the lift), the
  fingers' width (the two finger positions summed, what a real gripper's width sensor reads) tells
  whether the object came along. A grasp that missed pinches the object's edge outside the attach
  region (put_money: 5-13 mm right after the close, against 10-73 mm for a held stack, so the
  close alone does not tell), and on the lift the object slips out and the fingers close on
  nothing: under ``regrasp_width``. The hand then opens where it is, returns to the start pose,
  and the rollout starts over from the first phase, predicted afresh, every phase up to the grasp
  jittered as a retried attempt is; at most ``regrasps`` times per rollout. Without it a missed
  grasp runs every later phase with an empty hand. The camera does not tell as reliably: a knife
  lifted out of its block shows its blade only once lifted, near where the handle was seen.

No per-task hacks. Failure reasons (``REASONS``) are recorded per attempt and per rollout.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

REASONS = (
    "prediction_outside_workspace",
    "motion_planning_failure",
    "prediction_failure",
    "final_phase_no_success",
    "terminated",
)


@dataclass
class PolicyConfig:
    action_repeat: bool = True
    max_repeats: int = 10
    max_attempts: int = 20
    jitter: bool = True
    jitter_sigma: float = 0.01
    z_offset_waypoint: float = 0.0
    # The planner's own heuristics: goal perturbation after a planning failure (on with
    # ``jitter``) and its post-grasp z-offset waypoint (m above the goal; 0 disables).
    planner_z_offset: float = 0.1
    # Reuse the last prediction when the failed attempt before left the scene untouched (every
    # step failed to plan, so nothing moved and the observation is the same). Exact for a
    # predictor that is a function of its observation, as the model (seed-0 down-sampling) and
    # the oracle are; off re-runs the predictor on every attempt.
    reuse_unchanged_prediction: bool = True
    # m per goal-in-collision failure of a release (module docstring); 0 disables.
    release_raise: float = 0.02
    # Start-overs per rollout after a lift that left its object behind, and the finger width (m,
    # both fingers) under which the hand holds nothing (module docstring); 0 start-overs disables.
    regrasps: int = 2
    regrasp_width: float = 0.002
    gripper_only: bool = False
    wrist_camera: bool = True
    image_size: int = 128

    @property
    def cameras(self) -> list[str]:
        """The Env's default cameras (``pytax.DEFAULT_CAMERAS``), less the wrist camera when off."""
        import pytax

        return [c for c in pytax.DEFAULT_CAMERAS if self.wrist_camera or c != "wrist"]

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> PolicyConfig:
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})


def make_env(
    task: str, config: PolicyConfig, images: bool = False, env_factory: Callable | None = None
) -> Any:
    """The ``pytax.Env`` of a policy config (action repeat and camera set applied)."""
    if env_factory is None:
        import pytax

        env_factory = pytax.Env
    return env_factory(
        task,
        image_size=config.image_size,
        cameras=config.cameras,
        images=images,
        action_repeats=config.max_repeats if config.action_repeat else 0,
        planner_perturbation_tries=None if config.jitter else 0,
        planner_z_offset=config.planner_z_offset,
    )


def split_observation(
    obs: Mapping[str, Any],
    label_map: Sequence[Mapping[str, Any]],
    phase_index: int,
    action_objects: Sequence[str],
    gripper_only: bool = False,
) -> dict[str, np.ndarray]:
    """``action_points/rgb/labels`` and ``anchor_points/rgb/labels`` of a live observation, cut by
    ``pytax.split_action_anchor`` (the rule the training samples were cut with). ``label_map`` is
    ``env.labels``. ValueError when either cloud is empty."""
    import pytax

    objects = list(action_objects)
    sides = pytax.split_action_anchor(obs["labels"], label_map, phase_index, objects, gripper_only)
    return {
        f"{side}_{key}": np.asarray(obs[key])[idx]
        for side, idx in zip(("action", "anchor"), sides, strict=True)
        for key in ("points", "rgb", "labels")
    }


# ----------------------------------------------------------------------------- predictors


class Predictor(Protocol):
    """Returns T_hat (4, 4), the world-frame transform to apply to the current TCP pose."""

    n_phases: int
    use_rgb: bool

    def __call__(
        self, clouds: dict[str, np.ndarray], phase_index: int, obs: Mapping[str, Any]
    ) -> np.ndarray: ...


class ModelPredictor:
    """A trained ``TaxPoseModel`` (predicts T_hat) or ``GripperBaseline`` (predicts the next TCP pose,
    returned as T_hat = T_next @ inv(T_grip) so both go through the same composition)."""

    def __init__(self, model: Any, trace: bool = True) -> None:
        from taxpolicy.predictor import CloudPredictor  # lazy: the oracle and fakes need no torch

        self.model = model
        self.cloud = CloudPredictor(model, trace)
        self.n_phases = self.cloud.n_phases
        self.use_rgb = self.cloud.use_rgb

    def __call__(self, clouds: dict[str, np.ndarray], phase_index: int, obs: Mapping[str, Any]) -> np.ndarray:
        return self.cloud.predict_clouds(clouds, phase_index, obs.get("gripper_pose"))


class OraclePredictor:
    """Scripted predictor: T_hat_k = T_expert_k @ inv(T_grip) with T_expert_k the expert's k-th
    waypoint for the current scene (``env.expert_actions()`` after reset). Without ``n_phases`` it
    takes the phase count of the Env it is reset in."""

    use_rgb = False

    def __init__(self, n_phases: int | None = None) -> None:
        self.n_phases = n_phases or 0
        self.poses: list[np.ndarray] = []

    def on_reset(self, env: Any, obs: Mapping[str, Any]) -> None:
        self.poses = [np.asarray(a["pose"], np.float64) for a in env.expert_actions()]
        self.n_phases = self.n_phases or len(env.phases)

    def __call__(self, clouds: dict[str, np.ndarray], phase_index: int, obs: Mapping[str, Any]) -> np.ndarray:
        return self.poses[phase_index] @ np.linalg.inv(np.asarray(obs["gripper_pose"], np.float64))


class PhaseOraclePredictor:
    """The model on every phase but ``oracle_phases``, where the expert's waypoint stands in: the
    success a rollout gains when those phases are predicted perfectly, which tells the phases whose
    prediction error costs success apart from those whose error is harmless."""

    def __init__(self, model: Predictor, oracle_phases: Sequence[int]) -> None:
        self.model = model
        self.oracle = OraclePredictor(model.n_phases)
        self.oracle_phases = frozenset(int(k) for k in oracle_phases)
        self.n_phases = model.n_phases
        self.use_rgb = model.use_rgb

    def on_reset(self, env: Any, obs: Mapping[str, Any]) -> None:
        self.oracle.on_reset(env, obs)
        if hasattr(self.model, "on_reset"):
            self.model.on_reset(env, obs)

    def __call__(self, clouds: dict[str, np.ndarray], phase_index: int, obs: Mapping[str, Any]) -> np.ndarray:
        source = self.oracle if phase_index in self.oracle_phases else self.model
        return source(clouds, phase_index, obs)


# ----------------------------------------------------------------------------- auxiliary


def auxiliary_from_phases(phases: Sequence[Mapping[str, Any]]) -> list[tuple[bool, bool]]:
    return [(bool(p["gripper_open"]), bool(p["ignore_collisions"])) for p in phases]


def auxiliary_from_episode(episode: Any) -> list[tuple[bool, bool]]:
    """(gripper_open, ignore_collisions) per phase as one demonstration executed them (its recorded
    actions, one per phase; the phase table when the counts differ)."""
    actions = list(episode.actions)
    if len(actions) == len(episode.phases):
        return [(bool(a["gripper_open"]), bool(a["ignore_collisions"])) for a in actions]
    return auxiliary_from_phases(episode.phases)


# ----------------------------------------------------------------------------- rollout


@dataclass
class RolloutResult:
    seed: int
    success: bool = False
    phases_completed: int = 0
    failure_phase: int | None = None
    failure_phase_name: str | None = None
    failure_reason: str | None = None
    failure_detail: str | None = None
    attempts: list[int] = field(default_factory=list)
    attempt_failures: list[dict[str, Any]] = field(default_factory=list)
    regrasps: int = 0
    steps: int = 0
    predictions: int = 0
    predict_s: float = 0.0
    wall_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def classify(info: Mapping[str, Any]) -> str:
    """The REASONS entry of a step's planning failure (``info["error"]``, a ``pytax.PlanningError``
    subclass)."""
    import pytax

    error = info.get("error")
    if isinstance(error, type) and issubclass(error, pytax.OutsideWorkspaceError):
        return "prediction_outside_workspace"
    return "motion_planning_failure"


class TaxPolicy:
    """Algorithm 1 with the execution heuristics of ``PolicyConfig``."""

    def __init__(
        self,
        predictor: Predictor,
        config: PolicyConfig | None = None,
        auxiliary: Sequence[tuple[bool, bool]] | None = None,
    ) -> None:
        self.predictor = predictor
        self.config = config or PolicyConfig()
        self.auxiliary = list(auxiliary) if auxiliary is not None else None

    def _step(self, env: Any, pose: np.ndarray, grip: bool, ignore: bool) -> tuple:
        return env.step({"pose": pose, "gripper_open": grip, "ignore_collisions": ignore})

    def rollout(self, env: Any, seed: int) -> RolloutResult:
        """Reset ``env`` to ``seed`` and run every phase; the jitter draws are seeded by ``seed``."""
        cfg = self.config
        t0 = time.perf_counter()
        res = RolloutResult(seed=int(seed))
        rng = np.random.default_rng([int(seed), 0x7A7])
        obs, _ = env.reset(seed=int(seed))
        if hasattr(self.predictor, "on_reset"):
            self.predictor.on_reset(env, obs)
        phases, label_map = env.phases, env.labels
        aux = self.auxiliary or auxiliary_from_phases(phases)
        if len(aux) != len(phases) or self.predictor.n_phases < len(phases):
            raise ValueError(
                f"task has {len(phases)} phases; auxiliary has {len(aux)}, "
                f"predictor {self.predictor.n_phases}"
            )

        def succeed() -> RolloutResult:
            res.success = True
            res.wall_s = time.perf_counter() - t0
            return res

        def fail(k: int, reason: str, detail: str | None) -> RolloutResult:
            res.failure_phase, res.failure_phase_name = k, phases[k]["name"]
            res.failure_reason, res.failure_detail = reason, detail
            res.wall_s = time.perf_counter() - t0
            return res

        home = np.asarray(obs["gripper_pose"], np.float64)
        rejitter = 0  # phases below this index jitter from their first attempt (a start-over)
        grasped = -1  # the latest phase that closed the hand for the next phase to carry
        k = 0
        while k < len(aux):
            grip, ignore = aux[k]
            done_phase = False
            last_reason, last_detail = "motion_planning_failure", None
            holding = not grip and k > 0 and not aux[k - 1][0]
            releasing = grip and k > 0 and not aux[k - 1][0]
            raises = 0
            if len(res.attempts) == k:
                res.attempts.append(0)
            t_hat: np.ndarray | None = None
            first = int(k < rejitter)
            for attempt in range(first, max(1, cfg.max_attempts) + first):
                res.attempts[k] += 1
                if t_hat is None or not cfg.reuse_unchanged_prediction:
                    tp = time.perf_counter()
                    try:
                        objects = phases[k]["action_objects"]
                        clouds = split_observation(obs, label_map, k, objects, cfg.gripper_only)
                        t_hat = np.asarray(self.predictor(clouds, k, obs), np.float64)
                        res.predictions += 1
                    except (ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
                        res.predict_s += time.perf_counter() - tp
                        return fail(k, "prediction_failure", str(exc))
                    res.predict_s += time.perf_counter() - tp
                target = t_hat @ np.asarray(obs["gripper_pose"], np.float64)
                if not np.all(np.isfinite(target)):
                    return fail(k, "prediction_failure", "non-finite prediction")
                if attempt > 0 and cfg.jitter and cfg.jitter_sigma > 0:
                    target = target.copy()
                    target[:3, 3] += rng.normal(0.0, cfg.jitter_sigma, 3)
                if raises:
                    target = target.copy()
                    target[2, 3] += raises * cfg.release_raise
                info: Mapping[str, Any] = {}
                reward, terminated, truncated = 0.0, False, False
                # A step that planned moved the scene, so the next attempt predicts afresh.
                if cfg.z_offset_waypoint > 0 and holding and not ignore:
                    raised = target.copy()
                    raised[2, 3] += cfg.z_offset_waypoint
                    obs, reward, terminated, truncated, info = self._step(env, raised, grip, ignore)
                    if not info.get("failure"):
                        t_hat = None
                    res.steps += 1
                if not info.get("failure") and not (terminated or truncated):
                    obs, reward, terminated, truncated, info = self._step(env, target, grip, ignore)
                    if not info.get("failure"):
                        t_hat = None
                    res.steps += 1
                if info.get("success") or reward >= 1.0:
                    res.phases_completed = k + 1
                    return succeed()
                if info.get("failure"):
                    last_reason, last_detail = classify(info), str(info["failure"])
                    if releasing and info.get("failure_kind") == "goal_in_collision":
                        raises += 1
                    res.attempt_failures.append(
                        {"phase": k, "attempt": attempt, "reason": last_reason, "detail": last_detail}
                    )
                    if terminated or truncated:
                        return fail(k, "terminated", last_detail)
                    continue
                if terminated or truncated:
                    return fail(k, "terminated", None)
                done_phase = True
                break
            if not done_phase:
                return fail(k, last_reason, last_detail)
            # Phase k carried what phase k-1 grasped: did it come along?
            if (
                grasped == k - 1
                and res.regrasps < cfg.regrasps
                and float(np.sum(obs["finger_positions"])) < cfg.regrasp_width
            ):
                # Open where the lift ended, then go home with collisions checked.
                res.regrasps += 1
                for pose, ignore_home in ((obs["gripper_pose"], True), (home, False)):
                    obs, reward, terminated, truncated, info = self._step(
                        env, np.asarray(pose, np.float64), True, ignore_home
                    )
                    res.steps += 1
                    # What the pinch dragged along can still fall where the task wants it.
                    if info.get("success") or reward >= 1.0:
                        return succeed()
                    if terminated or truncated:
                        return fail(k, "terminated", None)
                    if info.get("failure"):
                        return fail(k, classify(info), str(info["failure"]))
                rejitter, grasped, k = k, -1, 0
                continue
            carries = k + 1 < len(phases) and bool(phases[k + 1]["action_objects"])
            if k > 0 and aux[k - 1][0] and not grip and carries:
                grasped = k
            res.phases_completed = max(res.phases_completed, k + 1)
            k += 1
        return fail(len(phases) - 1, "final_phase_no_success", None)

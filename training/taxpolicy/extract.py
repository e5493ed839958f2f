"""Action / anchor split of an observation: the Python twin of Rust's
``taxpose_core::dataset::split_action_anchor`` (the rule ``pytax.keyframe_samples`` applies to the
training samples), used on live observations by the policy.

Rule, for phase ``k`` with action objects ``O_k``:

* action cloud = points labelled with a *gripper* kind or with one of ``O_k``
  (``gripper_only=True``: the gripper labels alone, the Table 2 "gripper-only action" ablation);
* anchor cloud = the whole cloud minus the *background* and *robot arm* labels, and minus the gripper
  labels in phase 0.

Label kinds. A recorded episode carries them (``episode.labels``: dicts with id/name/kind); a live
``pytax.Env`` only has ``label_names``, so kinds are derived from names exactly as the Rust scene does:
``panda_link7``, ``panda_link8``, ``panda_hand``, ``panda_leftfinger``, ``panda_rightfinger`` are the
gripper; ``table`` is the background; every other ``panda_*`` name (``panda_link0`` .. ``panda_link6``
and the ``panda_hand_tcp`` frame) is the robot arm; everything else is an object. Unlabelled points
(label < 0) belong to no kind and are kept in the anchor like the Rust code does.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

GRIPPER_NAMES = frozenset(
    {"panda_link7", "panda_link8", "panda_hand", "panda_leftfinger", "panda_rightfinger"}
)
BACKGROUND_NAMES = frozenset({"table"})
KINDS = ("robot_arm", "gripper", "background", "object")


def kind_of_name(name: str) -> str:
    """The label kind of a scene label name (see the module docstring)."""
    if name in GRIPPER_NAMES:
        return "gripper"
    if name in BACKGROUND_NAMES:
        return "background"
    if name.startswith("panda_"):
        return "robot_arm"
    return "object"


def label_kinds(label_names: Mapping[int, str]) -> dict[int, str]:
    """{label id: kind} from an Env's ``label_names``."""
    return {int(i): kind_of_name(n) for i, n in label_names.items()}


def episode_label_kinds(labels: Sequence[Mapping[str, Any]]) -> dict[int, str]:
    """{label id: kind} from a recorded episode's ``labels``."""
    return {int(d["id"]): str(d["kind"]) for d in labels}


def split_labels(
    kinds: Mapping[int, str],
    label_names: Mapping[int, str],
    phase_index: int,
    action_objects: Sequence[str],
    gripper_only: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """(action label ids, removed-from-anchor label ids) of phase ``phase_index``."""
    by_name = {n: int(i) for i, n in label_names.items()}
    gripper = [i for i, k in kinds.items() if k == "gripper"]
    if not gripper:
        raise ValueError("the label map has no gripper labels")
    action = list(gripper)
    if not gripper_only:
        for name in action_objects:
            if name not in by_name:
                raise ValueError(f"action object {name!r} is not in the label map")
            action.append(by_name[name])
    removed = [i for i, k in kinds.items() if k in ("background", "robot_arm")]
    if phase_index == 0:
        removed += gripper
    return np.asarray(sorted(set(action)), np.int32), np.asarray(sorted(set(removed)), np.int32)


def split_action_anchor(
    points: np.ndarray,
    rgb: np.ndarray | None,
    labels: np.ndarray,
    kinds: Mapping[int, str],
    label_names: Mapping[int, str],
    phase_index: int,
    action_objects: Sequence[str],
    gripper_only: bool = False,
) -> dict[str, np.ndarray]:
    """Split one fused cloud into ``action_points/rgb/labels`` and ``anchor_points/rgb/labels``.
    Raises ValueError when either side is empty (as the Rust code does)."""
    points = np.asarray(points)
    labels = np.asarray(labels)
    rgb = np.zeros_like(points, dtype=np.uint8) if rgb is None else np.asarray(rgb)
    action_ids, removed_ids = split_labels(kinds, label_names, phase_index, action_objects, gripper_only)
    a = np.isin(labels, action_ids)
    b = ~np.isin(labels, removed_ids)
    if not a.any():
        raise ValueError(f"phase {phase_index}: the action cloud is empty (gripper/objects not visible)")
    if not b.any():
        raise ValueError(f"phase {phase_index}: the anchor cloud is empty")
    return {
        "action_points": points[a],
        "action_rgb": rgb[a],
        "action_labels": labels[a],
        "anchor_points": points[b],
        "anchor_rgb": rgb[b],
        "anchor_labels": labels[b],
    }


def split_observation(
    obs: Mapping[str, Any],
    label_names: Mapping[int, str],
    phases: Sequence[Mapping[str, Any]],
    phase_index: int,
    gripper_only: bool = False,
    kinds: Mapping[int, str] | None = None,
) -> dict[str, np.ndarray]:
    """``split_action_anchor`` of a live ``pytax.Env`` observation (kinds derived from the names
    unless given)."""
    kinds = label_kinds(label_names) if kinds is None else kinds
    return split_action_anchor(
        obs["points"],
        obs.get("rgb"),
        obs["labels"],
        kinds,
        label_names,
        phase_index,
        phases[phase_index]["action_objects"],
        gripper_only,
    )


def gripper_only_sample(sample: Mapping[str, Any], kinds: Mapping[int, str]) -> dict[str, Any]:
    """A ``pytax.keyframe_samples`` dict with its action cloud reduced to the gripper points (the
    gripper-only ablation's training samples; the target T* is unchanged)."""
    gripper = [i for i, k in kinds.items() if k == "gripper"]
    keep = np.isin(np.asarray(sample["action_labels"]), gripper)
    if not keep.any():
        raise ValueError(f"phase {sample.get('phase')!r}: no gripper points in the action cloud")
    out = dict(sample)
    for key in ("action_points", "action_rgb", "action_labels"):
        if key in out and out[key] is not None:
            out[key] = np.asarray(out[key])[keep]
    return out

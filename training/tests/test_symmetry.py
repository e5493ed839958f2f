"""Goal symmetry about the TCP z axis: the augmented target re-chosen among the equivalents, folded
validation errors, and the symmetry carried through the sample cache."""

import csv

import numpy as np
import pytest
import torch
from _fake_demos import placeholder_demos
from _taxpose_tiny import tiny_config

from taxpolicy.config import DataConfig
from taxpolicy.data import (
    SYMMETRY_CONTINUOUS,
    augment_sample,
    axis_angle_matrix,
    load_demos,
    nearest_symmetric_goal,
    preprocess_samples,
    transform_points,
)
from taxpolicy.losses import pose_errors
from taxpolicy.synthetic import synthetic_samples
from taxpolicy.train import evaluate, train

Z = np.array([0.0, 0.0, 1.0])


def _pose(r, t):
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = r, t
    return out


def _rz(deg):
    return _pose(axis_angle_matrix(Z, np.radians(deg)), np.zeros(3))


def _angle_deg(t):
    return float(np.degrees(np.arccos(np.clip((np.trace(t[:3, :3]) - 1) / 2, -1, 1))))


def _top_down(p, yaw_deg):
    """Approach straight down (TCP z = world -z), the TCP x axis at ``yaw_deg`` in the table plane."""
    return _pose(axis_angle_matrix(Z, np.radians(yaw_deg)) @ axis_angle_matrix([1, 0, 0], np.pi), p)


class ScriptedRng:
    """Stands in for ``np.random.Generator`` in ``random_transform``: yaws are taken from ``yaws``
    in turn (action, then anchor) and translations are zero."""

    def __init__(self, yaws_deg):
        self.yaws = [np.radians(y) for y in yaws_deg]

    def uniform(self, low, high):
        return self.yaws.pop(0) if high > 1.0 else 0.0

    def normal(self, size):
        return np.ones(size)


def _sample(symmetry, rng_seed=0):
    """A pregrasp -> grasp-like sample: the TCP goes 5 cm straight down, no turn."""
    rng = np.random.default_rng(rng_seed)
    t_action = _top_down(np.array([0.3, 0.1, 0.9]), 20.0)
    t_next = _top_down(np.array([0.3, 0.1, 0.85]), 20.0)
    return {
        "action_points": (rng.normal(size=(64, 3)) * 0.03 + t_action[:3, 3]).astype(np.float32),
        "anchor_points": (rng.normal(size=(128, 3)) * 0.1 + [0.3, 0.1, 0.8]).astype(np.float32),
        "T_action": t_action,
        "T_next": t_next,
        "T_star": t_next @ np.linalg.inv(t_action),
        "phase_index": 1,
        "symmetry": symmetry,
    }


@pytest.mark.parametrize(
    ("symmetry", "action_yaw", "turn", "left"),
    [
        # The action turned 170 deg: the half-turned goal is 10 deg away, the expert's 170.
        (2, 170.0, 180.0, 10.0),
        (1, 170.0, 0.0, 170.0),
        # Quarter turns: 100 deg is nearest the goal turned 90 (by 10 deg).
        (4, 100.0, 90.0, 10.0),
        (4, 30.0, 0.0, 30.0),
        (SYMMETRY_CONTINUOUS, 170.0, 170.0, 0.0),
    ],
)
def test_augmented_target_is_the_nearest_equivalent(symmetry, action_yaw, turn, left):
    s = _sample(symmetry)
    aug = augment_sample(s, ScriptedRng([action_yaw, 0.0]), "yaw")
    t_next = aug["T1"] @ s["T_next"]
    np.testing.assert_allclose(aug["T0"][:3, :3], axis_angle_matrix(Z, np.radians(action_yaw)), atol=1e-12)
    np.testing.assert_allclose(aug["T1"], np.eye(4), atol=1e-12)
    # A world yaw of the action by a is a turn by -a about the top-down TCP's own z axis.
    chosen = t_next @ _rz(-turn) if symmetry != 1 else t_next
    np.testing.assert_allclose(aug["T_next"], chosen, atol=1e-9)
    np.testing.assert_allclose(aug["T_gt"], chosen @ np.linalg.inv(aug["T_action"]), atol=1e-9)
    assert _angle_deg(aug["T_gt"]) == pytest.approx(left, abs=1e-6)
    # The TCP position of the goal is the expert's whichever equivalent is chosen.
    np.testing.assert_allclose(aug["T_gt"] @ aug["T_action"][:, 3], t_next[:, 3], atol=1e-9)


def test_no_augmentation_keeps_the_experts_choice():
    s = _sample(2)
    s["T_action"] = s["T_action"] @ _rz(170.0)  # nearer the half-turned goal, yet kept
    s["T_star"] = s["T_next"] @ np.linalg.inv(s["T_action"])
    aug = augment_sample(s, np.random.default_rng(0), "none")
    np.testing.assert_array_equal(aug["T_gt"], s["T_star"])


@pytest.mark.parametrize("symmetry", [1, 2, 4, SYMMETRY_CONTINUOUS])
@pytest.mark.parametrize("kind", ["yaw", "se3"])
def test_rechosen_target_is_never_farther_than_the_experts(symmetry, kind):
    rng = np.random.default_rng(7)
    s = _sample(symmetry)
    for _ in range(50):
        aug = augment_sample(s, rng, kind)
        expert = aug["T1"] @ s["T_next"]
        turn = np.linalg.inv(expert) @ aug["T_next"]
        # A turn about the goal TCP's own z axis (its position and z axis stay) ...
        np.testing.assert_allclose(turn[:3, 3], 0, atol=1e-9)
        np.testing.assert_allclose(turn[:3, 2], [0, 0, 1], atol=1e-9)
        if symmetry > 0:
            k = np.degrees(np.arctan2(turn[1, 0], turn[0, 0])) / (360.0 / symmetry)
            assert abs(k - round(k)) < 1e-6
        # ... that never makes the target rotation larger.
        strict = _angle_deg(expert @ np.linalg.inv(aug["T_action"]))
        assert _angle_deg(aug["T_gt"]) <= strict + 1e-6
        np.testing.assert_allclose(aug["T_gt"] @ aug["T_action"], aug["T_next"], atol=1e-9)


def test_nearest_goal_of_a_rotation_about_another_axis_keeps_the_goal():
    goal = _top_down(np.zeros(3), 0.0)
    start = goal @ _pose(axis_angle_matrix([1, 0, 0], 0.3), np.zeros(3))  # tilted, not turned
    for symmetry in (2, 4):
        assert nearest_symmetric_goal(goal, start, symmetry) is goal
    np.testing.assert_allclose(nearest_symmetric_goal(goal, start, SYMMETRY_CONTINUOUS), goal, atol=1e-12)


def test_folded_errors():
    rng = np.random.default_rng(3)
    true = torch.from_numpy(np.stack([_top_down(rng.uniform(-1, 1, 3), y) for y in (0, 40, 80, 120, 160)]))
    turns = [180.0, 180.0, 90.0, 37.0, 37.0]
    pred = true @ torch.from_numpy(np.stack([_rz(t) for t in turns]))
    pred[:, :3, 3] += torch.tensor([0.001, 0.0, 0.0], dtype=torch.float64)
    symmetry = torch.tensor([2, 1, 4, SYMMETRY_CONTINUOUS, 2])
    strict, trans = pose_errors(pred, true)
    folded, trans_folded = pose_errors(pred, true, symmetry)
    np.testing.assert_allclose(strict.numpy(), turns, atol=1e-6)
    np.testing.assert_allclose(folded.numpy(), [0.0, 180.0, 0.0, 0.0, 37.0], atol=1e-5)
    torch.testing.assert_close(trans_folded, trans)
    np.testing.assert_allclose(trans.numpy(), 1.0, atol=1e-9)
    # Continuous: what is left is the angle between the z axes.
    tilt5 = _pose(axis_angle_matrix([1, 0, 0], np.radians(5.0)), np.zeros(3))
    tilt = true @ torch.from_numpy(_rz(50.0) @ tilt5)
    got = pose_errors(tilt, true, torch.tensor([SYMMETRY_CONTINUOUS] * 5))[0]
    np.testing.assert_allclose(got.numpy(), 5.0, atol=1e-5)


def test_folded_never_exceeds_strict():
    rng = np.random.default_rng(11)
    rots = [axis_angle_matrix(rng.normal(size=3), rng.uniform(0, np.pi)) for _ in range(40)]
    poses = [_pose(r, rng.normal(size=3)) for r in rots]
    pred, true = torch.from_numpy(np.stack(poses[:20])), torch.from_numpy(np.stack(poses[20:]))
    strict = pose_errors(pred, true)[0]
    prev = strict
    for symmetry in (2, 4, SYMMETRY_CONTINUOUS):  # each group contains the one before
        folded = pose_errors(pred, true, torch.full((20,), symmetry))[0]
        assert (folded <= prev + 1e-9).all()
        prev = folded
    torch.testing.assert_close(pose_errors(pred, true, torch.ones(20, dtype=torch.int64))[0], strict)


def _with_symmetry(samples, symmetries):
    return [dict(s, symmetry=symmetries[s["phase_index"]]) for s in samples]


def test_cache_carries_symmetry(tmp_path):
    demos = placeholder_demos(tmp_path, 2)

    def reader(path):
        return _with_symmetry(synthetic_samples(1, seed=1), [2, SYMMETRY_CONTINUOUS])

    cfg = DataConfig(n_points=32)
    a, hit = load_demos(demos, cfg, tmp_path / "cache", reader=reader)
    b, hit2 = load_demos(demos, cfg, tmp_path / "cache", reader=reader)
    assert not hit and hit2
    assert a["symmetry"].dtype == np.int64
    assert a["symmetry"].tolist() == b["symmetry"].tolist() == [2, -1, 2, -1]
    # Samples without the key (older readers, synthetic data) have none.
    assert preprocess_samples(synthetic_samples(1), cfg)["symmetry"].tolist() == [1, 1]


def test_evaluate_and_metrics_report_folded_errors(tmp_path):
    samples = _with_symmetry(synthetic_samples(2, seed=4), [2, 1])
    cfg = tiny_config(steps=2, log_every=1)
    result = train(cfg, samples, samples, tmp_path, progress=False)
    arrays = preprocess_samples(samples, cfg.data)
    val = evaluate(result.model, arrays)
    for key in ("rot_deg_folded", "rot_deg_folded_p0", "rot_deg_folded_p1"):
        assert key in val
    assert val["rot_deg_folded_p0"] <= val["rot_deg_p0"] + 1e-9
    assert val["rot_deg_folded_p1"] == pytest.approx(val["rot_deg_p1"])  # no symmetry in phase 1
    with open(tmp_path / "metrics.csv") as fh:
        rows = list(csv.DictReader(fh))
    for key in ("val_rot_deg", "val_rot_deg_folded", "val_rot_deg_p0", "val_rot_deg_folded_p0"):
        assert rows[-1][key] != "", key
    assert float(rows[-1]["val_rot_deg_folded"]) == pytest.approx(result.val["rot_deg_folded"])


def test_half_turned_goals_fold_to_the_same_error():
    samples = _with_symmetry(synthetic_samples(1, seed=5), [2, 2])
    arrays = preprocess_samples(samples, DataConfig(n_points=32))
    turned = dict(arrays, T_next=arrays["T_next"] @ _rz(180.0))
    pred = torch.from_numpy(arrays["T_next"])
    strict = pose_errors(pred, torch.from_numpy(turned["T_next"]))[0]
    folded = pose_errors(pred, torch.from_numpy(turned["T_next"]), torch.from_numpy(turned["symmetry"]))[0]
    np.testing.assert_allclose(strict.numpy(), 180.0, atol=1e-5)
    np.testing.assert_allclose(folded.numpy(), 0.0, atol=1e-5)
    origin = np.zeros((1, 3))
    np.testing.assert_allclose(
        transform_points(turned["T_next"][0], origin), transform_points(arrays["T_next"][0], origin)
    )

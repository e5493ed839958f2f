"""scripts/failure_report.py on rollouts recorded here: a missed grasp and a completed demo."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import pytax

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "failure_report.py"


def _load():
    spec = importlib.util.spec_from_file_location("failure_report", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _record(seed: int, phase: str, reason: str) -> dict:
    return {
        "seed": seed,
        "success": False,
        "failure_phase": phase,
        "failure_reason": reason,
        "failure_detail": None,
    }


def test_a_grasp_beside_the_block_reads_as_never_grasped(tmp_path):
    report = _load()
    env = pytax.Env("pick_and_lift", image_size=16, action_repeats=0)
    env.reset(seed=3)
    # Every expert waypoint 15 cm to the side: the gripper closes on nothing.
    for a in env.expert_actions():
        pose = np.array(a["pose"])
        pose[1, 3] += 0.15
        env.step(dict(a, pose=pose))
    env.episode().write(tmp_path / "ep.mcap", observations="none")
    row = report.describe(
        "pick_and_lift", _record(3, "final", "final_phase_no_success"), tmp_path / "ep.mcap"
    )
    assert row["group"] == "never grasped" and row["events"] == []
    # The expert lifts the target; here it stayed on the table. The distractors did not move.
    # Measured 375 mm and 0.0 mm (the sim is deterministic); bounds 3.7x and 1 mm away.
    assert row["offset_from_expert_mm"]["pick_and_lift_target"] > 100
    assert row["offset_from_expert_mm"]["stack_blocks_distractor0"] < 1
    # The first grasp is the expert's moved 15 cm: a pure offset, measured in the expert's hand frame
    # (commanded poses, so exact up to the report's 0.1 mm rounding: 149.99 mm, 0.0 deg).
    assert np.linalg.norm(row["grasp_offset"]["xyz_mm"]) == pytest.approx(150, abs=0.2)
    assert row["grasp_offset"]["rot_deg"] < 0.1


def test_the_expert_demo_ends_on_target(tmp_path):
    report = _load()
    ep = pytax.run_expert("pick_and_lift", 3, image_size=16)
    ep.write(tmp_path / "ep.mcap", observations="none")
    row = report.describe(
        "pick_and_lift", _record(3, "final", "final_phase_no_success"), tmp_path / "ep.mcap"
    )
    assert row["group"] == "still held"
    assert [e.split()[0] for e in row["events"]] == ["grasp"]
    assert max(row["offset_from_expert_mm"].values()) == 0.0
    assert row["grasp_offset"] == {"xyz_mm": [0.0, 0.0, 0.0], "rot_deg": 0.0}
    record = dict(_record(3, None, None), success=True)
    assert report.describe("pick_and_lift", record, tmp_path / "ep.mcap")["group"] == "succeeded"

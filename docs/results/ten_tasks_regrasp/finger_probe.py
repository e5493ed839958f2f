"""The probe behind ``PolicyConfig.regrasp_width``: the expert's actions of a task, with its grasp
waypoint moved in the hand frame, and the finger width (both fingers summed, mm) right after the
close and after the following phase (the lift), beside whether the sim attached the object.

    python docs/results/ten_tasks_regrasp/finger_probe.py put_money_in_safe --seeds 4
"""

from __future__ import annotations

import argparse

import numpy as np

import pytax

# m in the hand frame: x across the fingers, y along their axis, z the approach.
OFFSETS = [
    (0, 0, 0),
    (0.012, 0, 0),
    (-0.015, 0, 0),
    (0, 0.03, 0),
    (0, 0, -0.02),
    (0, 0, 0.015),
    (0.02, 0.02, 0.01),
]


def probe(env: pytax.Env, seed: int, offset: tuple[float, float, float]) -> str:
    env.reset(seed=seed)
    actions = env.expert_actions()
    close_mm = None
    held = None
    for i, action in enumerate(actions):
        action = dict(action)
        grasp = i > 0 and actions[i - 1]["gripper_open"] and not action["gripper_open"]
        if grasp:
            pose = np.asarray(action["pose"], np.float64).copy()
            pose[:3, 3] += pose[:3, :3] @ np.asarray(offset)
            action["pose"] = pose
        obs, _, _, _, info = env.step(action)
        if info.get("failure"):
            return f"failed to plan ({info['failure_kind']})"
        width = 1000 * float(np.sum(obs["finger_positions"]))
        if grasp:
            held, close_mm = info.get("grasped"), width
        elif close_mm is not None:
            return f"attached {held}, after the close {close_mm:.2f} mm, after the lift {width:.2f} mm"
    return "no grasp"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("task", nargs="?", default="put_money_in_safe")
    p.add_argument("--seeds", type=int, default=4, help="scene seeds 0..N-1")
    args = p.parse_args()
    env = pytax.Env(args.task, images=False)
    for seed in range(args.seeds):
        for offset in OFFSETS:
            print(args.task, seed, offset, probe(env, seed, offset))


if __name__ == "__main__":
    main()

"""Reads failed rollouts back from their MCAP logs and says what each one did.

For every failed episode of a ``taxpolicy eval --log-dir`` run (every episode with ``--all``): the
phase and reason it failed on, the grasp and release events, where each moving object ended
against where the expert's demo of the same scene leaves it, and how far the first grasp the
rollout commanded was from the expert's, in the expert's grasp frame (x across the fingers, y along
their axis, z the approach). Failed episodes fall into one of these groups:

* ``never grasped``: the episode got past its grasp phase with no object attached;
* ``planning``: a phase ran out of its attempts without a plan;
* ``still held``: the object was in the hand when the episode ended;
* ``released off target``: released, but the objects did not end where the expert puts them.

    taxpolicy eval --task put_money_in_safe --checkpoint RUN --episodes 40 --out ev.json --log-dir logs
    python scripts/failure_report.py --eval ev.json --logs logs

Prints a markdown table and the count per group; ``--json`` writes the rows as well.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

import pytax
from taxpolicy.diagnose import pose_error


def _final_objects(ep: pytax.Episode) -> dict[str, np.ndarray]:
    return {k: np.asarray(v) for k, v in ep.object_poses(len(ep) - 1).items()}


def describe(task: str, record: dict[str, Any], log: Path) -> dict[str, Any]:
    """One episode: its events, where its objects ended relative to the expert's and its first
    grasp against the expert's."""
    ep = pytax.read_episode(log)
    events = [e for e in ep.events if e["kind"] in ("grasp", "release")]
    names = [p["name"] for p in ep.phases]
    # Past the grasp phase (the first that closes the gripper after an open one) with nothing held.
    closes = [
        i
        for i, p in enumerate(ep.phases)
        if not p["gripper_open"] and i > 0 and ep.phases[i - 1]["gripper_open"]
    ]
    past_grasp = (
        bool(closes) and record["failure_phase"] in names and names.index(record["failure_phase"]) > closes[0]
    )
    expert = pytax.run_expert(task, record["seed"], image_size=16)
    grasp = _grasp_offset(ep, expert, closes[0]) if closes and expert.success else None
    offsets = {}
    if expert.success:
        want = _final_objects(expert)
        for name, pose in _final_objects(ep).items():
            if name in want:
                offsets[name] = round(float(np.linalg.norm(pose[:3, 3] - want[name][:3, 3])) * 1000, 1)
    held = bool(events) and events[-1]["kind"] == "grasp"
    if record["success"]:
        group = "succeeded"
    elif past_grasp and not any(e["kind"] == "grasp" for e in events):
        group = "never grasped"
    elif record["failure_reason"] == "motion_planning_failure":
        group = "planning"
    elif held:
        group = "still held"
    else:
        group = "released off target"
    return {
        "seed": record["seed"],
        "phase": record["failure_phase"],
        "reason": record["failure_reason"],
        "detail": record.get("failure_detail"),
        "group": group,
        "events": [f"{e['kind']} {e.get('object', '')} @{e['frame']}".strip() for e in events],
        "offset_from_expert_mm": offsets,
        "grasp_offset": grasp,
    }


def _grasp_offset(ep: pytax.Episode, expert: pytax.Episode, phase: int) -> dict[str, Any] | None:
    """The rollout's first closing action against the expert's grasp (``phase``'s action): the
    position offset in the expert's grasp frame (mm) and the rotation between them (deg)."""
    closing = [a for a in ep.actions if not a["gripper_open"]]
    if not closing or phase >= len(expert.actions):
        return None
    want, got = np.asarray(expert.actions[phase]["pose"]), np.asarray(closing[0]["pose"])
    local = want[:3, :3].T @ (got[:3, 3] - want[:3, 3])
    rot, _, _ = pose_error(got, want, 1)
    return {"xyz_mm": [round(float(v) * 1000, 1) for v in local], "rot_deg": round(rot, 1)}


def _grasp_summary(rows: list[dict[str, Any]]) -> list[str]:
    """Mean absolute grasp offsets per group."""
    lines = []
    for group in sorted({r["group"] for r in rows}):
        g = [r["grasp_offset"] for r in rows if r["group"] == group and r["grasp_offset"]]
        if g:
            xyz = np.abs(np.array([o["xyz_mm"] for o in g])).mean(0)
            rot = np.mean([o["rot_deg"] for o in g])
            x, y, z = xyz
            lines.append(f"- {group} ({len(g)}): |x| {x:.1f}, |y| {y:.1f}, |z| {z:.1f} mm, {rot:.1f} deg")
    return lines


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--eval", required=True, help="results JSON of taxpolicy eval")
    p.add_argument("--logs", required=True, help="its --log-dir")
    p.add_argument("--json", help="also write the rows here")
    p.add_argument("--all", action="store_true", help="describe the successful episodes too")
    args = p.parse_args()
    ev = json.loads(Path(args.eval).read_text())
    rows = []
    for r in ev["records"]:
        if r["success"] and not args.all:
            continue
        log = Path(args.logs) / f"episode_{r['seed']}.mcap"
        if not log.exists():
            raise SystemExit(f"no log for seed {r['seed']} in {args.logs}: run the eval with --log-dir")
        rows.append(describe(ev["task"], r, log))
    failed = sum(r["group"] != "succeeded" for r in rows)
    print(f"{ev['task']}: {failed} failed of {ev['episodes']} episodes\n")
    print("| seed | group | failed in | events | object end vs expert (mm) | grasp vs expert (mm; deg) |")
    print("|---|---|---|---|---|---|")
    for row in rows:
        off = ", ".join(f"{k} {v:.0f}" for k, v in row["offset_from_expert_mm"].items())
        why = (row["reason"] or "") + (f" ({row['detail']})" if row["detail"] else "")
        where = f"{row['phase']}: {why}" if row["phase"] else ""
        g = row["grasp_offset"]
        grasp = f"{', '.join(f'{v:.0f}' for v in g['xyz_mm'])}; {g['rot_deg']:.0f}" if g else ""
        print(f"| {row['seed']} | {row['group']} | {where} | {'; '.join(row['events'])} | {off} | {grasp} |")
    groups: dict[str, int] = {}
    for row in rows:
        groups[row["group"]] = groups.get(row["group"], 0) + 1
    print("\n" + ", ".join(f"{g}: {n}" for g, n in sorted(groups.items(), key=lambda x: -x[1])))
    summary = _grasp_summary(rows)
    if summary:
        print("\nFirst grasp against the expert's, mean per group:\n" + "\n".join(summary))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Fingerprints of expert demos, to show that a refactor changes no behaviour.

For every task and seeds ``0..N-1``: one expert demo in memory (``pytax.run_expert``), hashed over its
joint and finger trajectories, gripper states and poses, object poses, actions, keyframes, the
observations at its recorded frames, the training samples (``pytax.keyframe_samples``) and the
down-sampled arrays the trainer caches (``data.preprocess_samples``). Each demo is also written to
MCAP and re-simulated by ``taxsim replay`` at zero tolerance.

    python scripts/fingerprint_demos.py --seeds 20 --out before.json
    (change the code, rebuild)
    python scripts/fingerprint_demos.py --seeds 20 --out after.json --compare before.json

Exit status 1 when ``--compare`` finds a difference or a replay diverges.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np


def _update(h: Any, value: Any) -> None:
    """Feed a nested structure of arrays, numbers and strings into a hash, in a fixed order."""
    if isinstance(value, dict):
        for k in sorted(value, key=str):
            h.update(str(k).encode())
            _update(h, value[k])
    elif isinstance(value, list | tuple):
        h.update(b"[%d" % len(value))
        for v in value:
            _update(h, v)
    elif isinstance(value, np.ndarray):
        a = np.ascontiguousarray(value)
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(a.tobytes())
    else:
        h.update(repr(value).encode())


def digest(value: Any) -> str:
    h = hashlib.sha256()
    _update(h, value)
    return h.hexdigest()[:16]


def fingerprint(task: str, seed: int, image_size: int, tmp: Path) -> dict[str, Any]:
    import pytax
    from taxpolicy.config import DataConfig
    from taxpolicy.data import preprocess_samples

    ep = pytax.run_expert(task, seed, image_size=image_size)
    frames = range(len(ep))
    out: dict[str, Any] = {
        "success": bool(ep.success),
        "frames": len(ep),
        "trajectory": digest(
            [ep.joint_positions, ep.joint_velocities, ep.finger_positions, ep.gripper_open, ep.gripper_pose]
        ),
        "objects": digest([ep.object_poses(i) for i in frames]),
        "actions": digest(ep.actions),
        "keyframes": list(ep.keyframes),
        "observations": digest([ep.observation(i) for i in ep.observed_frames]),
    }
    if ep.success:
        try:
            samples = list(pytax.keyframe_samples(ep))
        except ValueError as exc:
            out["samples"] = f"unusable: {exc}"
        else:
            out["samples"] = digest(samples)
            out["arrays"] = digest(preprocess_samples(samples, DataConfig()))
    path = tmp / f"{task}_{seed}.mcap"
    ep.write(str(path))
    cmd = ["taxsim", "replay", str(path), "--tolerance", "0"]
    replay = subprocess.run(cmd, capture_output=True, text=True)
    out["replay_exit"] = replay.returncode
    return out


def main(argv: list[str] | None = None) -> int:
    import pytax

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=20, help="seeds 0..N-1 per task")
    p.add_argument("--tasks", nargs="+", default=None, help="default: every task")
    p.add_argument("--image-size", type=int, default=64)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--compare", type=Path, default=None, help="an earlier --out file to compare with")
    args = p.parse_args(argv)

    tasks = args.tasks or list(pytax.tasks())
    result: dict[str, dict[str, Any]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for task in tasks:
            result[task] = {
                str(s): fingerprint(task, s, args.image_size, Path(tmp)) for s in range(args.seeds)
            }
            bad = [s for s, f in result[task].items() if f["replay_exit"] != 0]
            print(f"{task}: {args.seeds} demos, replay divergent: {bad or 'none'}", file=sys.stderr)
    args.out.write_text(json.dumps(result, indent=1, sort_keys=True))
    status = 0
    if any(f["replay_exit"] != 0 for t in result.values() for f in t.values()):
        status = 1
    if args.compare is not None:
        before = json.loads(args.compare.read_text())
        diffs = [
            f"{task} seed {s} {key}"
            for task in tasks
            for s, f in result[task].items()
            for key in sorted(set(f) | set(before.get(task, {}).get(s, {})))
            if f.get(key) != before.get(task, {}).get(s, {}).get(key)
        ]
        print(f"compared with {args.compare}: {len(diffs)} differences", file=sys.stderr)
        for d in diffs[:50]:
            print("  " + d, file=sys.stderr)
        status = status or int(bool(diffs))
    return status


if __name__ == "__main__":
    raise SystemExit(main())

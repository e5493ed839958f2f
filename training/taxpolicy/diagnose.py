"""``taxpolicy diagnose``: what a trained model gets right, measured on expert episodes of unseen scenes.

For each evaluation scene seed (``1_000_000 + SEED + i``, the scenes ``taxpolicy eval`` uses) the expert
solves the task in memory; its keyframe samples are fed to the model, phase by phase, exactly as at
training time. Reported per phase: the mean rotation error (deg; strict, and folded over the phase's
goal symmetry) and translation error (mm) of the predicted next TCP pose; and for phase 0 the
**right-object rate**: the fraction of scenes where the object nearest the predicted TCP position is
the object nearest the expert's (the target, not a distractor of the same shape). Objects are the
anchor cloud's points of kind ``object``, by label, compared by centroid.

Unlike validation error on held-out demos, these scenes are the evaluation's own, so a low right-object
rate here explains rollouts that go for the wrong object.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from taxpolicy.data import UnusableDemo, episode_samples
from taxpolicy.evaluate import eval_seeds, write_json
from taxpolicy.predictor import CloudPredictor
from taxpolicy.progress import Progress
from taxpolicy.runtime import configure_cpu


def nearest_object(position: np.ndarray, points: np.ndarray, labels: np.ndarray, objects: set[int]) -> int:
    """The label among ``objects`` whose points' centroid is nearest ``position`` (-1: none visible)."""
    best, best_d = -1, np.inf
    for lab in sorted(objects):
        mask = labels == lab
        if not mask.any():
            continue
        d = float(np.linalg.norm(points[mask].mean(0) - position))
        if d < best_d:
            best, best_d = lab, d
    return best


def pose_error(pred: np.ndarray, true: np.ndarray, symmetry: int) -> tuple[float, float, float]:
    """(strict rotation deg, symmetry-folded rotation deg, translation mm) of one predicted pose."""
    import torch

    from taxpolicy.losses import pose_errors

    p, t = torch.from_numpy(pred[None]), torch.from_numpy(true[None])
    rot, trans = pose_errors(p, t)
    folded, _ = pose_errors(p, t, torch.tensor([symmetry]))
    return float(rot[0]), float(folded[0]), float(trans[0])


def diagnose(
    predictor: CloudPredictor, task: str, seeds: Sequence[int], image_size: int = 128, progress: bool = True
) -> dict[str, Any]:
    """Per-phase errors and the phase-0 right-object rate of a trained model (``predictor``) on the
    experts of ``seeds``."""
    import pytax

    rot: dict[int, list[float]] = {}
    folded: dict[int, list[float]] = {}
    trans: dict[int, list[float]] = {}
    right, scored, skipped = 0, 0, []
    names: list[str] = []
    bar = Progress(len(seeds), f"diagnose {task}", "scenes", enabled=progress)
    for seed in seeds:
        try:
            ep = pytax.run_expert(task, int(seed), image_size=image_size)
        except RuntimeError:  # the expert's own plan failed on this scene: nothing to compare with
            ep = None
        bar.update(1)
        if ep is None or not ep.success:
            skipped.append(int(seed))
            continue
        try:
            samples = episode_samples(ep)
        except UnusableDemo:
            skipped.append(int(seed))
            continue
        kinds = ep.label_kinds
        objects = {i for i, k in kinds.items() if k == "object"}
        names = [s["phase"] for s in samples]
        for s in samples:
            k = int(s["phase_index"])
            pred = predictor.predict_clouds(s, k, s["T_action"], next_tcp=True)
            true = np.asarray(s["T_next"], np.float64)
            r, f, t = pose_error(pred, true, int(s.get("symmetry", 1)))
            rot.setdefault(k, []).append(r)
            folded.setdefault(k, []).append(f)
            trans.setdefault(k, []).append(t)
            if k == 0 and objects:
                pts, labs = np.asarray(s["anchor_points"]), np.asarray(s["anchor_labels"])
                want = nearest_object(true[:3, 3], pts, labs, objects)
                got = nearest_object(pred[:3, 3], pts, labs, objects)
                if want >= 0:
                    scored += 1
                    right += int(got == want)
    bar.close()
    phases = {
        (names[k] if k < len(names) else str(k)): {
            "rot_deg": float(np.mean(rot[k])),
            "rot_deg_folded": float(np.mean(folded[k])),
            "trans_mm": float(np.mean(trans[k])),
            "samples": len(rot[k]),
        }
        for k in sorted(rot)
    }
    return {
        "task": task,
        "seeds": [int(seeds[0]), int(seeds[-1])] if len(seeds) else [],
        "scenes": len(seeds) - len(skipped),
        "skipped_seeds": skipped,
        "phases": phases,
        "right_object": {"right": right, "scored": scored, "rate": right / scored if scored else None},
    }


def format_diagnosis(d: dict[str, Any]) -> str:
    lines = [f"{d['task']}: {d['scenes']} expert scenes (seeds {d['seeds']})"]
    for name, p in d["phases"].items():
        lines.append(
            f"  {name:<12} {p['trans_mm']:7.1f} mm {p['rot_deg']:7.1f} deg "
            f"(folded {p['rot_deg_folded']:.1f}) ({p['samples']} samples)"
        )
    r = d["right_object"]
    if r["scored"]:
        lines.append(f"  right object in phase 0: {r['right']}/{r['scored']} = {100 * r['rate']:.1f}%")
    return "\n".join(lines)


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "diagnose",
        help="per-phase errors and the right-object rate of a checkpoint on unseen expert scenes",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--task", required=True)
    p.add_argument("--checkpoint", required=True, help="checkpoint.pt or its run directory")
    p.add_argument("--episodes", type=int, default=100, help="expert scenes (default 100)")
    p.add_argument("--seed", type=int, default=0, help="scene i uses seed 1_000_000 + SEED + i")
    p.add_argument("--image-size", type=int, default=128)
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--out", default=None, help="write the JSON here")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_cmd)


def _cmd(args: argparse.Namespace) -> int:
    from taxpolicy.checkpoint import load_checkpoint

    configure_cpu(args.threads)
    predictor = CloudPredictor(load_checkpoint(args.checkpoint))
    seeds = eval_seeds(args.episodes, args.seed)
    d = diagnose(predictor, args.task, seeds, args.image_size, not args.no_progress)
    d["checkpoint"] = str(Path(args.checkpoint))
    print(format_diagnosis(d))
    if args.out:
        write_json(args.out, d)
    else:
        print(json.dumps(d["right_object"]))
    return 0

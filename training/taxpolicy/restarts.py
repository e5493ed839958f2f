"""Training restarts: several seeds of one recipe, the one with the lowest validation error kept.

At the cpu budget a recipe's outcome can hinge on the seed. put_knife_on_chopping_board, two
seed-0 runs that differ only in how a short label's points are padded: 40.6% and 90% success, with
validation translation errors of 28.8 and 21.1 mm. Selecting among seeds by the held-out demos'
error is ordinary model selection; it never looks at evaluation scenes.

``OUT/restart<k>/`` holds each seed's run (seed ``train.seed + k``); the winner's checkpoint,
config and metrics are copied to ``OUT`` and ``OUT/restarts.json`` lists every seed's validation
errors and the choice. Finished restarts are reused, so an interrupted run resumes.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path
from typing import Any

from taxpolicy.checkpoint import CHECKPOINT_NAME, load_checkpoint
from taxpolicy.config import Config
from taxpolicy.train import Samples, TrainResult, train

#: The validation error restarts are ranked by: the mean translation error of the TCP (mm).
CRITERION = "trans_mm"
_RUN_FILES = (CHECKPOINT_NAME, "config.json", "metrics.csv")


def train_restarts(
    config: Config,
    samples_train: Samples,
    samples_val: Samples | None,
    out_dir: str | Path,
    *,
    restarts: int,
    steps: int | None = None,
    progress: bool = True,
) -> TrainResult:
    """``train`` with ``restarts`` seeds; returns the result of the one with the lowest
    validation ``CRITERION``. One restart is plain ``train`` into ``out_dir``."""
    if restarts < 1:
        raise ValueError(f"restarts must be at least 1, got {restarts}")
    if restarts == 1:
        return train(config, samples_train, samples_val, out_dir, steps=steps, progress=progress)
    if samples_val is None:
        raise ValueError("restarts are chosen by validation error: give validation samples")
    out_dir = Path(out_dir)
    runs: list[dict[str, Any]] = []
    results: dict[int, TrainResult] = {}
    for k in range(restarts):
        seed = config.train.seed + k
        run_dir = out_dir / f"restart{k}"
        done = run_dir / "done.json"
        if done.exists() and json.loads(done.read_text()).get("seed") == seed:
            runs.append(json.loads(done.read_text()))
            continue
        cfg = dataclasses.replace(config, train=dataclasses.replace(config.train, seed=seed))
        res = train(cfg, samples_train, samples_val, run_dir, steps=steps, progress=progress)
        results[k] = res
        entry = {"restart": k, "seed": seed, "step": res.step, "val": res.val}
        done.write_text(json.dumps(entry, indent=1))
        runs.append(entry)
    best = min(runs, key=lambda r: r["val"][CRITERION])
    k = best["restart"]
    for name in _RUN_FILES:
        shutil.copy2(out_dir / f"restart{k}" / name, out_dir / name)
    summary = {"criterion": CRITERION, "chosen": k, "seed": best["seed"], "restarts": runs}
    (out_dir / "restarts.json").write_text(json.dumps(summary, indent=1))
    if k in results:
        return results[k]
    model = load_checkpoint(out_dir / CHECKPOINT_NAME)
    cfg = dataclasses.replace(config, train=dataclasses.replace(config.train, seed=best["seed"]))
    return TrainResult(model=model, config=cfg, step=best["step"], val=best["val"])

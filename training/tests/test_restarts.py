"""Training restarts: every seed trained, the lowest validation error kept, finished seeds reused."""

import json

import pytest
import torch
from _taxpose_tiny import tiny_config

from taxpolicy.checkpoint import load_checkpoint
from taxpolicy.restarts import CRITERION, train_restarts
from taxpolicy.synthetic import synthetic_samples
from taxpolicy.train import train


def test_the_lowest_validation_error_is_kept(tmp_path):
    cfg = tiny_config(steps=3)
    tr, va = synthetic_samples(2, seed=1), synthetic_samples(1, seed=2)
    res = train_restarts(cfg, tr, va, tmp_path, restarts=3, progress=False)
    summary = json.loads((tmp_path / "restarts.json").read_text())
    errors = [r["val"][CRITERION] for r in summary["restarts"]]
    assert [r["seed"] for r in summary["restarts"]] == [0, 1, 2]
    assert len(set(errors)) == 3, "seeds should train differently"
    assert summary["chosen"] == errors.index(min(errors))
    assert res.val[CRITERION] == min(errors) and res.config.train.seed == summary["seed"]
    # The run folder's checkpoint is the winner's, and plain train() of that seed reproduces it.
    kept = load_checkpoint(tmp_path / "checkpoint.pt").state_dict()
    cfg.train.seed = summary["seed"]
    again = train(cfg, tr, va, tmp_path / "again", progress=False).model.state_dict()
    assert all(torch.equal(kept[k], again[k]) for k in kept)


def test_finished_restarts_are_reused(tmp_path):
    cfg = tiny_config(steps=2)
    tr, va = synthetic_samples(2, seed=1), synthetic_samples(1, seed=2)
    train_restarts(cfg, tr, va, tmp_path, restarts=2, progress=False)
    stamps = [(tmp_path / f"restart{k}" / "checkpoint.pt").stat().st_mtime_ns for k in range(2)]
    res = train_restarts(cfg, tr, va, tmp_path, restarts=2, progress=False)
    assert [(tmp_path / f"restart{k}" / "checkpoint.pt").stat().st_mtime_ns for k in range(2)] == stamps
    assert (
        res.val
        == json.loads((tmp_path / "restarts.json").read_text())["restarts"][res.config.train.seed]["val"]
    )


def test_restarts_need_validation_samples(tmp_path):
    cfg = tiny_config(steps=1)
    with pytest.raises(ValueError, match="validation"):
        train_restarts(cfg, synthetic_samples(1, seed=1), None, tmp_path, restarts=2, progress=False)
    with pytest.raises(ValueError, match="at least 1"):
        train_restarts(cfg, synthetic_samples(1, seed=1), None, tmp_path, restarts=0, progress=False)

"""The per-label point budget of the down-sampling (``DataConfig.label_budget``)."""

from __future__ import annotations

import numpy as np
import pytest

from taxpolicy.clouds import label_budgets, prepare_cloud
from taxpolicy.config import Config, cpu_config
from taxpolicy.data import preprocess_samples


def _cloud(counts: dict[int, int], seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Compact blobs, one per label (no outliers at the 0.1 m radius)."""
    rng = np.random.default_rng(seed)
    pts, labels = [], []
    for i, (label, c) in enumerate(counts.items()):
        pts.append(rng.normal(0, 0.01, (c, 3)) + [0.05 * i, 0.0, 0.0])
        labels.append(np.full(c, label, np.int32))
    return np.concatenate(pts), np.concatenate(labels)


def test_budgets_water_fill() -> None:
    labels = np.repeat([1, 2, 3, 4], [5000, 900, 15, 8])
    b = label_budgets(labels, 256)
    assert sum(b.values()) == 256
    assert b[3] == 15 and b[4] == 8  # small labels are kept whole
    assert b[1] + b[2] == 256 - 23 and abs(b[1] - b[2]) <= 1
    assert label_budgets(np.repeat([1, 2], [3, 4]), 256) == {1: 3, 2: 4}  # fewer points than n


def test_prepare_cloud_keeps_each_labels_share() -> None:
    pts, labels = _cloud({7: 4000, 8: 600, 9: 12})
    xyz, rgb = prepare_cloud(pts, None, 128, seed=3, labels=labels)
    assert xyz.shape == (128, 3) and rgb.shape == (128, 3)
    # Which label each sampled point came from, through the unique coordinates of the blobs.
    lookup = {tuple(p): lab for p, lab in zip(pts.astype(np.float32), labels, strict=True)}
    got = np.array([lookup[tuple(p)] for p in xyz])
    want = label_budgets(labels, 128)
    assert {int(k): int((got == k).sum()) for k in want} == want
    # Plain FPS by extent gives the 12-point label fewer than all of its points here.
    plain, _ = prepare_cloud(pts, None, 128, seed=3)
    assert sum(lookup[tuple(p)] == 9 for p in plain) < 12
    again, _ = prepare_cloud(pts, None, 128, seed=3, labels=labels)
    assert np.array_equal(xyz, again)


def test_prepare_cloud_pads_a_short_cloud() -> None:
    pts, labels = _cloud({1: 30, 2: 20})
    xyz, _ = prepare_cloud(pts, None, 64, labels=labels)
    assert xyz.shape == (64, 3)
    assert len(np.unique(xyz, axis=0)) == 50


def test_bad_labels_raise() -> None:
    pts, labels = _cloud({1: 30})
    with pytest.raises(ValueError, match="labels for"):
        prepare_cloud(pts, None, 16, labels=labels[:-1])


def test_config_must_agree() -> None:
    cfg = cpu_config()
    assert cfg.data.label_budget and cfg.model.label_budget  # the preset's choice
    cfg.data.label_budget = False
    with pytest.raises(ValueError, match="label_budget"):
        cfg.validate()
    cfg.model.label_budget = False
    assert not Config.from_json(cfg.to_json()).model.label_budget


def test_preprocess_uses_the_budget_only_when_on() -> None:
    # A small label inside a larger one (a finger against the hand): FPS by extent rarely picks it.
    rng = np.random.default_rng(0)
    pts = np.concatenate([rng.normal(0, 0.02, (3000, 3)), rng.normal(0, 0.002, (10, 3))])
    labels = np.repeat(np.array([1, 2], np.int32), [3000, 10])
    eye = np.eye(4)
    sample = {
        "phase_index": 0,
        "action_points": pts,
        "action_labels": labels,
        "anchor_points": pts,
        "anchor_labels": labels,
        "T_action": eye,
        "T_next": eye,
    }
    on, off = cpu_config(), cpu_config()
    off.data.label_budget = off.model.label_budget = False
    a_on = preprocess_samples([sample], on.data)
    a_off = preprocess_samples([sample], off.data)
    assert (a_on["anchor_labels"][0] == 2).sum() == 10
    assert (a_off["anchor_labels"][0] == 2).sum() < 10

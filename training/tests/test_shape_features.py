"""Per-object shape features: what they encode, and that training and inference compute the same."""

import dataclasses

import numpy as np
import pytest
import torch
from _taxpose_tiny import tiny_config

from taxpolicy.clouds import prepare_cloud, shape_features
from taxpolicy.config import SHAPE_CHANNELS
from taxpolicy.data import KeyframeDataset, preprocess_samples
from taxpolicy.model import TaxPoseModel
from taxpolicy.predictor import CloudPredictor
from taxpolicy.synthetic import synthetic_samples
from taxpolicy.train import forward_batch


def _handle(yaw: float) -> np.ndarray:
    """A 9 x 5 x 3 grid through a 26 x 16 x 60 mm box (the knife handle's size), long side at ``yaw``."""
    g = np.meshgrid(np.linspace(-0.013, 0.013, 9), np.linspace(-0.008, 0.008, 5), [-0.03, 0.0, 0.03])
    p = np.stack([a.ravel() for a in g], axis=1)
    c, s = np.cos(yaw), np.sin(yaw)
    return p @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T + [0.3, -0.1, 0.8]


@pytest.mark.parametrize("yaw", [0.0, 0.4, 1.2, 2.9])
def test_the_features_give_an_objects_long_axis_whatever_its_sign(yaw):
    pts = np.concatenate([_handle(yaw), np.random.default_rng(1).normal(0, 0.1, (40, 3))])
    labels = np.repeat([7, 3], [135, 40])
    f = shape_features(pts, labels)
    assert f.shape == (175, SHAPE_CHANNELS) and f.dtype == np.float32
    np.testing.assert_array_equal(f[:135], np.broadcast_to(f[0], (135, SHAPE_CHANNELS)))  # one row per object
    # The grid's moments are exact (variances 70.4, 32 and 600 mm^2 along its axes), so every
    # figure below is closed-form; the tolerances cover float32 output and the 3-digit constants.
    doubled = np.arctan2(f[0, 1], f[0, 0])
    assert abs(np.angle(np.exp(1j * (doubled - 2 * yaw)))) < 1e-4
    # Elongation (l1 - l2) / (l1 + l2): (70.4 - 32) / 102.4 = 0.375.
    np.testing.assert_allclose(np.hypot(f[0, 0], f[0, 1]), 0.375, atol=1e-3)
    np.testing.assert_allclose(shape_features(_handle(yaw + np.pi), labels[:135]), f[:135], atol=1e-6)
    # Vertical share 600 / 702.4 = 0.854; RMS radius sqrt(702.4) mm = 26.5 mm = 0.265 x 10 cm.
    np.testing.assert_allclose(f[0, 2:], [0.854, 0.265], atol=1e-3)
    assert not np.allclose(f[135], f[0])


def test_small_labels_get_zeros_and_bad_input_raises():
    corners = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float64)
    f = shape_features(corners, np.array([1, 1, 2, 2]))
    np.testing.assert_array_equal(f, 0)
    with pytest.raises(ValueError, match="labels for"):
        shape_features(np.zeros((3, 3)), np.zeros(2))
    with pytest.raises(ValueError, match="need the points' labels"):
        prepare_cloud(np.zeros((10, 3)), None, 4, shape=True)


def test_the_features_ride_on_colour_and_need_labels():
    cfg = tiny_config()
    cfg.model.shape_features = True
    cfg.model.label_budget = cfg.data.label_budget = False
    # Without colour (or in the baseline, which reads none) they are not used, so nothing to check.
    assert not cfg.model.uses_shape_features
    cfg.validate()
    cfg.model.use_rgb = True
    assert cfg.model.uses_shape_features
    with pytest.raises(ValueError, match="shape_features"):
        cfg.validate()
    cfg.model.arch = "baseline"
    assert not cfg.model.uses_shape_features
    cfg.validate()


def _labelled(s):
    s = dict(s)
    for side in ("action", "anchor"):
        n = len(s[f"{side}_points"])
        s[f"{side}_labels"] = (np.arange(n) * 3 // n).astype(np.int32)  # three objects per cloud
    return s


def test_inference_prepares_the_features_as_training_does():
    cfg = tiny_config()
    m = dataclasses.replace(cfg.model, use_rgb=True, rgb_edges=True, label_budget=True, shape_features=True)
    cfg = dataclasses.replace(cfg, model=m, data=dataclasses.replace(cfg.data, label_budget=True)).validate()
    torch.manual_seed(0)
    model = TaxPoseModel(cfg.model).eval()
    s = _labelled(synthetic_samples(1, seed=3)[1])
    ds = KeyframeDataset(preprocess_samples([s], cfg.data), "none", shape_features=True)
    batch = ds.batch([0])
    assert batch["anchor_rgb"].shape[-1] == 3 + SHAPE_CHANNELS
    with torch.no_grad():
        want = forward_batch(model, batch, torch.device("cpu"))["T_world"][0].numpy()
    labels = (s["action_labels"], s["anchor_labels"])
    got = CloudPredictor(model).predict(
        s["action_points"], s["anchor_points"], 1, s["action_rgb"], s["anchor_rgb"], None, *labels
    )
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    # The features matter: the same points with every anchor point in one object predict otherwise.
    one = np.zeros_like(s["anchor_labels"])
    other = CloudPredictor(model).predict(
        s["action_points"], s["anchor_points"], 1, s["action_rgb"], s["anchor_rgb"], None, labels[0], one
    )
    assert not np.allclose(other, want, atol=1e-6)

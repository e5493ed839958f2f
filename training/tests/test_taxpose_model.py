import dataclasses

import numpy as np
import pytest
import torch
from _taxpose_tiny import tiny_config

from taxpolicy.checkpoint import load_checkpoint
from taxpolicy.model import GripperBaseline, TaxPoseModel, build_model
from taxpolicy.model.dgcnn import knn_graph
from taxpolicy.model.heads import phase_onehot
from taxpolicy.predictor import CloudPredictor
from taxpolicy.synthetic import synthetic_samples
from taxpolicy.train import evaluate, train


def _is_rigid(t):
    return (
        t.shape == (4, 4)
        and np.allclose(t[:3, :3] @ t[:3, :3].T, np.eye(3), atol=1e-6)
        and np.isclose(np.linalg.det(t[:3, :3]), 1.0)
    )


def test_overfits_four_samples(tmp_path):
    """4 synthetic samples (2 demos x 2 phases), no augmentation, 500 steps: the next-TCP error falls
    at least 20x from the untrained model's and ends under 5 mm / 2 deg.

    Measured spread on this machine class, for the DCP encoder (training seeds 0-4 with one torch
    thread, seed 1 with two) and the channels-last EdgeConv one (seeds 0-3, one thread): the
    untrained model is 180-213 mm / 79-159 deg off, the trained one 1.27-2.51 mm / 0.39-0.87 deg, a
    72x or larger fall. The bounds leave a 2.0x (translation) and 2.3x (rotation) margin over the
    worst run and a 3.6x margin on the fall; torch picks its vector kernels per CPU, so the last
    digits differ between machines."""
    cfg = tiny_config(n_points=64, steps=500, lr=2e-3)
    samples = synthetic_samples(2, seed=0)
    arrays = result_arrays(cfg, samples)
    cfg.model.n_phases = 2
    torch.manual_seed(cfg.train.seed)
    start = evaluate(build_model(cfg.model), arrays)
    result = train(cfg, samples, None, tmp_path, progress=False)
    err = evaluate(result.model, arrays)
    assert err["trans_mm"] < start["trans_mm"] / 20 and err["rot_deg"] < start["rot_deg"] / 20, (start, err)
    assert err["trans_mm"] < 5.0 and err["rot_deg"] < 2.0, err


def result_arrays(cfg, samples):
    from taxpolicy.data import preprocess_samples

    return preprocess_samples(samples, cfg.data)


def test_phase_count_is_not_capped():
    cfg = tiny_config()
    cfg.model.n_phases = 7
    model = TaxPoseModel(cfg.model).eval()
    x = torch.rand(2, 64, 3)
    out = model(x, x + 0.5, phase_onehot(torch.tensor([6, 0]), 7))
    assert out["T_world"].shape == (2, 4, 4) and model.proj_onehot.in_features == 7
    with pytest.raises(ValueError):
        phase_onehot(torch.tensor([7]), 7)


def test_rgb_late_fusion_uses_colour():
    cfg = tiny_config()
    cfg.model.use_rgb = True
    torch.manual_seed(0)
    model = TaxPoseModel(cfg.model).eval()
    x, y = torch.rand(1, 64, 3), torch.rand(1, 64, 3) + 0.3
    ph = phase_onehot(torch.tensor([0]), 2)
    a = model(x, y, ph, torch.zeros(1, 64, 3), torch.zeros(1, 64, 3))["flow_action"]
    b = model(x, y, ph, torch.ones(1, 64, 3), torch.zeros(1, 64, 3))["flow_action"]
    assert not torch.allclose(a, b)
    with pytest.raises(ValueError):
        model(x, y, ph)


@pytest.mark.parametrize("layout", ["dcp", "edgeconv"])
def test_rgb_early_fusion_encoder_tells_colours_apart(layout):
    """With rgb_edges the DGCNN itself sees colour: the same shape with its colours swapped between
    two halves gives different per-point features; without it the encoder takes xyz only."""
    cfg = tiny_config()
    cfg.model.use_rgb, cfg.model.rgb_edges, cfg.model.dgcnn_layout = True, True, layout
    torch.manual_seed(0)
    model = TaxPoseModel(cfg.model).eval()
    x = torch.rand(1, 64, 3)
    idx = knn_graph(x, cfg.model.k)
    red_blue = torch.zeros(1, 64, 3)
    red_blue[:, :32, 0], red_blue[:, 32:, 2] = 1.0, 1.0
    blue_red = red_blue[..., [2, 1, 0]]
    a = model.encoder_action(x, idx, red_blue)
    b = model.encoder_action(x, idx, blue_red)
    assert model.encoder_action.in_channels == 6 and not torch.allclose(a, b)
    cfg.model.rgb_edges = False
    assert TaxPoseModel(cfg.model).encoder_action.in_channels == 3


def test_rgb_early_fusion_checkpoint_round_trip(tmp_path):
    cfg = tiny_config(steps=2)
    cfg.model.use_rgb, cfg.model.rgb_edges, cfg.model.dgcnn_layout = True, True, "edgeconv"
    samples = synthetic_samples(1, seed=6)
    result = train(cfg, samples, samples, tmp_path, progress=False)
    model = load_checkpoint(tmp_path)
    assert model.config.model.rgb_edges and model.encoder_anchor.in_channels == 6
    s = samples[0]
    args = (s["action_points"], s["anchor_points"], 0, s["action_rgb"], s["anchor_rgb"])
    loaded, trained = CloudPredictor(model), CloudPredictor(result.model)
    np.testing.assert_allclose(loaded.predict(*args), trained.predict(*args), atol=1e-9)
    grey = np.full_like(s["anchor_rgb"], 128)
    assert not np.allclose(loaded.predict(*args[:4], grey), loaded.predict(*args), atol=1e-9)


def test_checkpoint_and_predict_on_raw_clouds(tmp_path):
    cfg = tiny_config(steps=2)
    samples = synthetic_samples(1, seed=4)
    result = train(cfg, samples, samples, tmp_path, progress=False)
    model = load_checkpoint(tmp_path / "checkpoint.pt")
    assert isinstance(model, TaxPoseModel) and model.config.to_dict() == result.config.to_dict()
    s = samples[1]
    loaded = CloudPredictor(model)
    t_hat = loaded.predict(s["action_points"], s["anchor_points"], 1)  # raw clouds, 300/600 points
    assert t_hat.dtype == np.float64 and _is_rigid(t_hat)
    t_same = CloudPredictor(result.model).predict(s["action_points"], s["anchor_points"], 1)
    np.testing.assert_allclose(t_hat, t_same, atol=1e-9)
    with pytest.raises(ValueError):
        loaded.predict(s["action_points"], s["anchor_points"], 2)  # a 2-phase model
    assert (tmp_path / "config.json").exists() and (tmp_path / "metrics.csv").read_text().count("\n") >= 2


def test_baseline_trains_and_predicts_a_pose(tmp_path):
    cfg = tiny_config(steps=3)
    cfg = dataclasses.replace(cfg, model=dataclasses.replace(cfg.model, arch="baseline"))
    samples = synthetic_samples(1, seed=5)
    train(cfg, samples, samples, tmp_path, progress=False)
    model = load_checkpoint(tmp_path)
    assert isinstance(model, GripperBaseline)
    s = samples[0]
    assert _is_rigid(CloudPredictor(model).predict_tcp(s["action_points"], s["anchor_points"], 0))


def test_paper_model_builds_with_authors_sizes():
    from taxpolicy.config import get_config

    cfg = get_config("paper").model
    model = build_model(cfg)
    n = sum(p.numel() for p in model.parameters())
    assert 10e6 < n < 13e6  # taxpose-facts.md 1.10: about 11.7 M without RGB
    assert model.encoder_action.k == 20 and model.encoder_action.edge_mode == "cat"

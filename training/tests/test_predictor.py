import dataclasses

import numpy as np
import pytest
import torch
from _taxpose_tiny import tiny_config

from taxpolicy.data import KeyframeDataset, preprocess_samples
from taxpolicy.model import GripperBaseline, TaxPoseModel
from taxpolicy.model.dgcnn import knn_graph
from taxpolicy.policy import ModelPredictor
from taxpolicy.predictor import CloudPredictor, knn_graph_of
from taxpolicy.synthetic import synthetic_samples
from taxpolicy.train import forward_batch


def _models():
    cfg = tiny_config()
    torch.manual_seed(0)
    taxpose = TaxPoseModel(dataclasses.replace(cfg.model, use_rgb=True)).eval()
    baseline = GripperBaseline(dataclasses.replace(cfg.model, arch="baseline")).eval()
    # the zero-initialised last layer would predict the same rotation for every scene
    torch.nn.init.normal_(baseline.mlp[-1].weight, std=0.1)
    return cfg, taxpose, baseline


def _raw(s):
    return (s["action_points"], s["anchor_points"], int(s["phase_index"]), s["action_rgb"], s["anchor_rgb"])


def test_raw_clouds_are_prepared_as_for_training():
    """A raw sample (300/600 points, uint8 RGB) gives what the model computes on the training
    pipeline's arrays of the same sample (down-sampled with the data seed 0, RGB in [0, 1])."""
    cfg, taxpose, _ = _models()
    s = synthetic_samples(1, seed=3)[1]
    assert cfg.data.n_points == taxpose.cfg.n_points and cfg.data.seed == 0
    batch = KeyframeDataset(preprocess_samples([s], cfg.data), "none").batch([0])
    with torch.no_grad():
        want = forward_batch(taxpose, batch, torch.device("cpu"))["T_world"][0].numpy()
    np.testing.assert_allclose(CloudPredictor(taxpose).predict(*_raw(s)), want, rtol=0, atol=1e-9)
    grey = np.full_like(s["anchor_rgb"], 128)
    assert not np.allclose(CloudPredictor(taxpose).predict(*_raw(s)[:4], grey), want, atol=1e-6)


def _model_frame(inputs, name):
    """The coordinates the model builds its own graph on: TAX-Pose centres each cloud after moving the
    anchor's centroid to the origin, the baseline centres its scene; both scale by coord_scale."""
    if name == "scene_points":
        return 10.0 * (inputs[name] - inputs[name].mean(dim=1, keepdim=True))
    x = 10.0 * (inputs[name] - inputs["anchor_points"].mean(dim=1, keepdim=True))
    return x - x.mean(dim=1, keepdim=True)


def test_the_graphs_passed_in_are_the_models_own_neighbour_sets():
    """The predictor's kNN graphs (``pytax.knn`` on the prepared world-frame clouds) hold, point by
    point, the neighbours the model's ``knn_graph`` finds in its own frame, each row starting with the
    point itself; so the pose is the one the model computes without them, bit for bit. (Exact
    distances against torch's cdist: at a near-tie the two may pick different points, which changed
    the attempts of 2 of 500 put_knife episodes and no outcome.)"""
    cfg, taxpose, baseline = _models()
    assert taxpose.cfg.coord_scale == baseline.cfg.coord_scale == 10.0
    for seed in range(3):
        s = synthetic_samples(1, seed=10 + seed)[0]
        for model in (taxpose, baseline):
            p = CloudPredictor(model, trace=False)
            inputs = p.model_inputs(*_raw(s))
            names = [n for n in inputs if n.endswith("_points")]
            assert len(names) == (1 if model is baseline else 2)
            for name in names:
                graph = inputs[name.replace("points", "graph")]
                own = knn_graph(_model_frame(inputs, name), cfg.model.k)
                assert graph.shape == own.shape and graph.dtype == torch.int64
                assert torch.equal(graph[..., 0], torch.arange(graph.shape[1])[None])
                assert torch.equal(graph.sort(dim=-1).values, own.sort(dim=-1).values)
            without = {n: t for n, t in inputs.items() if not n.endswith("_graph")}
            with torch.inference_mode():
                assert torch.equal(p.world_pose(inputs), model(**without)["T_world"])
    three = torch.tensor([[0, 1, 2], [1, 0, 2], [2, 0, 1]])  # k is capped at the cloud's size
    assert torch.equal(knn_graph_of(np.zeros((3, 3), np.float32), 8), three)


def test_both_architectures_give_both_forms():
    """T_hat and the next TCP pose are one prediction: T_next = T_hat @ T_tcp for either model."""
    _, taxpose, baseline = _models()
    s = synthetic_samples(1, seed=4)[0]
    tcp = s["T_action"]
    for model in (taxpose, baseline):
        p = CloudPredictor(model)
        t_hat, t_next = p.predict(*_raw(s), tcp_pose=tcp), p.predict_tcp(*_raw(s), tcp_pose=tcp)
        assert t_hat.dtype == t_next.dtype == np.float64
        np.testing.assert_allclose(t_hat @ tcp, t_next, rtol=0, atol=1e-9)
        assert not np.allclose(t_hat, np.eye(4), atol=1e-3)
    with pytest.raises(ValueError, match="tcp_pose"):
        CloudPredictor(baseline).predict(*_raw(s))
    with pytest.raises(ValueError, match="tcp_pose"):
        CloudPredictor(taxpose).predict_tcp(*_raw(s))
    with pytest.raises(ValueError, match="phase index"):
        CloudPredictor(taxpose).predict(s["action_points"], s["anchor_points"], 2)  # a 2-phase model


def test_prediction_runs_in_eval_mode_and_restores_the_mode():
    _, taxpose, _ = _models()
    s = synthetic_samples(1, seed=5)[0]
    want = CloudPredictor(taxpose).predict(*_raw(s))
    taxpose.train()
    assert np.array_equal(CloudPredictor(taxpose).predict(*_raw(s)), want) and taxpose.training


def test_policy_model_predictor_returns_t_hat_for_both_architectures():
    _, taxpose, baseline = _models()
    s = synthetic_samples(1, seed=6)[1]
    clouds = {k: s[k] for k in ("action_points", "anchor_points", "action_rgb", "anchor_rgb")}
    obs = {"gripper_pose": s["T_action"]}
    for model in (taxpose, baseline):
        got = ModelPredictor(model)(clouds, 1, obs)
        assert np.array_equal(got, CloudPredictor(model).predict(*_raw(s), tcp_pose=s["T_action"]))
    assert ModelPredictor(taxpose).use_rgb and not ModelPredictor(baseline).use_rgb


def test_the_trace_gives_the_eager_pose_bit_for_bit_and_follows_the_weights():
    """Traced and eager forward passes agree exactly, call after call (TorchScript's profiling
    executor re-optimises a graph after its first runs), for both architectures and for TAX-Pose
    without RGB; an in-place weight change reaches the trace."""
    cfg, taxpose, baseline = _models()
    plain = TaxPoseModel(cfg.model).eval()
    samples = synthetic_samples(2, seed=7)
    tcp = samples[0]["T_action"]
    for model in (taxpose, baseline, plain):
        traced, eager = CloudPredictor(model), CloudPredictor(model, trace=False)
        for s in samples * 3:
            args = _raw(s) if model is not plain else _raw(s)[:3]
            assert np.array_equal(traced.predict(*args, tcp_pose=tcp), eager.predict(*args, tcp_pose=tcp))
        assert len(traced._traced) == 1 and not eager._traced
    traced = CloudPredictor(taxpose)
    before = traced.predict(*_raw(samples[0]))
    with torch.no_grad():
        taxpose.head_action.weight.out.weight.add_(0.5)
    after = traced.predict(*_raw(samples[0]))
    assert not np.array_equal(before, after)
    assert np.array_equal(after, CloudPredictor(taxpose, trace=False).predict(*_raw(samples[0])))


def test_a_torch_that_cannot_trace_predicts_eagerly_with_a_warning(monkeypatch):
    _, taxpose, _ = _models()
    s = synthetic_samples(1, seed=8)[0]
    want = CloudPredictor(taxpose, trace=False).predict(*_raw(s))

    def no_trace(*_args, **_kwargs):
        raise RuntimeError("TorchScript is not available")

    monkeypatch.setattr(torch.jit, "trace", no_trace)
    p = CloudPredictor(taxpose)
    with pytest.warns(UserWarning, match="without a trace.*TorchScript is not available"):
        got = p.predict(*_raw(s))
    assert np.array_equal(got, want) and not p.trace
    assert np.array_equal(p.predict(*_raw(s)), want)  # no second try, no second warning

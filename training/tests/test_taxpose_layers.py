"""The fast layers against the authors' formulations, old checkpoints and determinism of the cpu kernels."""

import dataclasses

import pytest
import torch
import torch.nn.functional as F
from _taxpose_tiny import tiny_config

from taxpolicy.config import Config, ModelConfig, get_config
from taxpolicy.model.dgcnn import DGCNN, edge_features, knn_graph, max_over_neighbours
from taxpolicy.model.heads import MLPHead
from taxpolicy.model.transformer import MultiHeadAttention
from taxpolicy.synthetic import synthetic_samples
from taxpolicy.train import train


def _dcp_reference(model: DGCNN, points: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """DCP's DGCNN in training mode: 1x1 Conv2d + BatchNorm2d + ReLU on the (B, 2C, N, k) edge tensor."""
    x = edge_features(points, idx, model.edge_mode)
    pooled = []
    for linear, norm, _ in model.layers:
        x = F.conv2d(x, linear.weight[:, :, None, None])
        x = F.relu(F.batch_norm(x, None, None, norm.weight, norm.bias, training=True, eps=norm.eps))
        pooled.append(x.max(dim=-1).values)
    linear, norm, _ = model.project
    out = F.conv1d(torch.cat(pooled, dim=1), linear.weight[:, :, None])
    return F.relu(
        F.batch_norm(out, None, None, norm.weight, norm.bias, training=True, eps=norm.eps)
    ).transpose(1, 2)


def _random_affine(model: torch.nn.Module) -> None:
    """BN weights of both signs, so a layer that silently assumed gamma > 0 would fail."""
    with torch.no_grad():
        for m in model.modules():
            if isinstance(m, torch.nn.BatchNorm1d):
                m.weight.uniform_(-1.5, 1.5)
                m.bias.uniform_(-0.5, 0.5)


@pytest.mark.parametrize("edge_mode", ["rel", "cat"])
def test_dcp_layout_matches_the_authors_conv2d_encoder(edge_mode):
    torch.manual_seed(0)
    model = DGCNN((16, 16, 32, 64), 64, 8, edge_mode).double().train()
    _random_affine(model)
    points = torch.randn(3, 50, 3, dtype=torch.float64) * 2
    idx = knn_graph(points, 8)
    out = model(points, idx)
    ref = _dcp_reference(model, points, idx)
    torch.testing.assert_close(out, ref, rtol=0, atol=1e-10)
    g = torch.randn_like(out)
    grads = torch.autograd.grad(out, list(model.parameters()), g)
    ref_grads = torch.autograd.grad(ref, list(model.parameters()), g)
    for a, b in zip(grads, ref_grads, strict=True):
        torch.testing.assert_close(a, b, rtol=1e-8, atol=1e-10)


def test_conv_shaped_checkpoints_load_into_linear_layers():
    """Checkpoints from when these layers were Conv2d (DGCNN) / Conv1d (heads) still load."""
    torch.manual_seed(0)
    for make, trailing in (
        (lambda: DGCNN((8, 8, 16, 16), 32, 4, "rel"), 2),
        (lambda: MLPHead((32, 16), 3), 1),
    ):
        module = make()
        old = {
            k: v.reshape(*v.shape, *[1] * trailing) if k.endswith("weight") and v.dim() == 2 else v
            for k, v in module.state_dict().items()
        }
        assert any(v.dim() == 2 + trailing for v in old.values())
        fresh = make()
        fresh.load_state_dict(old)
        assert all(torch.equal(fresh.state_dict()[k], v) for k, v in module.state_dict().items())


def test_max_over_neighbours_gradient_splits_ties_like_amax():
    h = torch.randn(5, 6, 4, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(max_over_neighbours, (h,))
    tied = torch.tensor([[[1.0, 0.0], [1.0, 2.0], [0.5, 2.0]]], dtype=torch.float64, requires_grad=True)
    ours = torch.autograd.grad(max_over_neighbours(tied).sum(), tied)[0]
    theirs = torch.autograd.grad(tied.amax(dim=1).sum(), tied)[0]
    torch.testing.assert_close(ours, theirs)
    assert ours[0, 0, 0] == 0.5 and ours[0, 1, 1] == 0.5


def test_edgeconv_layout_equals_edgewise_bn_relu_when_gamma_is_positive():
    """For gamma > 0, ReLU(BN(max_j e_ij)) = max_j ReLU(BN(e_ij)) with the same statistics: check the
    first layer against the edge-wise form with the BN statistics of the pooled values."""
    torch.manual_seed(1)
    model = DGCNN((8, 8, 16, 16), 32, 6, "rel", layout="edgeconv").double().eval()
    with torch.no_grad():
        for m in model.modules():
            if isinstance(m, torch.nn.BatchNorm1d):
                m.running_mean.uniform_(-1, 1)
                m.running_var.uniform_(0.5, 2)
                m.weight.uniform_(0.1, 2)
    points = torch.randn(2, 30, 3, dtype=torch.float64)
    idx = knn_graph(points, 6)
    linear, norm, _ = model.layers[0]
    edges = edge_features(points, idx, "rel").permute(0, 2, 3, 1)  # (B, N, k, 6)
    ref = F.relu(norm(linear(edges).reshape(-1, 8)).reshape(2, 30, 6, 8)).amax(dim=2)
    first = {}
    model.layers[0][2].register_forward_hook(lambda _m, _i, out: first.setdefault("y", out.clone()))
    model(points, idx)
    torch.testing.assert_close(first["y"].reshape(2, 30, 8), ref)


def test_fused_attention_matches_explicit_softmax():
    torch.manual_seed(0)
    explicit, fused = MultiHeadAttention(32, 4), MultiHeadAttention(32, 4, fused=True)
    fused.load_state_dict(explicit.state_dict())
    q, m = torch.randn(2, 20, 32), torch.randn(2, 15, 32)
    out, probs = explicit(q, m)
    out_f, probs_f = fused(q, m)
    assert probs.shape == (2, 4, 20, 15) and probs_f is None
    torch.testing.assert_close(out_f, out, rtol=1e-5, atol=1e-6)


def test_presets_and_checkpoints_written_before_the_kernel_fields():
    paper, cpu = get_config("paper").model, get_config("cpu").model
    assert (paper.dgcnn_layout, paper.layer_norm, paper.fused_attention) == ("dcp", "dcp", False)
    assert (cpu.dgcnn_layout, cpu.layer_norm, cpu.fused_attention) == ("edgeconv", "native", True)
    assert cpu.rgb_edges and not paper.rgb_edges  # early fusion is part of the cpu recipe
    # An old checkpoint's config has none of these keys: it must rebuild the model it was trained with.
    old = dataclasses.asdict(ModelConfig())
    for key in ("dgcnn_layout", "layer_norm", "fused_attention", "rgb_edges"):
        old.pop(key)
    m = Config.from_dict({"model": old}).model
    assert (m.dgcnn_layout, m.layer_norm, m.fused_attention, m.rgb_edges) == ("dcp", "dcp", False, False)
    with pytest.raises(ValueError):
        Config.from_dict({"model": {"dgcnn_layout": "dynamic"}})


def test_cpu_kernels_train_bit_for_bit_deterministically(tmp_path):
    cpu = get_config("cpu").model
    cfg = tiny_config(steps=3, augmentation="yaw", log_every=1)
    cfg.model = dataclasses.replace(
        cfg.model,
        dgcnn_layout=cpu.dgcnn_layout,
        layer_norm=cpu.layer_norm,
        fused_attention=cpu.fused_attention,
        use_rgb=True,
        rgb_edges=True,
    )
    samples = synthetic_samples(2, seed=1)
    a = train(cfg, samples, None, tmp_path / "a", progress=False)
    b = train(cfg, samples, None, tmp_path / "b", progress=False)
    assert [h["loss"] for h in a.history] == [h["loss"] for h in b.history]
    sa, sb = a.model.state_dict(), b.model.state_dict()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)

"""Static-graph DGCNN encoder (DCP's ``DGCNN`` as used by TAX-Pose).

The kNN graph (k counts the point itself) is built once on the input xyz and reused by every layer.
Four shared Linear+BN+ReLU layers (DCP's 1x1 Conv2d, same weights) run stacked on the edge tensor;
after each one a max over the k neighbours gives a per-point feature, the four are concatenated and
projected to ``emb_dims``.

The edges are kept channels-last and flattened to (B N k, C) so that every layer is one matmul and one
BatchNorm over the same statistics as DCP's BatchNorm2d. The first layer is linear in the edge feature,
so it is computed per point and then gathered onto the edges (``_edge_projections``). Same weights and
function as DCP's layers up to float rounding; old checkpoints' (out, in, 1, 1) weights load as they are.
"""

from __future__ import annotations

import torch
from torch import nn

from taxpolicy.config import DGCNN_LAYOUTS


def knn_graph(points: torch.Tensor, k: int) -> torch.Tensor:
    """(B, N, 3) -> (B, N, k) int64 neighbour indices, each row starting with the point itself."""
    k = min(k, points.shape[1])
    d = torch.cdist(points, points)
    return d.topk(k, dim=-1, largest=False, sorted=True).indices


def _flat_index(idx: torch.Tensor, n: int) -> torch.Tensor:
    b = idx.shape[0]
    return (idx + torch.arange(b, device=idx.device).view(b, 1, 1) * n).reshape(-1)


def edge_features(x: torch.Tensor, idx: torch.Tensor, mode: str = "cat") -> torch.Tensor:
    """x (B, N, C), idx (B, N, k) -> (B, 2C, N, k) edge tensor: [x_j, x_i] ("cat") or
    [x_j - x_i, x_i] ("rel"), DCP's layout (the encoder itself never builds it)."""
    b, n, c = x.shape
    k = idx.shape[-1]
    xj = x.reshape(b * n, c)[_flat_index(idx, n)].view(b, n, k, c)
    xi = x.unsqueeze(2).expand(b, n, k, c)
    first = xj - xi if mode == "rel" else xj
    return torch.cat([first, xi], dim=-1).permute(0, 3, 1, 2).contiguous()


class _MaxOverNeighbours(torch.autograd.Function):
    """(P, k, C) -> (P, C) max over the k neighbours. ``Tensor.max(dim)`` also computes the argmax, which
    on CPU costs ~15x the max itself; the backward here rebuilds the arg-max mask from the saved input
    and splits the gradient evenly between exact ties (as ``amax`` does), all with float kernels."""

    @staticmethod
    def forward(ctx: torch.autograd.function.FunctionCtx, h: torch.Tensor) -> torch.Tensor:
        values = h.amax(dim=1)
        ctx.save_for_backward(h, values)
        return values

    @staticmethod
    def backward(ctx: torch.autograd.function.FunctionCtx, grad: torch.Tensor) -> torch.Tensor:
        h, values = ctx.saved_tensors  # type: ignore[attr-defined]
        # h <= max everywhere, so sign(h - max) + 1 is 1 at the maximum and 0 below it.
        mask = (h - values.unsqueeze(1)).sign_().add_(1.0)
        return mask.mul_((grad / mask.sum(dim=1)).unsqueeze(1))


def max_over_neighbours(h: torch.Tensor) -> torch.Tensor:
    return _MaxOverNeighbours.apply(h)


def squeeze_pointwise_conv_weights(
    module: nn.Module, state_dict: dict[str, torch.Tensor], prefix: str, *_args: object
) -> None:
    """Load-state-dict pre-hook: checkpoints written when these layers were 1x1 Conv1d/Conv2d hold
    (out, in, 1[, 1]) weights; the same numbers as the (out, in) Linear weights."""
    for name, param in module.state_dict().items():
        w = state_dict.get(prefix + name)
        if (
            w is not None
            and w.dim() > param.dim()
            and w.shape[: param.dim()] == param.shape
            and all(s == 1 for s in w.shape[param.dim() :])
        ):
            state_dict[prefix + name] = w.reshape(param.shape)


def _edge_projections(
    x: torch.Tensor, weight: torch.Tensor, edge_mode: str
) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-point halves of a Linear on edge features: x (P, C), weight (W, 2C) ->
    (neighbour term W_1 x_j, centre term) with W [f_j - f_i; f_i] = W_1 f_j + (W_2 - W_1) f_i ("rel")
    and W [f_j; f_i] = W_1 f_j + W_2 f_i ("cat")."""
    c = x.shape[1]
    w_j, w_i = weight[:, :c], weight[:, c:]
    if edge_mode == "rel":
        w_i = w_i - w_j
    p_j, p_i = (x @ torch.cat([w_j, w_i]).t()).split(weight.shape[0], dim=1)
    return p_j, p_i


class DGCNN(nn.Module):
    """Per-point embedding (B, N, 3) [+ (B, N, F) per-point features, e.g. RGB] -> (B, N, emb_dims).

    With ``extra_channels`` F > 0 the edges are built from f = [xyz, features] (the graph stays on xyz).

    ``layout="dcp"`` (the authors'): the layers are stacked on the edge tensor and each one is max-pooled
    for the output. ``layout="edgeconv"``: each layer is an EdgeConv on the previous layer's pooled
    per-point features (Wang et al.'s DGCNN, static graph) whose edge function is the Linear alone,
    y_i = ReLU(BN(max_j W [f_j - f_i; f_i])), so BN + ReLU run once per point after the max instead of
    once per edge (for BN's gamma > 0 and equal statistics it is the same as BN + ReLU before the max).
    Nothing of size (B N k, C) but the gathered neighbour terms is built, which makes it several times
    cheaper; the weights have the same names, the layers after the first take 2x the channels.
    """

    def __init__(
        self,
        widths: tuple[int, ...] = (64, 64, 128, 256),
        emb_dims: int = 512,
        k: int = 20,
        edge_mode: str = "cat",
        extra_channels: int = 0,
        layout: str = "dcp",
    ) -> None:
        super().__init__()
        if layout not in DGCNN_LAYOUTS:
            raise ValueError(f"DGCNN layout must be one of {DGCNN_LAYOUTS}, got {layout!r}")
        self.k, self.edge_mode, self.layout = k, edge_mode, layout
        self.in_channels = 3 + extra_channels
        layers, c_in = [], 2 * self.in_channels
        for w in widths:
            layers.append(
                nn.Sequential(nn.Linear(c_in, w, bias=False), nn.BatchNorm1d(w), nn.ReLU(inplace=True))
            )
            c_in = w if layout == "dcp" else 2 * w
        self.layers = nn.ModuleList(layers)
        self.project = nn.Sequential(
            nn.Linear(sum(widths), emb_dims, bias=False), nn.BatchNorm1d(emb_dims), nn.ReLU()
        )
        self.register_load_state_dict_pre_hook(squeeze_pointwise_conv_weights)

    def forward(
        self, points: torch.Tensor, idx: torch.Tensor | None = None, features: torch.Tensor | None = None
    ) -> torch.Tensor:
        if idx is None:
            idx = knn_graph(points, self.k)
        f = points if features is None else torch.cat([points, features.to(points.dtype)], dim=-1)
        b, n, c = f.shape
        if c != self.in_channels:
            raise ValueError(f"DGCNN expects {self.in_channels} input channels, got {c}")
        p, k = b * n, idx.shape[-1]
        flat = _flat_index(idx, n)
        x, pooled = f.reshape(p, c), []
        if self.layout == "edgeconv":
            for linear, norm, relu in self.layers:
                p_j, p_i = _edge_projections(x, linear.weight, self.edge_mode)
                x = relu(norm(max_over_neighbours(p_j.index_select(0, flat).view(p, k, -1)) + p_i))
                pooled.append(x)
        else:
            linear, norm, relu = self.layers[0]
            p_j, p_i = _edge_projections(x, linear.weight, self.edge_mode)
            h = relu(norm((p_j.index_select(0, flat).view(p, k, -1) + p_i.unsqueeze(1)).view(p * k, -1)))
            pooled.append(max_over_neighbours(h.view(p, k, -1)))
            for layer in self.layers[1:]:
                h = layer(h)
                pooled.append(max_over_neighbours(h.view(p, k, -1)))
        return self.project(torch.cat(pooled, dim=1)).view(b, n, -1)

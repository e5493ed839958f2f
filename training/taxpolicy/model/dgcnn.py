"""Static-graph DGCNN encoder (DCP's ``DGCNN`` as used by TAX-Pose).

The kNN graph (k counts the point itself) is built once on the input xyz and reused by every layer.
Four 1x1 Conv2d+BN+ReLU layers run stacked on the edge tensor; after each one a max over the k
neighbours gives a per-point feature, the four are concatenated and projected to ``emb_dims``.
"""

from __future__ import annotations

import torch
from torch import nn


def knn_graph(points: torch.Tensor, k: int) -> torch.Tensor:
    """(B, N, 3) -> (B, N, k) int64 neighbour indices, each row starting with the point itself."""
    k = min(k, points.shape[1])
    d = torch.cdist(points, points)
    return d.topk(k, dim=-1, largest=False, sorted=True).indices


def edge_features(x: torch.Tensor, idx: torch.Tensor, mode: str = "cat") -> torch.Tensor:
    """x (B, N, C), idx (B, N, k) -> (B, 2C, N, k) edge tensor: [x_j, x_i] ("cat") or
    [x_j - x_i, x_i] ("rel")."""
    b, n, c = x.shape
    k = idx.shape[-1]
    flat = (idx + torch.arange(b, device=x.device).view(b, 1, 1) * n).reshape(-1)
    xj = x.reshape(b * n, c)[flat].view(b, n, k, c)
    xi = x.unsqueeze(2).expand(b, n, k, c)
    first = xj - xi if mode == "rel" else xj
    return torch.cat([first, xi], dim=-1).permute(0, 3, 1, 2).contiguous()


class DGCNN(nn.Module):
    """Per-point embedding (B, N, 3) -> (B, N, emb_dims)."""

    def __init__(
        self,
        widths: tuple[int, ...] = (64, 64, 128, 256),
        emb_dims: int = 512,
        k: int = 20,
        edge_mode: str = "cat",
    ) -> None:
        super().__init__()
        self.k, self.edge_mode = k, edge_mode
        layers, c_in = [], 6
        for w in widths:
            layers.append(nn.Sequential(nn.Conv2d(c_in, w, 1, bias=False), nn.BatchNorm2d(w), nn.ReLU()))
            c_in = w
        self.layers = nn.ModuleList(layers)
        self.project = nn.Sequential(
            nn.Conv1d(sum(widths), emb_dims, 1, bias=False), nn.BatchNorm1d(emb_dims), nn.ReLU()
        )

    def forward(self, points: torch.Tensor, idx: torch.Tensor | None = None) -> torch.Tensor:
        if idx is None:
            idx = knn_graph(points, self.k)
        x = edge_features(points, idx, self.edge_mode)
        pooled = []
        for layer in self.layers:
            x = layer(x)
            pooled.append(x.max(dim=-1).values)
        return self.project(torch.cat(pooled, dim=1)).transpose(1, 2)

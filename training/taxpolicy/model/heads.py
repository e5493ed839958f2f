"""Per-point heads: PointNet MLPs, the residual flow head with soft correspondences, the SVD weight
head, RGB late fusion and the phase conditioning."""

from __future__ import annotations

import torch
from torch import nn

from taxpolicy.model.dgcnn import squeeze_pointwise_conv_weights


class PointNet(nn.Module):
    """Shared per-point MLP: Linear + BN + ReLU per layer (the authors' Conv1d(k=1), same weights), on
    (B, N, C) -> (B, N, widths[-1]); the points are flattened so BN sees the same B*N values."""

    def __init__(self, widths: tuple[int, ...]) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        for c_in, c_out in zip(widths[:-1], widths[1:], strict=True):
            layers += [nn.Linear(c_in, c_out), nn.BatchNorm1d(c_out), nn.ReLU(inplace=True)]
        self.net = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, n, c = x.shape
        return self.net(x.reshape(b * n, c)).view(b, n, -1)


class MLPHead(nn.Module):
    """PointNet(widths) followed by a bias-free per-point Linear to ``out`` channels."""

    def __init__(self, widths: tuple[int, ...], out: int, zero_init: bool = False) -> None:
        super().__init__()
        self.body = PointNet(widths)
        self.out = nn.Linear(widths[-1], out, bias=False)
        if zero_init:
            nn.init.zeros_(self.out.weight)
        self.register_load_state_dict_pre_hook(squeeze_pointwise_conv_weights)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(self.body(x))


class ResidualFlowHead(nn.Module):
    """TAX-Pose's ``ResidualMLPHead`` for one direction.

    Soft correspondence y~_i = sum_j W_ij y_j with W the head-averaged last cross-attention; the flow is
    (y~_i - x_i) + residual_i, and a separate MLP gives the per-point SVD weight logit.
    """

    def __init__(
        self,
        emb_dims: int,
        residual_widths: tuple[int, ...],
        weight_widths: tuple[int, ...],
        residual_on: bool = True,
    ) -> None:
        super().__init__()
        self.residual_on = residual_on
        # Zero-initialised so that training starts from the pure correspondence flow.
        self.residual = MLPHead((emb_dims, *residual_widths), 3, zero_init=True)
        self.weight = MLPHead((emb_dims, *weight_widths), 1)

    def forward(
        self, features: torch.Tensor, attention: torch.Tensor, points: torch.Tensor, other: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """features (B, N, D), attention (B, H, N, M), points (B, N, 3), other (B, M, 3) ->
        (flow (B, N, 3), weight logits (B, N), correspondence flow (B, N, 3))."""
        w = attention.mean(dim=1)
        corr_flow = w @ other - points
        flow = corr_flow + self.residual(features) if self.residual_on else corr_flow
        return flow, self.weight(features).squeeze(-1), corr_flow


def svd_weights(logits: torch.Tensor, temperature: float = 0.1) -> torch.Tensor:
    """softmax over points of sigmoid(logit) / temperature (the RLBench phase configs)."""
    return torch.softmax(torch.sigmoid(logits) / temperature, dim=-1)


class RGBFusion(nn.Module):
    """Late fusion: per-point MLP over [feature, rgb] back to ``emb_dims`` (RGB never enters the graph)."""

    def __init__(self, emb_dims: int, hidden: tuple[int, ...], channels: int = 3) -> None:
        super().__init__()
        self.head = MLPHead((emb_dims + channels, *hidden), emb_dims)

    def forward(self, features: torch.Tensor, rgb: torch.Tensor) -> torch.Tensor:
        return self.head(torch.cat([features, rgb.to(features.dtype)], dim=-1))


def phase_onehot(phase_index: torch.Tensor, n_phases: int) -> torch.Tensor:
    """(B,) int -> (B, n_phases) float one-hot; raises on an index outside [0, n_phases)."""
    phase_index = torch.as_tensor(phase_index, dtype=torch.int64)
    if phase_index.numel() and (int(phase_index.min()) < 0 or int(phase_index.max()) >= n_phases):
        raise ValueError(f"phase index out of range for {n_phases} phases: {phase_index.tolist()}")
    return torch.nn.functional.one_hot(phase_index, n_phases).float()

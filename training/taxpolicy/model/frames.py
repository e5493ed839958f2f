"""The model frame: p_m = s (p - o), with o a per-sample origin and s the coordinate scale."""

from __future__ import annotations

import torch

from taxpolicy.model.svd import make_pose


def world_to_model(t: torch.Tensor, origin: torch.Tensor, scale: float) -> torch.Tensor:
    """World pose (B, 4, 4) -> the same rigid motion in model coordinates (float64)."""
    t, o = t.double(), origin.double().reshape(-1, 3, 1)
    r = t[..., :3, :3]
    return make_pose(r, (scale * (r @ o + t[..., :3, 3:] - o)).squeeze(-1))


def model_to_world(t: torch.Tensor, origin: torch.Tensor, scale: float) -> torch.Tensor:
    """Model-frame pose (B, 4, 4) -> world pose (float64)."""
    t, o = t.double(), origin.double().reshape(-1, 3, 1)
    r = t[..., :3, :3]
    return make_pose(r, (t[..., :3, 3:] / scale - r @ o + o).squeeze(-1))

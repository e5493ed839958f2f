"""TAX-Pose losses (taxpose-facts.md section 2, ``flow_supervision: both``) and pose-error metrics.

For each direction (action with T_hat, anchor with T_hat^-1):
1. point displacement |T_hat x - T_gt x|^2 (weight ``displace_weight``, authors 1),
2. direct correspondence |f - (T_gt x - x)|^2 on the full predicted flow (``corr_weight``, 1),
3. consistency |f - stopgrad(T_hat x - x)|^2 (``consistency_weight``, 0.1).

The action and anchor sides are mixed with *fixed* weights (``action_weight``/``anchor_weight``). The
authors' code renormalises those weights in place on every call, so they drift to ~(0.41, 0.59); we do
not copy that drift on purpose. All terms are computed in the model frame (coordinates x coord_scale)
and reduced as the mean over batch and points of the squared distance (the authors sum; Adam is
invariant to that scale and the mean keeps gradient clipping independent of N and the batch size).
"""

from __future__ import annotations

import math

import torch

from taxpolicy.config import TrainConfig
from taxpolicy.model.frames import world_to_model
from taxpolicy.model.svd import apply_pose, invert_pose


def _sq(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    return ((a - b) ** 2).sum(-1).mean()


def taxpose_loss(
    out: dict[str, torch.Tensor], t_gt_world: torch.Tensor, cfg: TrainConfig, scale: float
) -> dict:
    """Loss terms for a ``TaxPoseModel`` output and the world-frame targets (B, 4, 4)."""
    t_gt = world_to_model(t_gt_world.to(out["T_model"].device), out["origin"], scale)
    t_hat = out["T_model"]
    terms = {}
    for side, pts, flow, t_pred, t_true in (
        ("action", out["action"], out["flow_action"], t_hat, t_gt),
        ("anchor", out["anchor"], out["flow_anchor"], invert_pose(t_hat), invert_pose(t_gt)),
    ):
        target = apply_pose(t_true, pts)
        pred = apply_pose(t_pred, pts)
        terms[f"disp_{side}"] = _sq(pred, target)
        terms[f"corr_{side}"] = _sq(flow, target - pts)
        terms[f"cons_{side}"] = _sq(flow, (pred - pts).detach())
    total = 0.0
    for side, w in (("action", cfg.action_weight), ("anchor", cfg.anchor_weight)):
        total = total + w * (
            cfg.displace_weight * terms[f"disp_{side}"]
            + cfg.corr_weight * terms[f"corr_{side}"]
            + cfg.consistency_weight * terms[f"cons_{side}"]
        )
    terms["loss"] = total
    return terms


def baseline_loss(out: dict[str, torch.Tensor], t_next_world: torch.Tensor, scale: float) -> dict:
    """Translation MSE (model units) + squared Frobenius rotation error for ``GripperBaseline``."""
    t_next = t_next_world.to(out["t_model"].device)
    t_target = (scale * (t_next[:, :3, 3] - out["origin"].squeeze(1).double())).to(out["t_model"].dtype)
    trans = ((out["t_model"] - t_target) ** 2).sum(-1).mean()
    rot = ((out["R"] - t_next[:, :3, :3]) ** 2).sum((-2, -1)).mean()
    return {"trans": trans, "rot": rot, "loss": trans + rot.to(trans.dtype)}


def _best_trace(rel: torch.Tensor, symmetry: torch.Tensor) -> torch.Tensor:
    """max over the allowed theta of trace(Rz(theta)^T rel) = cos(theta) a + sin(theta) b + c."""
    a = rel[:, 0, 0] + rel[:, 1, 1]
    b = rel[:, 1, 0] - rel[:, 0, 1]
    c = rel[:, 2, 2]
    best = a + c
    # Continuous (-1): the maximum over all theta; the error is then the angle between the z axes.
    best = torch.where(symmetry == -1, torch.hypot(a, b) + c, best)
    for n in torch.unique(symmetry[symmetry >= 2]).tolist():
        theta = 2 * math.pi * torch.arange(n, dtype=rel.dtype) / n
        traces = torch.cos(theta) * a[:, None] + torch.sin(theta) * b[:, None] + c[:, None]
        best = torch.where(symmetry == n, traces.max(-1).values, best)
    return best


def pose_errors(
    t_pred: torch.Tensor, t_true: torch.Tensor, symmetry: torch.Tensor | None = None
) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, 4, 4) poses -> rotation error in degrees (geodesic) and translation error in mm.

    With ``symmetry`` (B,) ints (``taxpolicy.data``'s encoding: 1 none, n >= 2 n-fold, -1 continuous)
    the rotation error is folded: the smallest error against any equivalent goal t_true @ Rz(theta)
    about the goal TCP's own z axis. Such a turn leaves the TCP position alone, so the translation
    error is the same either way."""
    t_pred, t_true = t_pred.double(), t_true.double()
    rel = t_true[:, :3, :3].transpose(-2, -1) @ t_pred[:, :3, :3]
    if symmetry is None:
        trace = rel.diagonal(dim1=-2, dim2=-1).sum(-1)
    else:
        trace = _best_trace(rel, torch.as_tensor(symmetry, dtype=torch.int64).reshape(-1))
    cos = ((trace - 1) / 2).clamp(-1.0, 1.0)
    rot = torch.rad2deg(torch.arccos(cos))
    trans = 1000.0 * (t_pred[:, :3, 3] - t_true[:, :3, 3]).norm(dim=-1)
    return rot, trans

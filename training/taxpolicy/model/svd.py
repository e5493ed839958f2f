"""Differentiable weighted SVD (Procrustes) heads, batched, computed in float64.

Column-vector convention: a pose T maps p to R p + t. ``two_way_svd`` is TAX-Pose's ``dualflow2pose``
(taxpose-facts.md 1.8) and matches ``pytax.two_way_procrustes``; ``weighted_procrustes`` matches
``pytax.procrustes``.
"""

from __future__ import annotations

import torch


def _normalize(w: torch.Tensor) -> torch.Tensor:
    return w / w.sum(dim=-1, keepdim=True)


def _wmean(p: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
    return (w.unsqueeze(-1) * p).sum(dim=-2, keepdim=True)


def rotation_from_covariance(h: torch.Tensor) -> torch.Tensor:
    """H = sum w p q^T (B, 3, 3) -> the proper rotation R maximising tr(R H) (Kabsch)."""
    u, _, vh = torch.linalg.svd(h)
    v = vh.transpose(-2, -1)
    d = torch.det(v @ u.transpose(-2, -1)).sign()
    diag = torch.ones(h.shape[:-1], dtype=h.dtype, device=h.device)
    diag = torch.cat([diag[..., :2], (diag[..., 2] * d).unsqueeze(-1)], dim=-1)
    return v @ torch.diag_embed(diag) @ u.transpose(-2, -1)


def make_pose(r: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    """(B, 3, 3), (B, 3) -> (B, 4, 4)."""
    bottom = torch.zeros(*r.shape[:-2], 1, 4, dtype=r.dtype, device=r.device)
    bottom[..., 0, 3] = 1.0
    return torch.cat([torch.cat([r, t.unsqueeze(-1)], dim=-1), bottom], dim=-2)


def weighted_procrustes(
    src: torch.Tensor, dst: torch.Tensor, weights: torch.Tensor | None = None
) -> torch.Tensor:
    """Rigid T (B, 4, 4) minimising sum w_i |T src_i - dst_i|^2 for (B, N, 3) inputs (or unbatched)."""
    unbatched = src.dim() == 2
    if unbatched:
        src, dst = src.unsqueeze(0), dst.unsqueeze(0)
        weights = None if weights is None else weights.unsqueeze(0)
    src, dst = src.double(), dst.double()
    if weights is None:
        weights = torch.ones(src.shape[:-1], dtype=torch.float64, device=src.device)
    w = _normalize(weights.double())
    cs, cd = _wmean(src, w), _wmean(dst, w)
    h = ((src - cs) * w.unsqueeze(-1)).transpose(-2, -1) @ (dst - cd)
    r = rotation_from_covariance(h)
    t = cd.squeeze(-2) - (r @ cs.transpose(-2, -1)).squeeze(-1)
    out = make_pose(r, t)
    return out[0] if unbatched else out


def two_way_svd(
    action: torch.Tensor,
    action_flow: torch.Tensor,
    action_weights: torch.Tensor,
    anchor: torch.Tensor,
    anchor_flow: torch.Tensor,
    anchor_weights: torch.Tensor,
) -> torch.Tensor:
    """TAX-Pose's two-way weighted SVD -> (B, 4, 4) float64 (or (4, 4) for unbatched inputs).

    action x (B, Na, 3) with flow f towards the goal and weights wa; anchor y (B, Nb, 3) with flow g
    towards the action frame and weights wb. Each weight block is normalised to sum to one. The pose
    maps the action cloud onto its predicted goal: x + f ~ T x and y ~ T (y + g).
    """
    unbatched = action.dim() == 2
    if unbatched:
        args = [
            a.unsqueeze(0) for a in (action, action_flow, action_weights, anchor, anchor_flow, anchor_weights)
        ]
        return two_way_svd(*args)[0]
    x, f, y, g = (a.double() for a in (action, action_flow, anchor, anchor_flow))
    wa, wb = _normalize(action_weights.double()), _normalize(anchor_weights.double())
    xm, fm, ym, gm = _wmean(x, wa), _wmean(f, wa), _wmean(y, wb), _wmean(g, wb)
    p1 = torch.cat([x - xm, (y - ym) + (g - gm)], dim=-2)
    p2 = torch.cat([(x - xm) + (f - fm), y - ym], dim=-2)
    w = torch.cat([wa, wb], dim=-1)
    h = (p1 * w.unsqueeze(-1)).transpose(-2, -1) @ p2
    r = rotation_from_covariance(h)
    t_a = (xm + fm).squeeze(-2) - (r @ xm.transpose(-2, -1)).squeeze(-1)
    t_b = ym.squeeze(-2) - (r @ (ym + gm).transpose(-2, -1)).squeeze(-1)
    na, nb = x.shape[-2], y.shape[-2]
    return make_pose(r, (na * t_a + nb * t_b) / (na + nb))


def invert_pose(t: torch.Tensor) -> torch.Tensor:
    r = t[..., :3, :3].transpose(-2, -1)
    return make_pose(r, -(r @ t[..., :3, 3:]).squeeze(-1))


def apply_pose(t: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
    """(B, 4, 4) applied to (B, N, 3) points, in the points' dtype."""
    t = t.to(p.dtype)
    return p @ t[..., :3, :3].transpose(-2, -1) + t[..., :3, 3].unsqueeze(-2)

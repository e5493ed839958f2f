"""Gripper-centric baseline: a DGCNN over the scene cloud (action + anchor) plus the phase one-hot,
regressing the next TCP pose directly (translation + 6D rotation, Zhou et al. 2019)."""

from __future__ import annotations

import torch
from torch import nn

from taxpolicy.config import ModelConfig
from taxpolicy.model.dgcnn import DGCNN, knn_graph
from taxpolicy.model.svd import make_pose


def rotation_from_6d(d6: torch.Tensor) -> torch.Tensor:
    """(B, 6) -> (B, 3, 3): Gram-Schmidt on the two predicted columns."""
    a1, a2 = d6[..., :3], d6[..., 3:]
    b1 = nn.functional.normalize(a1, dim=-1)
    b2 = nn.functional.normalize(a2 - (b1 * a2).sum(-1, keepdim=True) * b1, dim=-1)
    b3 = torch.cross(b1, b2, dim=-1)
    return torch.stack([b1, b2, b3], dim=-1)


class GripperBaseline(nn.Module):
    """forward(scene (B, N, 3), phase one-hot (B, P)) -> predicted next TCP pose in the world frame.
    The scene is the prepared action and anchor clouds concatenated; raw observations go through
    ``taxpolicy.predictor.CloudPredictor``."""

    predicts = "tcp"

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.cfg = cfg
        d = cfg.emb_dims
        self.encoder = DGCNN(cfg.dgcnn_widths, d, cfg.k, cfg.edge_mode, layout=cfg.dgcnn_layout)
        self.proj_onehot = nn.Linear(cfg.n_phases, d)
        layers: list[nn.Module] = []
        c_in = 2 * d
        for h in cfg.baseline_hidden:
            layers += [nn.Linear(c_in, h), nn.ReLU()]
            c_in = h
        last = nn.Linear(c_in, 9)
        nn.init.zeros_(last.weight)
        with torch.no_grad():
            last.bias.copy_(torch.tensor([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]))
        self.mlp = nn.Sequential(*layers, last)

    def forward(
        self, scene_points: torch.Tensor, phase: torch.Tensor, scene_graph: torch.Tensor | None = None
    ) -> dict[str, torch.Tensor]:
        """``scene_graph`` (B, N, k): the scene's kNN graph, built here when not given (as in
        ``TaxPoseModel``)."""
        s = self.cfg.coord_scale
        origin = scene_points.mean(dim=1, keepdim=True)
        x = s * (scene_points - origin)
        graph = knn_graph(x, self.cfg.k) if scene_graph is None else scene_graph
        feat = self.encoder(x, graph).max(dim=1).values
        out = self.mlp(torch.cat([feat, self.proj_onehot(phase.to(feat.dtype))], dim=-1))
        t_model = out[:, :3]
        r = rotation_from_6d(out[:, 3:]).double()
        t_world = origin.squeeze(1).double() + t_model.double() / s
        return {"t_model": t_model, "origin": origin, "R": r, "T_world": make_pose(r, t_world)}

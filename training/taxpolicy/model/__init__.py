"""TAX-Pose model, its parts and the gripper-centric baseline."""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn

from taxpolicy.config import Config, ModelConfig
from taxpolicy.model.baseline import GripperBaseline
from taxpolicy.model.svd import two_way_svd, weighted_procrustes
from taxpolicy.model.taxpose import TaxPoseModel

__all__ = [
    "GripperBaseline",
    "TaxPoseModel",
    "build_model",
    "load_checkpoint",
    "two_way_svd",
    "weighted_procrustes",
]


def build_model(cfg: ModelConfig) -> nn.Module:
    """A fresh ``TaxPoseModel`` or ``GripperBaseline`` for ``cfg.arch``."""
    if cfg.arch == "taxpose":
        return TaxPoseModel(cfg)
    if cfg.arch == "baseline":
        return GripperBaseline(cfg)
    raise ValueError(f"unknown model arch {cfg.arch!r}")


def load_checkpoint(path: str | Path, device: str | torch.device = "cpu") -> nn.Module:
    """Rebuild the model of a ``checkpoint.pt`` written by ``taxpolicy.train`` (or a run directory),
    load its weights and return it in eval mode; the full config is at ``model.config``."""
    path = Path(path)
    if path.is_dir():
        path = path / "checkpoint.pt"
    ckpt = torch.load(path, map_location=device, weights_only=False)
    config = Config.from_dict(ckpt["config"])
    model = build_model(config.model)
    model.load_state_dict(ckpt["model"])
    model.config = config
    return model.to(device).eval()

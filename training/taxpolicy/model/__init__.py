"""TAX-Pose model, its parts and the gripper-centric baseline."""

from __future__ import annotations

from torch import nn

from taxpolicy.config import ModelConfig
from taxpolicy.model.baseline import GripperBaseline
from taxpolicy.model.svd import two_way_svd, weighted_procrustes
from taxpolicy.model.taxpose import TaxPoseModel

__all__ = [
    "GripperBaseline",
    "TaxPoseModel",
    "build_model",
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

"""``checkpoint.pt``, the file a training run leaves in its run directory.

``taxpolicy.train`` writes it (and reads it back to resume); evaluation, diagnosis and the tests load
the trained model from it. It holds the model's ``state_dict``, the optimiser and scheduler states,
the step, the full config (``Config.to_dict``) and the batch generators' states, one per rank.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch
from torch import nn

from taxpolicy.config import Config
from taxpolicy.model import build_model

CHECKPOINT_NAME = "checkpoint.pt"


def checkpoint_file(path: str | Path) -> Path:
    """A checkpoint file, or the run directory that holds ``checkpoint.pt``."""
    path = Path(path)
    return path / CHECKPOINT_NAME if path.is_dir() else path


def save_checkpoint(
    path: str | Path,
    *,
    model: nn.Module,
    optimizer: torch.optim.Optimizer,
    scheduler: Any,
    step: int,
    config: Config,
    generators: list[torch.Tensor],
) -> None:
    """Write the training state to ``path``, atomically: a run killed mid-write keeps its last one."""
    path = Path(path)
    state = {
        "model": model.state_dict(),
        "optimizer": optimizer.state_dict(),
        "scheduler": scheduler.state_dict(),
        "step": step,
        "config": config.to_dict(),
        "generators": generators,
    }
    tmp = path.with_suffix(".tmp")
    torch.save(state, tmp)
    os.replace(tmp, path)


def read_checkpoint(path: str | Path, device: str | torch.device = "cpu") -> dict[str, Any]:
    """The saved dict, tensors on ``device``."""
    return torch.load(checkpoint_file(path), map_location=device, weights_only=False)


def resume_checkpoint(
    path: str | Path,
    model: nn.Module,
    optimizer: torch.optim.Optimizer,
    scheduler: Any,
    device: str | torch.device,
) -> tuple[int, list[torch.Tensor]]:
    """Load a saved training state into ``model``, ``optimizer`` and ``scheduler``; returns the step it
    was saved at and the generator states (one per rank of the run that saved it; may be empty)."""
    ckpt = read_checkpoint(path, device)
    model.load_state_dict(ckpt["model"])
    optimizer.load_state_dict(ckpt["optimizer"])
    scheduler.load_state_dict(ckpt["scheduler"])
    return int(ckpt["step"]), list(ckpt.get("generators") or [])


def load_checkpoint(path: str | Path, device: str | torch.device = "cpu") -> nn.Module:
    """Rebuild the model of a checkpoint (or of a run directory), load its weights and return it in
    eval mode; the full config is at ``model.config``."""
    ckpt = read_checkpoint(path, device)
    config = Config.from_dict(ckpt["config"])
    model = build_model(config.model)
    model.load_state_dict(ckpt["model"])
    model.config = config
    return model.to(device).eval()

"""A trained model behind one call: raw world-frame clouds in, a pose out.

The networks in ``taxpolicy.model`` take prepared tensors only. ``CloudPredictor`` does the preparation
that turns a raw observation into those tensors, the same as the training pipeline's: each cloud is
down-sampled (or padded) to ``cfg.n_points`` with ``clouds.prepare_cloud`` (seed 0), RGB (uint8 or
[0, 1]) is scaled to [0, 1], and the tensors go to the model's device; the model runs in eval mode
without gradients.

Both architectures answer both questions: T_hat, the world-frame transform to apply to the current
TCP pose (T_next = T_hat @ T_tcp), and the next TCP pose itself. TAX-Pose predicts T_hat and the
gripper-centric baseline the next TCP pose, so the other form needs the current TCP pose.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from torch import nn

from taxpolicy.clouds import prepare_cloud
from taxpolicy.model.heads import phase_onehot


class CloudPredictor:
    """Wraps a trained ``TaxPoseModel`` or ``GripperBaseline`` (``model.cfg`` is its ``ModelConfig``)."""

    def __init__(self, model: nn.Module) -> None:
        self.model = model
        self.cfg = model.cfg
        self.n_phases = int(self.cfg.n_phases)
        self.use_rgb = bool(getattr(self.cfg, "use_rgb", False))
        self.is_baseline = self.cfg.arch == "baseline"

    def predict(
        self,
        action_points: Any,
        anchor_points: Any,
        phase_index: int,
        action_rgb: Any = None,
        anchor_rgb: Any = None,
        tcp_pose: Any = None,
        action_labels: Any = None,
        anchor_labels: Any = None,
        next_tcp: bool = False,
    ) -> np.ndarray:
        """T_hat (4, 4) float64, or with ``next_tcp`` the next TCP pose. ``tcp_pose``, the current TCP
        pose, is needed for the form the model does not predict itself (T_hat for the baseline, the
        next TCP pose for TAX-Pose)."""
        convert = self.is_baseline != next_tcp
        tcp = self._tcp(tcp_pose) if convert else None
        labels = (action_labels, anchor_labels)
        out = self._forward(action_points, anchor_points, phase_index, action_rgb, anchor_rgb, labels)
        if tcp is None:
            return out
        return out @ tcp if next_tcp else out @ np.linalg.inv(tcp)

    def predict_tcp(self, *args: Any, **kwargs: Any) -> np.ndarray:
        """The next TCP pose (4, 4) float64: ``predict(..., next_tcp=True)``."""
        return self.predict(*args, next_tcp=True, **kwargs)

    def predict_clouds(
        self, clouds: Mapping[str, Any], phase_index: int, tcp_pose: Any = None, next_tcp: bool = False
    ) -> np.ndarray:
        """``predict`` on a split's dict (``action_points/rgb/labels``, ``anchor_points/rgb/labels``,
        as ``pytax.keyframe_samples`` and ``policy.split_observation`` give it)."""
        return self.predict(
            clouds["action_points"],
            clouds["anchor_points"],
            phase_index,
            clouds.get("action_rgb"),
            clouds.get("anchor_rgb"),
            tcp_pose,
            clouds.get("action_labels"),
            clouds.get("anchor_labels"),
            next_tcp,
        )

    def _tcp(self, tcp_pose: Any) -> np.ndarray:
        if tcp_pose is None:
            arch = "baseline" if self.is_baseline else "TAX-Pose"
            raise ValueError(f"the {arch} model needs the current TCP pose (tcp_pose) for this prediction")
        return np.asarray(tcp_pose, np.float64)

    @torch.no_grad()
    def _forward(
        self,
        action_points: Any,
        anchor_points: Any,
        phase_index: int,
        action_rgb: Any,
        anchor_rgb: Any,
        labels: tuple[Any, Any],
    ) -> np.ndarray:
        """The model's own output, ``T_world`` (4, 4) float64, for one raw sample. The points' labels
        are used (and needed) when the model was trained with ``label_budget``."""
        phase = phase_onehot(torch.tensor([phase_index]), self.n_phases)  # ValueError when out of range
        n = self.cfg.n_points
        if self.cfg.label_budget and any(lab is None for lab in labels):
            raise ValueError("the model was trained with label_budget: pass action_labels and anchor_labels")
        use, shape = self.cfg.label_budget, self.cfg.uses_shape_features  # they need label_budget
        xa, ca = prepare_cloud(action_points, action_rgb, n, labels=labels[0] if use else None, shape=shape)
        xb, cb = prepare_cloud(anchor_points, anchor_rgb, n, labels=labels[1] if use else None, shape=shape)
        model = self.model
        # Toggling train/eval walks every submodule (2.7 ms of a 19 ms prediction): only a model
        # in training mode is switched, and switched back.
        was_training = model.training
        if was_training:
            model.eval()
        try:
            dev = next(model.parameters()).device
            if self.is_baseline:
                scene = torch.from_numpy(np.concatenate([xa, xb]))[None].to(dev)
                out = model(scene, phase.to(dev))
            else:
                out = model(
                    torch.from_numpy(xa)[None].to(dev),
                    torch.from_numpy(xb)[None].to(dev),
                    phase.to(dev),
                    torch.from_numpy(ca)[None].to(dev) if self.use_rgb else None,
                    torch.from_numpy(cb)[None].to(dev) if self.use_rgb else None,
                )
        finally:
            if was_training:
                model.train()
        return out["T_world"][0].cpu().numpy().astype(np.float64)

"""A trained model behind one call: raw world-frame clouds in, a pose out.

The networks in ``taxpolicy.model`` take prepared tensors only. ``CloudPredictor`` does the preparation
that turns a raw observation into those tensors, the same as the training pipeline's: each cloud is
down-sampled (or padded) to ``cfg.n_points`` with ``clouds.prepare_cloud`` (seed 0), RGB (uint8 or
[0, 1]) is scaled to [0, 1], each cloud's kNN graph is built in Rust (``knn_graph_of``) rather than
by the model's cdist and topk, and the tensors go to the model's device; the model runs in eval mode
in inference mode.

With ``trace`` (the default) the forward pass runs as a TorchScript trace of the model, recorded at the
first prediction for each set of input names and shapes: the same operators in the same order, so the
same pose bit for bit (tested), without Python's per-operator cost. The ``cpu`` model with RGB on one
thread went from 13.2-14.1 to 11.3-12.0 ms per forward pass (``training/benchmarks/inference_profile.py``,
a quiet machine), and to 9.2-10.5 ms for the graphs and the forward pass together once the graphs came
from Rust and the command kept its freed memory (``taxpolicy.runtime``). The trace shares the model's
parameters and buffers, so weights changed in place (an optimizer step, ``load_state_dict``) are seen;
a model whose structure changes needs a new predictor.

Both architectures answer both questions: T_hat, the world-frame transform to apply to the current
TCP pose (T_next = T_hat @ T_tcp), and the next TCP pose itself. TAX-Pose predicts T_hat and the
gripper-centric baseline the next TCP pose, so the other form needs the current TCP pose.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from torch import nn

import pytax
from taxpolicy.clouds import prepare_cloud
from taxpolicy.model.heads import phase_onehot


class _WorldPose(nn.Module):
    """The model's ``T_world`` alone: tensors in (the model's arguments ``names``, in order), one tensor
    out, the form ``torch.jit.trace`` records."""

    def __init__(self, model: nn.Module, names: tuple[str, ...]) -> None:
        super().__init__()
        self.model, self.names = model, names

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        return self.model(**dict(zip(self.names, inputs, strict=True)))["T_world"]


def knn_graph_of(points: np.ndarray, k: int) -> torch.Tensor:
    """(N, 3) float32 -> (N, k) int64: the DGCNN graph of a prepared cloud (``pytax.knn``, itself
    first), the neighbours the model's own ``knn_graph`` finds, outside the traced forward pass. On
    the ``cpu`` model's 256 points, k = 12, it takes about 0.25 ms where torch's cdist and topk took
    0.55 (one torch thread)."""
    return torch.from_numpy(pytax.knn(points, min(k, len(points))))


class CloudPredictor:
    """Wraps a trained ``TaxPoseModel`` or ``GripperBaseline`` (``model.cfg`` is its ``ModelConfig``)."""

    def __init__(self, model: nn.Module, trace: bool = True) -> None:
        self.model = model
        self.trace = trace
        self._traced: dict[tuple[Any, ...], Any] = {}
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
        inputs = self.model_inputs(action_points, anchor_points, phase_index, action_rgb, anchor_rgb, labels)
        out = self.world_pose(inputs)[0].cpu().numpy().astype(np.float64)  # the model's T_world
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

    def model_inputs(
        self,
        action_points: Any,
        anchor_points: Any,
        phase_index: int,
        action_rgb: Any = None,
        anchor_rgb: Any = None,
        labels: tuple[Any, Any] = (None, None),
    ) -> dict[str, torch.Tensor]:
        """The batch-1 tensors the model takes for one raw sample, by argument name, prepared and on
        its device: what ``world_pose`` runs on. The clouds' kNN graphs are among them. The points'
        labels are used (and needed) when the model was trained with ``label_budget``."""
        phase = phase_onehot(torch.tensor([phase_index]), self.n_phases)  # ValueError when out of range
        n = self.cfg.n_points
        if self.cfg.label_budget and any(lab is None for lab in labels):
            raise ValueError("the model was trained with label_budget: pass action_labels and anchor_labels")
        use, shape = self.cfg.label_budget, self.cfg.uses_shape_features  # they need label_budget
        xa, ca = prepare_cloud(action_points, action_rgb, n, labels=labels[0] if use else None, shape=shape)
        xb, cb = prepare_cloud(anchor_points, anchor_rgb, n, labels=labels[1] if use else None, shape=shape)
        if self.is_baseline:
            inputs = {"scene_points": torch.from_numpy(np.concatenate([xa, xb])), "phase": phase[0]}
        else:
            inputs = {"action_points": torch.from_numpy(xa), "anchor_points": torch.from_numpy(xb)}
            inputs["phase"] = phase[0]
            if self.use_rgb:
                inputs |= {"action_rgb": torch.from_numpy(ca), "anchor_rgb": torch.from_numpy(cb)}
        dev = next(self.model.parameters()).device
        graphed = self.with_graphs({name: t[None] for name, t in inputs.items()})
        return {name: t.to(dev) for name, t in graphed.items()}

    def with_graphs(self, inputs: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """``inputs`` (batch 1) with the kNN graph of each cloud ``X_points`` as ``X_graph``, built
        from the points as they are now (``knn_graph_of``), on the points' device."""
        k = self.cfg.k
        graphs = {
            name.removesuffix("_points") + "_graph": knn_graph_of(t[0].cpu().numpy(), k)[None].to(t.device)
            for name, t in inputs.items()
            if name.endswith("_points")
        }
        return {**inputs, **graphs}

    @torch.inference_mode()
    def world_pose(self, inputs: Mapping[str, torch.Tensor]) -> torch.Tensor:
        """``model(**inputs)["T_world"]`` (1, 4, 4) of the model in eval mode, through its trace for
        these names and shapes (with ``trace``)."""
        model = self.model
        # Toggling train/eval walks every submodule (2.7 ms of a 19 ms prediction): only a model
        # in training mode is switched, and switched back.
        was_training = model.training
        if was_training:
            model.eval()
        try:
            return self._run(inputs)
        finally:
            if was_training:
                model.train()

    def _run(self, inputs: Mapping[str, torch.Tensor]) -> torch.Tensor:
        if not self.trace:
            return self.model(**inputs)["T_world"]
        names, tensors = tuple(inputs), tuple(inputs.values())
        key = tuple((name, t.shape, t.dtype, t.device) for name, t in inputs.items())
        traced = self._traced.get(key)
        if traced is None:
            try:
                with warnings.catch_warnings():
                    # Shape-dependent Python (k = min(k, n), channel checks) is recorded for these
                    # shapes, which is what the cache key holds; recent torch marks jit deprecated.
                    warnings.simplefilter("ignore", torch.jit.TracerWarning)
                    warnings.simplefilter("ignore", FutureWarning)
                    traced = torch.jit.trace(_WorldPose(self.model, names), tensors, check_trace=False)
            except Exception as exc:  # a torch without TorchScript, or a model it cannot record
                warnings.warn(f"predicting without a trace ({type(exc).__name__}: {exc})", stacklevel=4)
                self.trace = False
                return self._run(inputs)
            self._traced[key] = traced
        return traced(*tensors)

"""Dataclass configurations for TAX-Pose training, serializable to JSON.

Two presets:

* ``paper``: the authors' RLBench values (reference/taxpose-facts.md 1.2-1.11): 512 points, k = 20,
  DGCNN 64-64-128-256 with [x_j, x_i] edges stacked on the edge tensor (DCP's layout), emb 512, one
  cross block of 4 heads with FFN 1024 and DCP's LayerNorm, late RGB fusion PointNet([515, 1030, 2060]),
  heads PointNet([512,256,128,64]) / PointNet([512,64,64,64,128,512]), Adam lr 1e-4 constant, batch 8,
  1.25 M steps, SE(3) augmentation, coordinates in metres (no scaling).
* ``cpu``: a fast configuration for a few CPU cores. The sizes are the measured ones of
  reference/training-spike-notes.md config (d): 256 points, k = 12, DGCNN widths 32-32-64-128 with
  [x_j - x_i, x_i] edges, emb 128, 4 heads, FFN 256, batch 8, Adam lr 1e-3 with cosine decay and a
  30-step warm-up, grad clip 5, coordinates x10. Since issue 14 the
  encoder is the ``edgeconv`` DGCNN layout (EdgeConv layers on pooled per-point features, BN after the
  neighbour max, see ``model.dgcnn``) instead of DCP's edge-tensor stack, the transformer uses torch's
  fused LayerNorm and scaled-dot-product attention, and the late RGB fusion MLP has one hidden layer of
  128 (the ``paper`` ratio, 2x and 4x of emb + 3, made it the largest part of the model). With
  ``use_rgb`` a training step takes about half the time of the preset before (1 thread,
  benchmarks/train_speed.py); the two transformers are now about 2/3 of it. With ``use_rgb`` the
  colour also enters the DGCNN edges (``rgb_edges``, early fusion: it costs no measurable time) and
  carries each point's object shape (``shape_features``), and training runs 1500 steps without
  augmentation, each label down-sampled to its own share of the points (see ``cpu_config``).

``ModelConfig``'s defaults are the ``cpu`` sizes, but the kernel/layout fields (``dgcnn_layout``,
``layer_norm``, ``fused_attention``, ``rgb_edges``) default to the behaviour from before they existed, so
that checkpoints whose saved config lacks them rebuild the model they were trained with.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ARCHS = ("taxpose", "baseline")
EDGE_MODES = ("cat", "rel")
LAYER_NORMS = ("dcp", "native")
DGCNN_LAYOUTS = ("dcp", "edgeconv")
AUGMENTATIONS = ("none", "yaw", "se3", "drift", "start_drift")
SCHEDULES = ("constant", "cosine")
# Per-point channels of ``model.shape_features`` (``taxpolicy.clouds.shape_features``).
SHAPE_CHANNELS = 4


@dataclass
class ModelConfig:
    arch: str = "taxpose"  # "taxpose" or "baseline" (gripper-centric direct regression)
    n_points: int = 256
    k: int = 12
    dgcnn_widths: tuple[int, ...] = (32, 32, 64, 128)
    edge_mode: str = "rel"  # "cat": [x_j, x_i] (authors); "rel": [x_j - x_i, x_i]
    emb_dims: int = 128
    n_heads: int = 4
    ff_dims: int = 256
    n_blocks: int = 1
    residual_widths: tuple[int, ...] = (64, 32)
    weight_widths: tuple[int, ...] = (64, 64)
    rgb_widths: tuple[int, ...] = (128,)  # hidden widths of the late-fusion PointNet
    use_rgb: bool = False
    n_phases: int = 1  # one-hot length: the task's phase count (no fixed cap)
    coord_scale: float = 10.0  # coordinates are multiplied by this inside the model
    softmax_temperature: float = 0.1
    residual_on: bool = True
    baseline_hidden: tuple[int, ...] = (256, 128)
    # Kernel and fusion options. Their defaults are the behaviour of checkpoints written before the
    # fields existed (so those load unchanged); the presets set them explicitly.
    dgcnn_layout: str = "dcp"  # "dcp": layers stacked on the edges (authors); "edgeconv": see model.dgcnn
    layer_norm: str = "dcp"  # "dcp": (x - mean) / (std + eps) (authors); "native": torch's F.layer_norm
    fused_attention: bool = False  # scaled_dot_product_attention where the probabilities are unused
    rgb_edges: bool = False  # with use_rgb: early fusion, DGCNN edges built from [xyz, rgb]
    label_budget: bool = False  # each label down-sampled to its own share (clouds.label_budgets)
    # with use_rgb: each point's colour carries its object's shape too (clouds.shape_features)
    shape_features: bool = False

    @property
    def uses_shape_features(self) -> bool:
        """Whether the features reach the model: they ride on the colour channels, which only the
        TAX-Pose model with ``use_rgb`` reads (the preset turns them on for every variant)."""
        return self.shape_features and self.use_rgb and self.arch == "taxpose"


@dataclass
class DataConfig:
    n_points: int = 256
    outlier_radius: float = 0.1
    outlier_min_neighbors: int = 1
    seed: int = 0
    val_fraction: float = 0.1  # of the demos (files), at least one when there are two or more
    label_budget: bool = False  # must equal model.label_budget, which the predictor reads


@dataclass
class TrainConfig:
    steps: int = 2000
    batch_size: int = 8
    lr: float = 1e-3
    schedule: str = "cosine"
    warmup_steps: int = 30
    min_lr_fraction: float = 0.0
    grad_clip: float = 5.0
    weight_decay: float = 0.0
    augmentation: str = "yaw"
    action_rot_max: float = 3.141592653589793  # se3: rotation angle up to this, random axis
    translation_max: float = 0.5  # metres, random direction, magnitude U(0, max)
    # Phases the augmentation applies to (empty: every phase it covers) and the chance it applies
    # to one sample; the rest train on the recorded start.
    augment_phases: tuple[int, ...] = ()
    augment_prob: float = 1.0
    # Relative chance of drawing a sample of phase i into a batch (empty: every sample alike, so the
    # phases alike). The first phase, planned from home, is the one the model fits worst.
    phase_weights: tuple[float, ...] = ()
    displace_weight: float = 1.0
    corr_weight: float = 1.0
    consistency_weight: float = 0.1
    # Fixed action/anchor mix. The authors' code renormalises these in place on every call, so they
    # drift to ~(0.41, 0.59); we deliberately keep them constant.
    action_weight: float = 0.5
    anchor_weight: float = 0.5
    val_every: int = 250
    log_every: int = 10
    checkpoint_every: int = 500
    seed: int = 0


@dataclass
class Config:
    name: str = "cpu"
    task: str = ""
    model: ModelConfig = field(default_factory=ModelConfig)
    data: DataConfig = field(default_factory=DataConfig)
    train: TrainConfig = field(default_factory=TrainConfig)

    def validate(self) -> Config:
        m, t = self.model, self.train
        choices = (
            ("model.arch", m.arch, ARCHS),
            ("model.edge_mode", m.edge_mode, EDGE_MODES),
            ("model.dgcnn_layout", m.dgcnn_layout, DGCNN_LAYOUTS),
            ("model.layer_norm", m.layer_norm, LAYER_NORMS),
            ("train.augmentation", t.augmentation, AUGMENTATIONS),
            ("train.schedule", t.schedule, SCHEDULES),
        )
        for name, value, allowed in choices:
            if value not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
        if min(m.emb_dims, m.n_heads, m.ff_dims) < 1:
            raise ValueError("model.emb_dims, model.n_heads and model.ff_dims must be positive")
        if m.emb_dims % m.n_heads:
            raise ValueError("model.emb_dims must be divisible by model.n_heads")
        if m.n_phases < 1 or m.k < 1 or m.n_points < 1:
            raise ValueError("model.n_phases, model.k and model.n_points must be positive")
        w = t.phase_weights
        if any(not (x >= 0) for x in w) or (w and sum(w) <= 0):
            raise ValueError(f"train.phase_weights must be non-negative with a positive sum, got {w}")
        if m.uses_shape_features and not m.label_budget:
            raise ValueError(
                "model.shape_features are computed per labelled object: they need model.label_budget"
            )
        if self.data.n_points != m.n_points:
            raise ValueError("data.n_points must equal model.n_points")
        if self.data.label_budget != m.label_budget:
            raise ValueError("data.label_budget must equal model.label_budget")
        return self

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(self.to_json() + "\n")

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Config:
        def build(kind: type, values: dict[str, Any]) -> Any:
            names = {f.name: f for f in dataclasses.fields(kind)}
            unknown = set(values) - set(names)
            if unknown:
                raise ValueError(f"unknown {kind.__name__} keys: {sorted(unknown)}")
            out = {}
            for key, val in values.items():
                default = getattr(kind(), key)
                out[key] = tuple(val) if isinstance(default, tuple) else val
            return kind(**out)

        d = dict(d)
        model = build(ModelConfig, d.pop("model", {}))
        data = build(DataConfig, d.pop("data", {}))
        train = build(TrainConfig, d.pop("train", {}))
        return cls(**d, model=model, data=data, train=train).validate()

    @classmethod
    def from_json(cls, text: str) -> Config:
        return cls.from_dict(json.loads(text))

    @classmethod
    def load(cls, path: str | Path) -> Config:
        return cls.from_json(Path(path).read_text())


def cpu_config() -> Config:
    """The fast CPU configuration: training-spike-notes.md config (d) with the issue-14 encoder,
    transformer kernels and RGB fusion width."""
    # Shape features (with use_rgb): put_knife's first prediction reads the handle's yaw,
    # 51 -> 30 deg folded error on 40 scenes (docs/results/money_and_knife).
    model = ModelConfig(
        dgcnn_layout="edgeconv",
        layer_norm="native",
        fused_attention=True,
        rgb_edges=True,
        label_budget=True,
        shape_features=True,
    )
    # No augmentation: at this budget the independent 2-pi yaw + 0.5 m augmentation was the largest
    # single cause of error (learning-diagnosis.md), and on pick_and_lift rollouts (400 steps, 40
    # episodes) no augmentation gave 72.5% against 50.0% for the small 'drift' augmentation.
    train = TrainConfig(steps=1500, augmentation="none")
    # Each label its own share of the points: put_knife_on_chopping_board went from 68% to 85%
    # (100 episodes, 1500 steps, same demos), its grasp no longer missing the 16 mm knife handle.
    data = DataConfig(label_budget=True)
    return Config(name="cpu", model=model, data=data, train=train).validate()


def paper_config() -> Config:
    """The authors' RLBench configuration (taxpose-facts.md section 1)."""
    emb = 512
    model = ModelConfig(
        n_points=512,
        k=20,
        dgcnn_widths=(64, 64, 128, 256),
        edge_mode="cat",
        emb_dims=emb,
        n_heads=4,
        ff_dims=1024,
        n_blocks=1,
        residual_widths=(256, 128, 64),
        weight_widths=(64, 64, 64, 128, 512),
        rgb_widths=(2 * (emb + 3), 4 * (emb + 3)),  # PointNet([515, 1030, 2060]) -> 512
        coord_scale=1.0,
        softmax_temperature=0.1,
    )
    train = TrainConfig(
        steps=1_250_000,
        batch_size=8,
        lr=1e-4,
        schedule="constant",
        warmup_steps=0,
        grad_clip=0.0,
        augmentation="se3",
        val_every=12_500,
        log_every=100,
        checkpoint_every=125,
    )
    return Config(name="paper", model=model, data=DataConfig(n_points=512), train=train).validate()


PRESETS = {"cpu": cpu_config, "paper": paper_config}


def get_config(name: str) -> Config:
    """A fresh preset by name (``cpu`` or ``paper``)."""
    try:
        return PRESETS[name]()
    except KeyError:
        raise ValueError(f"unknown config {name!r}; choose from {sorted(PRESETS)}") from None


def add_model_size_arguments(parser: argparse.ArgumentParser) -> None:
    """``--emb-dims``, ``--heads`` and ``--ff-dims``: the model's widths over the preset's, for the
    ``train`` and ``bench`` commands (``with_model_sizes`` applies them)."""
    parser.add_argument("--emb-dims", type=int, default=None, help="embedding width (default: the preset's)")
    parser.add_argument(
        "--heads",
        type=int,
        default=None,
        help="attention heads; must divide --emb-dims (default: the preset's)",
    )
    parser.add_argument(
        "--ff-dims", type=int, default=None, help="transformer feed-forward width (default: the preset's)"
    )


def with_model_sizes(
    config: Config, emb_dims: int | None = None, heads: int | None = None, ff_dims: int | None = None
) -> Config:
    """``config`` with the widths that are given replaced, validated (ValueError on a bad size)."""
    sizes = {"emb_dims": emb_dims, "n_heads": heads, "ff_dims": ff_dims}
    for name, value in sizes.items():
        if value is not None:
            setattr(config.model, name, value)
    return config.validate()

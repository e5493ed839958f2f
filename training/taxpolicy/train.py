"""Training loop and the ``taxpolicy train`` sub-command.

``train(config, samples_train, samples_val, out_dir)`` trains one model per task (all phases) on
in-memory samples (sample dicts or ``taxpolicy.data`` arrays) and writes ``out_dir/checkpoint.pt``
(weights, optimiser state and the full config; ``taxpolicy.checkpoint``), ``out_dir/config.json`` and
``out_dir/metrics.csv``.
Validation reports the rotation error (deg) and translation error (mm) of the predicted next TCP
pose, T_hat @ T_action against T_next, overall and per phase, on un-augmented held-out samples; the
rotation error both strict and folded over the phase's symmetric goals (``rot_deg_folded``).

Determinism: on CPU a run is a pure function of the config seed (torch.manual_seed for the weights,
a seeded torch.Generator for batch indices and augmentations, deterministic algorithms).
``distributed=True`` wraps the model in DDP (gloo on CPU, nccl on GPU) under torchrun or
``spawn_distributed``; each rank draws its own batches and rank 0 validates and writes the files.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
from torch import nn

from taxpolicy.checkpoint import CHECKPOINT_NAME, resume_checkpoint, save_checkpoint
from taxpolicy.config import AUGMENTATIONS, Config, add_model_size_arguments, get_config, with_model_sizes
from taxpolicy.data import (
    KeyframeDataset,
    load_demos,
    phase_sample_weights,
    preprocess_samples,
    split_by_demo,
)
from taxpolicy.losses import baseline_loss, pose_errors, taxpose_loss
from taxpolicy.model import build_model
from taxpolicy.model.heads import phase_onehot
from taxpolicy.progress import Progress

Samples = Sequence[dict[str, Any]] | dict[str, np.ndarray]


@dataclass
class TrainResult:
    model: nn.Module
    config: Config
    step: int
    history: list[dict[str, float]] = field(default_factory=list)
    val: dict[str, float] = field(default_factory=dict)


def as_arrays(samples: Samples | None, config: Config) -> dict[str, np.ndarray] | None:
    """Sample dicts are down-sampled with ``preprocess_samples``; arrays pass through."""
    if samples is None:
        return None
    if isinstance(samples, dict):
        return samples
    if len(samples) == 0:
        return None
    return preprocess_samples(samples, config.data)


def forward_batch(model: nn.Module, batch: dict[str, Any], device: torch.device) -> dict[str, torch.Tensor]:
    """Run the model on a collated batch; adds ``T_tcp``, the predicted next TCP pose (B, 4, 4)."""
    core = model.module if isinstance(model, nn.parallel.DistributedDataParallel) else model
    cfg = core.cfg
    phase = phase_onehot(batch["phase_index"], cfg.n_phases).to(device)
    action, anchor = batch["action_points"].to(device), batch["anchor_points"].to(device)
    if cfg.arch == "baseline":
        out = model(torch.cat([action, anchor], dim=1), phase)
        out["T_tcp"] = out["T_world"]
    else:
        rgb_a = batch["action_rgb"].to(device) if cfg.use_rgb else None
        rgb_b = batch["anchor_rgb"].to(device) if cfg.use_rgb else None
        out = model(action, anchor, phase, rgb_a, rgb_b)
        out["T_tcp"] = out["T_world"] @ batch["T_action"].to(device)
    return out


def compute_loss(model: nn.Module, out: dict[str, torch.Tensor], batch: dict, config: Config) -> dict:
    scale = config.model.coord_scale
    if config.model.arch == "baseline":
        return baseline_loss(out, batch["T_next"], scale)
    return taxpose_loss(out, batch["T_gt"], config.train, scale)


@torch.no_grad()
def evaluate(
    model: nn.Module, arrays: dict[str, np.ndarray], device: str | torch.device = "cpu", batch_size: int = 16
) -> dict[str, float]:
    """Mean rotation (deg) and translation (mm) errors of the predicted next TCP pose, overall and per
    phase (``rot_deg_p{i}``/``trans_mm_p{i}``), un-augmented, in eval mode; ``rot_deg_folded`` and
    ``rot_deg_folded_p{i}`` take the nearest of the sample's symmetric goals (``pose_errors``)."""
    device = torch.device(device)
    was_training = model.training
    model.eval()
    ds = KeyframeDataset(arrays, "none", shape_features=model.cfg.uses_shape_features)
    rots, transs, folded = [], [], []
    for start in range(0, len(ds), batch_size):
        batch = ds.batch(range(start, min(start + batch_size, len(ds))))
        out = forward_batch(model, batch, device)
        r, t = pose_errors(out["T_tcp"].cpu(), batch["T_next"])
        rots.append(r)
        transs.append(t)
        folded.append(pose_errors(out["T_tcp"].cpu(), batch["T_next"], batch["symmetry"])[0])
    model.train(was_training)
    rot, trans = torch.cat(rots).numpy(), torch.cat(transs).numpy()
    rot_folded = torch.cat(folded).numpy()
    phases = arrays["phase_index"]
    res = {"rot_deg": float(rot.mean()), "trans_mm": float(trans.mean())}
    res["rot_deg_folded"] = float(rot_folded.mean())
    for p in np.unique(phases):
        res[f"rot_deg_p{p}"] = float(rot[phases == p].mean())
        res[f"trans_mm_p{p}"] = float(trans[phases == p].mean())
        res[f"rot_deg_folded_p{p}"] = float(rot_folded[phases == p].mean())
    return res


def lr_lambda(config: Config, total_steps: int) -> Any:
    t = config.train

    def f(step: int) -> float:
        if t.warmup_steps > 0 and step < t.warmup_steps:
            return (step + 1) / t.warmup_steps
        if t.schedule == "constant":
            return 1.0
        span = max(1, total_steps - t.warmup_steps)
        progress = min(1.0, (step - t.warmup_steps) / span)
        return t.min_lr_fraction + (1 - t.min_lr_fraction) * 0.5 * (1 + math.cos(math.pi * progress))

    return f


def _dist_info() -> tuple[int, int]:
    if dist.is_available() and dist.is_initialized():
        return dist.get_rank(), dist.get_world_size()
    return 0, 1


def _setup_distributed(device: str) -> tuple[int, int, torch.device]:
    if not dist.is_initialized():
        dist.init_process_group(backend="nccl" if device.startswith("cuda") else "gloo")
    rank, world = _dist_info()
    if device.startswith("cuda"):
        local = int(os.environ.get("LOCAL_RANK", rank))
        torch.cuda.set_device(local)
        return rank, world, torch.device("cuda", local)
    return rank, world, torch.device(device)


def _fixed_n_phases(config: Config, *arrays: dict[str, np.ndarray] | None) -> Config:
    needed = max(int(a["phase_index"].max()) + 1 for a in arrays if a is not None)
    if needed > config.model.n_phases:
        config = dataclasses.replace(config, model=dataclasses.replace(config.model, n_phases=needed))
    return config


METRIC_FIELDS = [
    "step",
    "time_s",
    "lr",
    "loss",
    "train_rot_deg",
    "train_trans_mm",
    "val_rot_deg",
    "val_trans_mm",
    "val_rot_deg_folded",
]


def train(
    config: Config,
    samples_train: Samples,
    samples_val: Samples | None,
    out_dir: str | Path,
    *,
    steps: int | None = None,
    device: str = "cpu",
    resume: bool = False,
    distributed: bool = False,
    progress: bool = True,
) -> TrainResult:
    """Train ``config`` on the samples; see the module docstring for what is written to ``out_dir``.
    ``model.n_phases`` is raised to the data's phase count when it is smaller."""
    arrays_train = as_arrays(samples_train, config)
    if arrays_train is None:
        raise ValueError("no training samples")
    arrays_val = as_arrays(samples_val, config)
    config = _fixed_n_phases(config, arrays_train, arrays_val).validate()
    if steps is not None:
        config = dataclasses.replace(config, train=dataclasses.replace(config.train, steps=steps))
    tcfg = config.train
    out_dir = Path(out_dir)

    if distributed:
        rank, world, dev = _setup_distributed(device)
    else:
        rank, world, dev = 0, 1, torch.device(device)
    is_main = rank == 0
    if is_main:
        out_dir.mkdir(parents=True, exist_ok=True)
        config.save(out_dir / "config.json")

    torch.use_deterministic_algorithms(True, warn_only=dev.type != "cpu")
    # Deterministic mode also fills every new tensor with NaN (to expose reads of uninitialised
    # memory); no kernel here reads it, and the fill cost ~1/3 of a cpu-preset step.
    torch.utils.deterministic.fill_uninitialized_memory = False
    torch.manual_seed(tcfg.seed)
    model = build_model(config.model).to(dev)
    optim = torch.optim.Adam(model.parameters(), lr=tcfg.lr, weight_decay=tcfg.weight_decay)
    sched = torch.optim.lr_scheduler.LambdaLR(optim, lr_lambda(config, tcfg.steps))
    gen = torch.Generator().manual_seed(tcfg.seed * 1_000_003 + rank)
    start_step = 0
    ckpt_path = out_dir / CHECKPOINT_NAME
    if resume and ckpt_path.exists():
        start_step, gens = resume_checkpoint(ckpt_path, model, optim, sched, dev)
        if rank < len(gens):
            gen.set_state(gens[rank])
    if distributed:
        model = nn.parallel.DistributedDataParallel(
            model, device_ids=[dev.index] if dev.type == "cuda" else None
        )
    core = model.module if distributed else model

    ds = KeyframeDataset(
        arrays_train,
        tcfg.augmentation,
        tcfg.seed,
        tcfg.action_rot_max,
        tcfg.translation_max,
        tcfg.augment_phases,
        tcfg.augment_prob,
        config.model.uses_shape_features,
    )
    weights = phase_sample_weights(arrays_train["phase_index"], tcfg.phase_weights)
    phase_ids = sorted(int(p) for p in np.unique(arrays_val["phase_index"])) if arrays_val is not None else []
    per_phase = ("rot_deg", "trans_mm", "rot_deg_folded")
    fields = METRIC_FIELDS + [f"val_{m}_p{p}" for p in phase_ids for m in per_phase]
    csv_path = out_dir / "metrics.csv"
    history: list[dict[str, float]] = []
    val: dict[str, float] = {}
    if is_main and not (resume and csv_path.exists() and start_step > 0):
        with open(csv_path, "w", newline="") as fh:
            csv.DictWriter(fh, fieldnames=fields).writeheader()

    def log_row(row: dict[str, float]) -> None:
        history.append(row)
        with open(csv_path, "a", newline="") as fh:
            csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore").writerow(row)

    def save(step: int) -> None:
        gens = [gen.get_state()]
        if distributed:
            gathered: list[Any] = [None] * world
            dist.all_gather_object(gathered, gen.get_state())
            gens = gathered
        if not is_main:
            return
        save_checkpoint(
            ckpt_path, model=core, optimizer=optim, scheduler=sched, step=step, config=config, generators=gens
        )

    t0 = time.perf_counter()
    desc = f"train {config.task or config.name}"
    bar = Progress(tcfg.steps, desc, "steps", initial=start_step, enabled=progress and is_main)
    model.train()
    step = start_step
    for step in range(start_step + 1, tcfg.steps + 1):
        if weights is None:
            idx = torch.randint(0, len(ds), (tcfg.batch_size,), generator=gen)
        else:
            idx = torch.multinomial(weights, tcfg.batch_size, replacement=True, generator=gen)
        batch = ds.batch(idx.tolist(), gen)
        out = forward_batch(model, batch, dev)
        terms = compute_loss(model, out, batch, config)
        optim.zero_grad(set_to_none=True)
        terms["loss"].backward()
        if tcfg.grad_clip > 0:
            nn.utils.clip_grad_norm_(model.parameters(), tcfg.grad_clip)
        optim.step()
        sched.step()
        bar.update(1)
        last = step == tcfg.steps
        if is_main and (
            step % tcfg.log_every == 0 or last or (tcfg.val_every and step % tcfg.val_every == 0)
        ):
            with torch.no_grad():
                rot, trans = pose_errors(out["T_tcp"].detach().cpu(), batch["T_next"])
            row = {
                "step": step,
                "time_s": round(time.perf_counter() - t0, 3),
                "lr": sched.get_last_lr()[0],
                "loss": float(terms["loss"].detach()),
                "train_rot_deg": float(rot.mean()),
                "train_trans_mm": float(trans.mean()),
            }
            if arrays_val is not None and (last or (tcfg.val_every and step % tcfg.val_every == 0)):
                val = evaluate(core, arrays_val, dev)
                row.update({f"val_{k}": v for k, v in val.items()})
            log_row(row)
            post = {"loss": f"{row['loss']:.4f}", "rot": f"{row['train_rot_deg']:.1f}"}
            post["mm"] = f"{row['train_trans_mm']:.1f}"
            if "val_rot_deg" in row:
                post["val_rot"] = f"{row['val_rot_deg']:.1f}"
                post["val_mm"] = f"{row['val_trans_mm']:.1f}"
            bar.set_postfix(post)
        if last or (tcfg.checkpoint_every and step % tcfg.checkpoint_every == 0):
            save(step)
    bar.close()
    if step == start_step:  # nothing to do (already trained): keep the files consistent
        save(step)
    if distributed:
        dist.barrier()
    core.eval()
    return TrainResult(model=core, config=config, step=step, history=history, val=val)


# ----------------------------------------------------------------------------- multi-process helpers


def _ddp_entry(rank: int, world: int, port: int, kwargs: dict[str, Any]) -> None:
    os.environ.update(
        {"MASTER_ADDR": "127.0.0.1", "MASTER_PORT": str(port), "RANK": str(rank), "WORLD_SIZE": str(world)}
    )
    os.environ["LOCAL_RANK"] = str(rank)
    torch.set_num_threads(1)
    dist.init_process_group("gloo", rank=rank, world_size=world)
    try:
        dump = kwargs.pop("dump_rank_weights", False)
        result = train(distributed=True, progress=False, **kwargs)
        if dump:
            torch.save(result.model.state_dict(), Path(kwargs["out_dir"]) / f"rank{rank}_weights.pt")
    finally:
        dist.destroy_process_group()


def spawn_distributed(
    config: Config,
    samples_train: Samples,
    samples_val: Samples | None,
    out_dir: str | Path,
    *,
    world_size: int = 2,
    steps: int | None = None,
    port: int | None = None,
    dump_rank_weights: bool = False,
) -> None:
    """Run ``train`` under DDP in ``world_size`` CPU processes (gloo) spawned from this one."""
    import socket

    import torch.multiprocessing as mp

    if port is None:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
    kwargs = {
        "config": config,
        "samples_train": as_arrays(samples_train, config),
        "samples_val": as_arrays(samples_val, config),
        "out_dir": str(out_dir),
        "steps": steps,
        "dump_rank_weights": dump_rank_weights,
    }
    mp.spawn(_ddp_entry, args=(world_size, port, kwargs), nprocs=world_size, join=True)


# ----------------------------------------------------------------------------- CLI


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "train",
        help="train one TAX-Pose model (all phases) for a task from a demo directory",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--task", required=True, help="task name (recorded in the config)")
    p.add_argument("--demos", required=True, help="directory of demo .mcap files")
    p.add_argument("--out", required=True, help="run directory (checkpoint.pt, config.json, metrics.csv)")
    p.add_argument("--config", default="cpu", choices=["cpu", "paper"], help="preset (default cpu)")
    p.add_argument("--arch", choices=["taxpose", "baseline"], default=None, help="override model.arch")
    p.add_argument("--steps", type=int, default=None, help="training steps (default: the preset's)")
    p.add_argument("--seed", type=int, default=None, help="seed of weights, batches and augmentation")
    p.add_argument("--device", default="cpu", help="cpu or cuda")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--augmentation", choices=list(AUGMENTATIONS), default=None)
    p.add_argument("--rot-max", type=float, default=None, help="augmentation rotation bound (rad)")
    p.add_argument("--trans-max", type=float, default=None, help="augmentation translation bound (m)")
    p.add_argument(
        "--augment-phases", type=int, nargs="+", default=None, help="phase indices to augment (default: all)"
    )
    p.add_argument("--augment-prob", type=float, default=None, help="chance a sample is augmented")
    p.add_argument(
        "--phase-weights",
        type=float,
        nargs="+",
        default=None,
        help="relative chance of drawing each phase's samples into a batch, e.g. 3 1 1 (default: alike)",
    )
    p.add_argument("--rgb", action="store_true", help="late RGB fusion")
    p.add_argument(
        "--shape-features",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="with --rgb, each point's colour also carries its object's shape: horizontal elongation, "
        "height, size (default: the preset's; cpu on)",
    )
    p.add_argument(
        "--label-budget",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="down-sample each scene label to its own share of points (default: the preset's; cpu on)",
    )
    add_model_size_arguments(p)
    p.add_argument("--cache-dir", default=None, help="sample cache (default DEMOS/.cache)")
    p.add_argument("--resume", action="store_true", help="continue from RUN_DIR/checkpoint.pt")
    p.add_argument("--distributed", action="store_true", help="DDP under torchrun (gloo on CPU, nccl on GPU)")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_cmd)


def _cmd(args: argparse.Namespace) -> int:
    torch.set_num_threads(max(1, args.threads))
    config = get_config(args.config)
    config.task = args.task
    if args.arch:
        config.model.arch = args.arch
    if args.seed is not None:
        config.train.seed = args.seed
    if args.augmentation:
        config.train.augmentation = args.augmentation
    if args.rot_max is not None:
        config.train.action_rot_max = args.rot_max
    if args.trans_max is not None:
        config.train.translation_max = args.trans_max
    if args.augment_phases is not None:
        config.train.augment_phases = tuple(args.augment_phases)
    if args.augment_prob is not None:
        config.train.augment_prob = args.augment_prob
    if args.phase_weights is not None:
        config.train.phase_weights = tuple(args.phase_weights)
    if args.shape_features is not None:
        config.model.shape_features = args.shape_features
    if args.rgb:
        config.model.use_rgb = True
    if args.label_budget is not None:
        config.model.label_budget = config.data.label_budget = args.label_budget
    with_model_sizes(config, args.emb_dims, args.heads, args.ff_dims)
    if args.device.startswith("cuda") and not torch.cuda.is_available():
        raise RuntimeError("--device cuda requested but CUDA is not available")
    arrays, hit = load_demos(args.demos, config.data, args.cache_dir)
    train_arrays, val_arrays = split_by_demo(arrays, config.data.val_fraction)
    if len(val_arrays["phase_index"]) == 0:
        val_arrays = None
    n_train = len(np.unique(train_arrays["demo"]))
    n_val = 0 if val_arrays is None else len(np.unique(val_arrays["demo"]))
    rank, _ = _dist_info()
    if rank == 0:
        print(
            f"{args.task}: {len(train_arrays['phase_index'])} train samples from {n_train} demos, "
            f"{n_val} validation demos (cache {'hit' if hit else 'built'})"
        )
    result = train(
        config,
        train_arrays,
        val_arrays,
        args.out,
        steps=args.steps,
        device=args.device,
        resume=args.resume,
        distributed=args.distributed,
        progress=not args.no_progress,
    )
    if rank == 0:
        msg = f"trained {result.step} steps -> {Path(args.out) / CHECKPOINT_NAME}"
        if result.val:
            msg += f"; val rot {result.val['rot_deg']:.2f} deg, trans {result.val['trans_mm']:.1f} mm"
        print(msg)
    if args.distributed and dist.is_initialized():
        dist.destroy_process_group()
    return 0

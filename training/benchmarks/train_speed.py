"""Training steps per second and batch-1 inference latency of the ``cpu`` and ``paper`` configs on
random data, under deterministic algorithms as ``taxpolicy.train`` runs them.

Usage: python training/benchmarks/train_speed.py [--configs cpu paper] [--threads N] [--rgb]
[--steps S] [--repeats R] [--split] [--set model.FIELD=VALUE ...]

``--split`` also times forward (model + loss) and backward + Adam separately; ``--set`` overrides
config fields (JSON values, e.g. ``--set model.rgb_edges=true``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from typing import Any

import numpy as np
import torch

from taxpolicy.config import SHAPE_CHANNELS, Config, get_config
from taxpolicy.data import KeyframeDataset
from taxpolicy.model import build_model
from taxpolicy.model.heads import phase_onehot
from taxpolicy.train import compute_loss, forward_batch


def random_arrays(
    n_samples: int, n_points: int, n_phases: int, seed: int = 0, rgb_channels: int = 3
) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    eye = np.tile(np.eye(4), (n_samples, 1, 1))
    t_next = eye.copy()
    t_next[:, :3, 3] = rng.normal(0, 0.1, (n_samples, 3))
    return {
        "action_points": (rng.normal(0, 0.05, (n_samples, n_points, 3)) + [0.3, 0, 0.3]).astype(np.float32),
        "anchor_points": rng.uniform(0, 0.6, (n_samples, n_points, 3)).astype(np.float32),
        "action_rgb": rng.uniform(0, 1, (n_samples, n_points, rgb_channels)).astype(np.float32),
        "anchor_rgb": rng.uniform(0, 1, (n_samples, n_points, rgb_channels)).astype(np.float32),
        "T_action": eye,
        "T_next": t_next,
        "T_star": t_next,
        "phase_index": rng.integers(0, n_phases, n_samples),
        "demo": np.arange(n_samples),
    }


def apply_overrides(cfg: Config, overrides: list[str]) -> Config:
    d = cfg.to_dict()
    for item in overrides:
        key, _, value = item.partition("=")
        section, _, name = key.partition(".")
        if section not in ("model", "data", "train") or not name:
            raise ValueError(f"--set expects SECTION.FIELD=VALUE, got {item!r}")
        d[section][name] = json.loads(value)
    return Config.from_dict(d)


def bench(cfg: Config, train_steps: int, infer_runs: int, split: bool) -> dict[str, Any]:
    cfg.model.n_phases = 3
    torch.manual_seed(0)
    model = build_model(cfg.model)
    # The colour channels carry the shape features too when the config reads them.
    channels = 3 + (SHAPE_CHANNELS if cfg.model.uses_shape_features else 0)
    arrays = random_arrays(32, cfg.model.n_points, 3, rgb_channels=channels)
    ds = KeyframeDataset(arrays, cfg.train.augmentation)
    optim = torch.optim.Adam(model.parameters(), lr=cfg.train.lr)
    gen = torch.Generator().manual_seed(0)
    dev = torch.device("cpu")
    fwd_ms: list[float] = []
    bwd_ms: list[float] = []

    def step() -> None:
        idx = torch.randint(0, len(ds), (cfg.train.batch_size,), generator=gen).tolist()
        batch = ds.batch(idx, gen)
        t0 = time.perf_counter()
        loss = compute_loss(model, forward_batch(model, batch, dev), batch, cfg)["loss"]
        t1 = time.perf_counter()
        optim.zero_grad()
        loss.backward()
        optim.step()
        if split:
            fwd_ms.append(1000 * (t1 - t0))
            bwd_ms.append(1000 * (time.perf_counter() - t1))

    model.train()
    step()  # warm-up
    fwd_ms.clear()
    bwd_ms.clear()
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(train_steps):
        step()
    steps_per_s = train_steps / (time.perf_counter() - t0)
    cpu_ms = 1000 * (time.process_time() - c0) / train_steps

    model.eval()
    x = torch.from_numpy(arrays["action_points"][:1])
    y = torch.from_numpy(arrays["anchor_points"][:1])
    ph = phase_onehot(torch.tensor([0]), 3)
    rgb = [torch.from_numpy(arrays[k][:1]) for k in ("action_rgb", "anchor_rgb")] if cfg.model.use_rgb else []
    times = []
    with torch.inference_mode():
        model(x, y, ph, *rgb)
        for _ in range(infer_runs):
            t = time.perf_counter()
            model(x, y, ph, *rgb)
            times.append(1000 * (time.perf_counter() - t))
    out: dict[str, Any] = {
        "params": sum(p.numel() for p in model.parameters()),
        "train_steps_per_s": steps_per_s,
        "train_cpu_ms": cpu_ms,
        "infer_ms_median": statistics.median(times),
        "infer_ms_p90": float(np.percentile(times, 90)),
    }
    if split:
        out["fwd_ms"] = statistics.median(fwd_ms)
        out["bwd_ms"] = statistics.median(bwd_ms)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--configs", nargs="+", default=["cpu", "paper"])
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--rgb", action="store_true", help="turn on model.use_rgb (RGB fusion)")
    p.add_argument("--steps", type=int, default=None, help="timed training steps for every config")
    p.add_argument("--cpu-steps", type=int, default=20)
    p.add_argument("--paper-steps", type=int, default=3)
    p.add_argument("--repeats", type=int, default=1, help="run each config this many times")
    p.add_argument("--split", action="store_true", help="also time forward and backward + Adam")
    p.add_argument("--set", nargs="*", default=[], metavar="SECTION.FIELD=VALUE")
    p.add_argument(
        "--nondeterministic", action="store_true", help="leave torch's deterministic algorithms off"
    )
    p.add_argument(
        "--fill",
        action="store_true",
        help="deterministic algorithms that also fill every new tensor with NaN (torch's default; "
        "train.py turns the fill off, as does this benchmark without the flag)",
    )
    args = p.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    if not args.nondeterministic:
        torch.use_deterministic_algorithms(True)
        torch.utils.deterministic.fill_uninitialized_memory = args.fill  # type: ignore[attr-defined]
    mode = "off" if args.nondeterministic else "on" + (", NaN fill" if args.fill else ", no NaN fill")
    print(
        f"torch {torch.__version__}, {torch.get_num_threads()} threads, deterministic algorithms {mode}, "
        "batch = config batch size"
    )
    for name in args.configs:
        steps = args.steps or (args.cpu_steps if name == "cpu" else args.paper_steps)
        for _ in range(args.repeats):
            cfg = get_config(name)
            cfg.model.use_rgb = cfg.model.use_rgb or args.rgb
            cfg = apply_overrides(cfg, args.set)
            r = bench(cfg, steps, 50 if name == "cpu" else 10, args.split)
            line = (
                f"{name:>5}{' rgb' if cfg.model.use_rgb else ''}: {r['params']:,} params, "
                f"{r['train_steps_per_s']:.2f} train steps/s ({1000 / r['train_steps_per_s']:.0f} ms/step, "
                f"{r['train_cpu_ms']:.0f} ms CPU time/step)"
            )
            if args.split:
                line += f" [fwd {r['fwd_ms']:.0f} ms, bwd+adam {r['bwd_ms']:.0f} ms median]"
            line += (
                f", batch-1 inference {r['infer_ms_median']:.1f} ms median (p90 {r['infer_ms_p90']:.1f} ms)"
            )
            print(line, flush=True)


if __name__ == "__main__":
    main()

"""Training steps per second and batch-1 inference latency of the ``cpu`` and ``paper`` configs on
random data. Usage: python training/benchmarks/train_speed.py [--configs cpu paper] [--threads N]."""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from taxpolicy.config import get_config
from taxpolicy.data import KeyframeDataset
from taxpolicy.model import build_model
from taxpolicy.model.heads import phase_onehot
from taxpolicy.train import compute_loss, forward_batch


def random_arrays(n_samples: int, n_points: int, n_phases: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    eye = np.tile(np.eye(4), (n_samples, 1, 1))
    t_next = eye.copy()
    t_next[:, :3, 3] = rng.normal(0, 0.1, (n_samples, 3))
    return {
        "action_points": (rng.normal(0, 0.05, (n_samples, n_points, 3)) + [0.3, 0, 0.3]).astype(np.float32),
        "anchor_points": rng.uniform(0, 0.6, (n_samples, n_points, 3)).astype(np.float32),
        "action_rgb": rng.uniform(0, 1, (n_samples, n_points, 3)).astype(np.float32),
        "anchor_rgb": rng.uniform(0, 1, (n_samples, n_points, 3)).astype(np.float32),
        "T_action": eye,
        "T_next": t_next,
        "T_star": t_next,
        "phase_index": rng.integers(0, n_phases, n_samples),
        "demo": np.arange(n_samples),
    }


def bench(name: str, train_steps: int, infer_runs: int) -> dict[str, float]:
    cfg = get_config(name)
    cfg.model.n_phases = 3
    torch.manual_seed(0)
    model = build_model(cfg.model)
    arrays = random_arrays(32, cfg.model.n_points, 3)
    ds = KeyframeDataset(arrays, cfg.train.augmentation)
    optim = torch.optim.Adam(model.parameters(), lr=cfg.train.lr)
    gen = torch.Generator().manual_seed(0)
    dev = torch.device("cpu")

    def step() -> None:
        idx = torch.randint(0, len(ds), (cfg.train.batch_size,), generator=gen).tolist()
        batch = ds.batch(idx, gen)
        loss = compute_loss(model, forward_batch(model, batch, dev), batch, cfg)["loss"]
        optim.zero_grad()
        loss.backward()
        optim.step()

    model.train()
    step()  # warm-up
    t0 = time.perf_counter()
    for _ in range(train_steps):
        step()
    steps_per_s = train_steps / (time.perf_counter() - t0)

    model.eval()
    x = torch.from_numpy(arrays["action_points"][:1])
    y = torch.from_numpy(arrays["anchor_points"][:1])
    ph = phase_onehot(torch.tensor([0]), 3)
    times = []
    with torch.inference_mode():
        model(x, y, ph)
        for _ in range(infer_runs):
            t = time.perf_counter()
            model(x, y, ph)
            times.append(1000 * (time.perf_counter() - t))
    return {
        "params_M": sum(p.numel() for p in model.parameters()) / 1e6,
        "train_steps_per_s": steps_per_s,
        "infer_ms_median": statistics.median(times),
        "infer_ms_p90": float(np.percentile(times, 90)),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--configs", nargs="+", default=["cpu", "paper"])
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--cpu-steps", type=int, default=20)
    p.add_argument("--paper-steps", type=int, default=3)
    args = p.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, batch = config batch size")
    for name in args.configs:
        steps = args.cpu_steps if name == "cpu" else args.paper_steps
        r = bench(name, steps, 50 if name == "cpu" else 10)
        print(
            f"{name:>5}: {r['params_M']:.2f} M params, {r['train_steps_per_s']:.2f} train steps/s, "
            f"batch-1 inference {r['infer_ms_median']:.1f} ms median (p90 {r['infer_ms_p90']:.1f} ms)"
        )


if __name__ == "__main__":
    main()

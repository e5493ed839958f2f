"""Policy inference latency per step and rollout throughput with a tiny, untrained TAX-Pose model.

Usage: python training/benchmarks/policy_speed.py [--task reach_target] [--episodes 10] [--config cpu]
[--image-size 64] [--threads 1]. An untrained model mostly predicts unreachable poses, so every
phase uses its full attempt budget: episodes/min is a worst case for the execution loop; the oracle
line (expert keyframes through the same policy) is the best case.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import torch

from taxpolicy.config import get_config
from taxpolicy.model import build_model
from taxpolicy.policy import ModelPredictor, OraclePredictor, PolicyConfig, TaxPolicy, make_env


class TimedPredictor:
    def __init__(self, inner: Any) -> None:
        self.inner, self.n_phases, self.use_rgb = inner, inner.n_phases, inner.use_rgb
        self.times: list[float] = []

    def __call__(self, clouds: dict, phase_index: int, obs: dict) -> Any:
        t = time.perf_counter()
        out = self.inner(clouds, phase_index, obs)
        self.times.append(time.perf_counter() - t)
        return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--task", default="reach_target")
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--config", default="cpu")
    p.add_argument("--image-size", type=int, default=64)
    p.add_argument("--attempts", type=int, default=20)
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    policy_cfg = PolicyConfig(image_size=args.image_size, max_attempts=args.attempts)
    env = make_env(args.task, policy_cfg)
    cfg = get_config(args.config)
    cfg.model.n_phases = len(env.phases)
    torch.manual_seed(0)
    model = build_model(cfg.model).eval()
    seeds = [1_000_000 + i for i in range(args.episodes)]
    for name, pred in (("untrained model", TimedPredictor(ModelPredictor(model))), ("oracle", None)):
        predictor = pred or OraclePredictor(len(env.phases))
        policy = TaxPolicy(predictor, policy_cfg)
        t0 = time.perf_counter()
        results = [policy.rollout(env, s) for s in seeds]
        wall = time.perf_counter() - t0
        steps = sum(r.steps for r in results)
        rate = 60 * len(seeds) / wall
        line = f"{name:16s} {args.task}: {len(seeds)} episodes in {wall:.1f} s = {rate:.1f} episodes/min"
        line += f", {steps} env steps, {sum(r.success for r in results)} successes"
        print(line)
        if pred is not None:
            ms = [1000 * t for t in pred.times[1:]]
            print(
                f"{'':16s} inference ({cfg.name} config, {cfg.model.n_points} points, extraction excluded): "
                f"median {statistics.median(ms):.1f} ms, mean {statistics.mean(ms):.1f} ms "
                f"over {len(ms)} steps"
            )


if __name__ == "__main__":
    main()

"""One TAX-Pose prediction at batch 1: its latency and where torch spends it.

Usage: python training/benchmarks/inference_profile.py [--task pick_and_lift] [--config cpu]
[--emb-dims D] [--heads H] [--ff-dims F] [--no-rgb] [--threads 1] [--malloc retain] [--repeats 100]
[--seed 0]. The observation is the first one a rollout asks the model about (scene seed 1,000,000);
the weights are untrained, which costs the same as trained; the widths default to the preset's.
Prints the median latency of ``ModelPredictor`` (extraction of the clouds excluded, their preparation
included) and of the model alone (the clouds' kNN graphs and the forward pass), each with the model
traced (the default) and eager, the two alternated, the page faults per prediction, the CPU, the
forward pass's matrix-product FLOPs (``torch.utils.flop_counter``) and the rate the traced model
reaches on them, the time these widths cannot go below on this CPU (``lower_bound``), and torch's
operator table over ten traced predictions. Read that table's shares as torch's attribution: it
puts 390-650 us on the encoder's 256 x 128 ``index_select`` inside the model, a call that takes
45 us alone, and keeping its output in cache changed nothing (docs/performance.md).
``--malloc default`` leaves glibc's thresholds as they are instead of
``taxpolicy.runtime.retain_freed_memory`` (what the predicting ``taxpolicy`` commands set).
"""

from __future__ import annotations

import argparse
import resource
import statistics
import time
from collections.abc import Callable
from typing import Any

import torch
from torch.profiler import ProfilerActivity, profile
from torch.utils.flop_counter import FlopCounterMode

from taxpolicy.config import Config, add_model_size_arguments, get_config, with_model_sizes
from taxpolicy.model import build_model
from taxpolicy.policy import ModelPredictor, PolicyConfig, TaxPolicy, make_env
from taxpolicy.runtime import cpu_model, retain_freed_memory


class FirstCall:
    """Passes predictions through and keeps the first call's arguments."""

    def __init__(self, inner: ModelPredictor) -> None:
        self.inner, self.n_phases, self.use_rgb = inner, inner.n_phases, inner.use_rgb
        self.first: tuple[Any, ...] | None = None

    def __call__(self, clouds: dict, phase_index: int, obs: dict) -> Any:
        if self.first is None:
            self.first = (clouds, phase_index, obs)
        return self.inner(clouds, phase_index, obs)


def alternated(calls: dict[str, Callable[[], Any]], repeats: int) -> dict[str, list[float]]:
    """Milliseconds per call of each, in rounds of 10 (after 3 untimed) taken in turn, so that a
    drifting machine load weighs on all alike."""
    times: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(max(1, repeats // 10)):
        for name, call in calls.items():
            for _ in range(3):
                call()
            for _ in range(10):
                t = time.perf_counter()
                call()
                times[name].append(1000 * (time.perf_counter() - t))
    return times


def median_s(call: Callable[[], Any], repeats: int = 200) -> float:
    return statistics.median(alternated({"call": call}, repeats)["call"]) / 1000


def matmul_gflop(model: torch.nn.Module, inputs: dict) -> float:
    """The matrix-product GFLOP of one forward pass on ``inputs``."""
    with FlopCounterMode(display=False) as flops, torch.inference_mode():
        model(**inputs)
    return flops.get_total_flops() / 1e9


def lower_bound(cfg: Config, predictor: ModelPredictor, inputs: dict, gflop: float) -> str:
    """What these widths cannot go below on this core: the forward pass's matrix products at the
    rate of one Linear of the model's usual shape, the attentions' softmax exponentials at
    ``torch.exp``'s rate, and what a 16-point prediction's model spends besides its own products
    and exponentials (mostly the per-operator cost, which does not shrink with the points)."""
    m = cfg.model
    n, d = m.n_points, m.emb_dims
    a, w, b = torch.randn(n, d), torch.randn(d, d), torch.randn(d)
    rate = 2 * n * d * d / median_s(lambda: torch.addmm(b, a, w)) / 1e9
    scores = torch.randn(m.n_heads, n, n)
    exp_ns = median_s(lambda: torch.exp(scores)) / scores.numel() * 1e9

    def exps_ms(points: int) -> float:
        # Each of the two cross transformers has per block an encoder self-attention, a decoder
        # self-attention and a cross-attention, each over points x points scores per head.
        return 2 * 3 * m.n_blocks * m.n_heads * points * points * exp_ns / 1e6

    few = {k: t[:, :16] if t.dim() == 3 else t for k, t in inputs.items() if not k.endswith("_graph")}
    few = predictor.cloud.with_graphs(few)
    rest_ms = 1e3 * median_s(lambda: predictor.cloud.world_pose(few), 100)
    rest_ms -= matmul_gflop(predictor.cloud.model, few) / rate * 1e3 + exps_ms(16)
    products_ms = gflop / rate * 1e3
    return (
        f"bound at these widths: the products {products_ms:.1f} ms at {rate:.0f} GFLOP/s (one "
        f"{n} x {d} x {d} Linear), the softmax exponentials {exps_ms(n):.1f} ms at {exp_ns:.2f} ns, "
        f"the rest of a 16-point prediction's model {rest_ms:.1f} ms: "
        f"{products_ms + exps_ms(n) + rest_ms:.1f} ms"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="pick_and_lift")
    p.add_argument("--config", default="cpu")
    add_model_size_arguments(p)
    p.add_argument("--rgb", action=argparse.BooleanOptionalAction, default=True, help="RGB fusion (ours)")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--malloc", choices=("retain", "default"), default="retain")
    p.add_argument("--repeats", type=int, default=100, help="predictions per form")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    if args.malloc == "retain" and not retain_freed_memory():
        print("this C library has no mallopt: its defaults stay")
    policy_cfg = PolicyConfig(image_size=128, max_attempts=1)
    env = make_env(args.task, policy_cfg)
    cfg = with_model_sizes(get_config(args.config), args.emb_dims, args.heads, args.ff_dims)
    cfg.model.n_phases = len(env.phases)
    cfg.model.use_rgb = args.rgb
    torch.manual_seed(args.seed)
    model = build_model(cfg.model).eval()
    predictor = ModelPredictor(model)
    probe = FirstCall(predictor)
    TaxPolicy(probe, policy_cfg).rollout(env, 1_000_000)
    assert probe.first is not None, "the rollout asked the model nothing"
    eager = ModelPredictor(model, trace=False)
    clouds, k, _ = probe.first
    inputs = predictor.cloud.model_inputs(
        clouds["action_points"],
        clouds["anchor_points"],
        k,
        clouds.get("action_rgb"),
        clouds.get("anchor_rgb"),
        (clouds.get("action_labels"), clouds.get("anchor_labels")),
    )
    times = alternated(
        {
            "traced": lambda: predictor(*probe.first),
            "eager": lambda: eager(*probe.first),
            # The model's share of a prediction: the clouds' kNN graphs, then the forward pass.
            "traced model": lambda: predictor.cloud.world_pose(predictor.cloud.with_graphs(inputs)),
            "eager model": lambda: eager.cloud.world_pose(eager.cloud.with_graphs(inputs)),
        },
        args.repeats,
    )
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(10):
        predictor(*probe.first)
    faults = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults) / 10
    # The matrix products of one forward pass (what bounds it: docs/performance.md, 2026-12-23).
    gflop = matmul_gflop(model, inputs)
    medians = ", ".join(f"{statistics.median(v):.1f} ms {k}" for k, v in times.items())
    print(
        f"{args.task}, {cfg.name} config ({cfg.model.n_points} points, emb {cfg.model.emb_dims}, "
        f"{cfg.model.n_heads} heads, FFN {cfg.model.ff_dims}, rgb={cfg.model.use_rgb}), "
        f"{args.threads} thread(s), malloc {args.malloc}, median over {len(times['traced'])} each: "
        f"{medians}; {faults:.0f} page faults per traced prediction"
    )
    traced_s = statistics.median(times["traced model"]) / 1000
    print(
        f"{cpu_model()}: {gflop:.3f} GFLOP of matrix products per forward pass, "
        f"{gflop / traced_s:.0f} GFLOP/s over the traced model's median"
    )
    if cfg.model.arch == "taxpose":
        print(lower_bound(cfg, predictor, inputs, gflop))
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(10):
            predictor(*probe.first)
    print(prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=15))


if __name__ == "__main__":
    main()

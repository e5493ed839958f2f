"""Latency of candidate model widths: one prediction's traced model and kNN graphs, untrained weights,
the same random 256 + 256-point clouds (RGB and shape channels), one thread, the candidates alternated
in rounds of ten (``inference_profile.alternated``) so that a drifting machine weighs on all alike.

Usage, from the repository root in the project's venv:
    python docs/results/ten_tasks_small/latency_sweep.py [REPEATS]
"""

import statistics
import sys
from pathlib import Path

import numpy as np
import torch

from taxpolicy.config import get_config, with_model_sizes
from taxpolicy.model import build_model
from taxpolicy.predictor import CloudPredictor
from taxpolicy.runtime import retain_freed_memory

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "training" / "benchmarks"))
from inference_profile import alternated  # noqa: E402

# (emb_dims, heads, ff_dims, n_points)
CANDIDATES = {
    "128/4/256 (preset)": (128, 4, 256, 256),
    "96/2/192": (96, 2, 192, 256),
    "96/3/192": (96, 3, 192, 256),
    "96/4/192": (96, 4, 192, 256),
    "128/2/256": (128, 2, 256, 256),
    "128/4/128": (128, 4, 128, 256),
    "128/4/256, 192 points": (128, 4, 256, 192),
}


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 150
    torch.set_num_threads(1)
    retain_freed_memory()
    rng = np.random.default_rng(0)
    points = rng.normal(size=(600, 3)).astype(np.float32) * 0.1
    rgb = rng.integers(0, 255, size=(600, 3)).astype(np.uint8)
    labels = np.zeros(600, np.int32)
    calls = {}
    for name, (emb, heads, ff, n) in CANDIDATES.items():
        cfg = with_model_sizes(get_config("cpu"), emb, heads, ff)
        cfg.model.n_phases, cfg.model.use_rgb, cfg.model.n_points = 3, True, n
        torch.manual_seed(0)
        predictor = CloudPredictor(build_model(cfg.model).eval())
        inputs = predictor.model_inputs(points, points + 0.3, 1, rgb, rgb, (labels, labels))
        calls[name] = lambda p=predictor, x=inputs: p.world_pose(p.with_graphs(x))
    times = alternated(calls, repeats)
    for name, ms in times.items():
        print(f"{name:24s} {statistics.median(ms):6.2f} ms")


if __name__ == "__main__":
    main()

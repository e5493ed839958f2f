"""``taxpolicy quickstart``: the main job on a fresh install, demos -> train -> evaluate on one task.

It records a few expert demos of the default task, trains the ``cpu`` TAX-Pose configuration briefly,
evaluates the full TAX-Policy on unseen scenes, prints the results table, writes a bar chart and one
rollout MCAP, and says how to look at them. Outputs in ``DIR``:

* ``results.json``: the evaluation (``taxpolicy eval`` format: success rate, 95% Wilson CI, failures);
* ``table.md`` and ``success.png``: the benchmark table (published rows beside ours) and chart;
* ``rollout.mcap``: the first evaluation episode (``taxsim info``, ``taxsim replay``, Foxglove);
* ``bench/``: demos, the training run and the raw evaluation, reused when the command is re-run.
"""

from __future__ import annotations

import argparse
import shutil
import time
from pathlib import Path

from taxpolicy.bench import OURS, VARIANTS, markdown_tables, run_bench
from taxpolicy.evaluate import evaluate_checkpoint, format_summary, write_json
from taxpolicy.runtime import configure_cpu

DEFAULT_TASK = "reach_target"


def quickstart(
    out: str | Path = "quickstart",
    task: str = DEFAULT_TASK,
    demos: int = 20,
    steps: int = 600,
    episodes: int = 50,
    seed: int = 0,
    image_size: int = 64,
    jobs: int = 1,
    config: str = "cpu",
) -> dict:
    """Run the quickstart; returns the evaluation results (also in ``out/results.json``)."""
    out = Path(out)
    t0 = time.perf_counter()
    res = run_bench(out / "bench", [task], [OURS], demos, episodes, config, steps, seed, image_size, jobs)
    bench_dir = out / "bench"
    ev_path = bench_dir / task / "eval" / f"{OURS}.json"
    shutil.copyfile(ev_path, out / "results.json")
    shutil.copyfile(bench_dir / "table.md", out / "table.md")
    if (bench_dir / "success.png").exists():
        shutil.copyfile(bench_dir / "success.png", out / "success.png")
    run_dir = bench_dir / task / "runs" / VARIANTS[OURS].run
    logs = out / "rollouts"
    evaluate_checkpoint(
        task, run_dir, 1, seed, VARIANTS[OURS].policy(image_size), 1, logs, bench_dir / task / "demos"
    )
    rollout = out / "rollout.mcap"
    shutil.copyfile(next(logs.glob("*.mcap")), rollout)
    shutil.rmtree(logs)
    import json

    results = json.loads((out / "results.json").read_text())
    print()
    print(markdown_tables(res))
    print(format_summary(results))
    print(f"\nquickstart finished in {time.perf_counter() - t0:.0f} s. Outputs in {out}/:")
    print(f"  results.json   evaluation ({results['episodes']} unseen scenes, seeds {results['seeds']})")
    print("  table.md       Table 1/2 layout with the published numbers beside ours")
    print("  success.png    bar chart with 95% Wilson intervals")
    print("  rollout.mcap   one policy rollout. Look at it with:")
    print(f"                   taxsim info {rollout}")
    print(f"                   taxsim replay {rollout}")
    print("                 or open it in Foxglove Studio (File > Open local file).")
    print(f"  demos:         {bench_dir / task / 'demos'} (same format, same viewers)")
    write_json(out / "quickstart.json", {"wall_s": time.perf_counter() - t0, "task": task})
    return results


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "quickstart",
        help="the main job: a few demos, brief training, evaluation, table, plot and a rollout log",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--out", default="quickstart", help="output directory (default ./quickstart)")
    p.add_argument("--task", default=DEFAULT_TASK)
    p.add_argument("--demos", type=int, default=20)
    p.add_argument("--steps", type=int, default=600, help="training steps of the cpu config")
    p.add_argument("--episodes", type=int, default=50, help="evaluation episodes")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--image-size", type=int, default=64)
    p.add_argument("--jobs", type=int, default=1, help="processes for demos and evaluation (0: all cores)")
    p.add_argument("--config", default="cpu", choices=["cpu", "paper"])
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.set_defaults(func=_cmd)


def _cmd(args: argparse.Namespace) -> int:
    configure_cpu(args.threads)
    quickstart(
        args.out,
        args.task,
        args.demos,
        args.steps,
        args.episodes,
        args.seed,
        args.image_size,
        args.jobs,
        args.config,
    )
    return 0

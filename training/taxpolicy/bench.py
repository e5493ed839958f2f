"""``taxpolicy bench``: demos -> train -> eval per task and variant, then the paper's tables.

Variants (``VARIANTS``; Table 2 rows are cumulative like the paper's):

==============  ===========================================================================
basic           TAX-Pose without RGB, no action repeat, no wrist camera
rgb             + RGB fusion
repeat          + action repeat (5 mm / 1 degree, at most 10)
wrist           + wrist camera = the full TAX-Policy ("ours" in Table 1)
gripper_only    the full policy with the gripper alone as the action cloud
baseline        gripper-centric baseline (direct next-TCP-pose regression), full execution
oracle          no model: the expert's waypoints of each scene through the full execution (the ceiling)
==============  ===========================================================================

Every variant keeps the 20 attempts per phase with 1 cm jitter. Variants that share demos and a
model share the training run (basic/rgb/repeat differ only in how they are executed).

Results folder ``OUT``::

    OUT/<task>/demos/            all five cameras (pytax.generate_demos), seeds S.. (< 1_000_000)
    OUT/<task>/demos_nowrist/    the same scenes recorded without the wrist camera
    OUT/<task>/runs/<run>/       checkpoint.pt, config.json, metrics.csv, done.json
    OUT/<task>/eval/<variant>.json   the ``taxpolicy eval`` format
    OUT/results.json, OUT/table.md, OUT/success.png

Resuming: a demo set with its ``done.json``, a run with its ``done.json`` and an evaluation JSON with the
same episodes/seed are reused, so re-running the command only does what is missing.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from taxpolicy.config import Config, add_model_size_arguments, get_config, with_model_sizes
from taxpolicy.evaluate import DEMO_SEED_END, evaluate_checkpoint, format_summary, write_json
from taxpolicy.policy import PolicyConfig
from taxpolicy.progress import Progress
from taxpolicy.runtime import configure_cpu

TASK_ORDER = [
    "pick_and_lift",
    "pick_up_cup",
    "push_button",
    "put_knife_on_chopping_board",
    "put_money_in_safe",
    "reach_target",
    "slide_block_to_target",
    "stack_wine",
    "take_money_out_safe",
    "take_umbrella_out_of_umbrella_stand",
]

# Published success rates (%), RLBench on CoppeliaSim, from the TAX-Policy paper
# (/work/shared/reference/tax-policy-paper.txt): Table 1 (HiveFormer, PolarNet, InstructRL, TAX-Policy)
# and Table 2 (ablations; None = the paper's "-", an invalidated run). Order: overall, then TASK_ORDER.
PUBLISHED_TABLE1 = {
    "HiveFormer": [88.4, 92.2, 77.1, 99.6, 69.7, 96.2, 100.0, 95.4, 81.9, 82.1, 90.1],
    "PolarNet": [92.1, 96.7, 91.9, 99.9, 82.5, 96.1, 99.9, 93.5, 94.1, 68.6, 97.5],
    "InstructRL": [93.8, 97.8, 84.5, 99.5, 84.5, 98.7, 100.0, 97.5, 93.2, 89.8, 92.94],
    "TAX-Policy": [96.7, 94.0, 94.6, 95.8, 97.6, 96.8, 97.0, 98.6, 97.6, 95.4, 99.4],
}
PUBLISHED_TABLE2 = {
    "Basic TAXPolicy": [47.0, None, 3.0, 88.0, 92.0, None, 9.0, 0.0, 61.0, None, 78.0],
    "+ RGB": [62.0, 13.0, 33.0, 49.0, 80.0, None, 10.0, 76.0, 53.0, None, 95.0],
    "+ repeat-action": [70.0, 24.0, 59.0, 38.0, 87.0, None, 100.0, 93.0, 61.0, None, 100.0],
    "+ wrist cam": [95.0, 86.0, 97.0, None, 95.0, 96.0, 96.0, 95.0, None, 97.0, 99.0],
    "Gripper-only": [81.1, 4.0, 94.0, 90.0, 100.0, 99.0, 53.0, 96.0, 89.0, 88.0, 98.0],
}


@dataclasses.dataclass(frozen=True)
class Variant:
    name: str
    label: str
    run: str  # training run id (shared between variants)
    wrist: bool
    rgb: bool
    repeat: bool
    gripper_only: bool = False
    arch: str = "taxpose"

    def policy(self, image_size: int) -> PolicyConfig:
        return PolicyConfig(
            action_repeat=self.repeat,
            wrist_camera=self.wrist,
            gripper_only=self.gripper_only,
            image_size=image_size,
        )


VARIANTS = {
    v.name: v
    for v in [
        Variant("basic", "Basic TAX-Policy", "taxpose_nowrist", wrist=False, rgb=False, repeat=False),
        Variant("rgb", "+ RGB", "taxpose_rgb_nowrist", wrist=False, rgb=True, repeat=False),
        Variant("repeat", "+ repeat-action", "taxpose_rgb_nowrist", wrist=False, rgb=True, repeat=True),
        Variant(
            "wrist", "+ wrist cam (= TAX-Policy, ours)", "taxpose_rgb", wrist=True, rgb=True, repeat=True
        ),
        Variant(
            "gripper_only", "Gripper-only action", "taxpose_rgb_gripper", True, True, True, gripper_only=True
        ),
        Variant("baseline", "Gripper-centric baseline", "baseline", True, False, True, arch="baseline"),
        Variant("oracle", "Oracle ceiling (expert waypoints)", "", True, False, True, arch="oracle"),
    ]
}
OURS = "wrist"
TABLE2 = ["basic", "rgb", "repeat", "wrist", "gripper_only"]


# ----------------------------------------------------------------------------- stages


def generate_demo_set(
    task: str, n: int, seed: int, out_dir: Path, image_size: int, wrist: bool, jobs: int = 0
) -> list[str]:
    """``n`` successful expert demos from scene seeds seed, seed+1, ... (all below 1_000_000), with
    or without the wrist camera (the policy's camera set)."""
    import pytax

    out_dir.mkdir(parents=True, exist_ok=True)
    bar = Progress(n, f"demos {task}", "demos")

    def written(k: int) -> None:
        # Worker threads report their counts in any order.
        if k > bar.n:
            bar.update(k - bar.n)

    cameras = None if wrist else PolicyConfig(wrist_camera=False).cameras
    kwargs = {"image_size": image_size, "jobs": jobs, "progress": written, "cameras": cameras}
    paths = list(pytax.generate_demos(task, n, seed, str(out_dir), **kwargs))
    bar.close()
    if any(int(Path(p).stem.rsplit("seed", 1)[-1]) >= DEMO_SEED_END for p in paths):
        raise RuntimeError("demo seeds must stay below 1_000_000 (the evaluation seeds)")
    return paths


def train_run(
    task: str,
    demo_dir: Path,
    run_dir: Path,
    config: Config,
    variant: Variant,
    steps: int | None,
    seed: int,
    restarts: int = 1,
) -> dict[str, Any]:
    """Train one model of ``variant`` on ``demo_dir`` into ``run_dir`` (the best of ``restarts``
    seeds by validation error); returns validation metrics."""
    from taxpolicy.data import load_demos, read_demo_samples, split_by_demo
    from taxpolicy.restarts import train_restarts

    cfg = Config.from_dict(config.to_dict())
    cfg.task = task
    cfg.model.arch = variant.arch
    cfg.model.use_rgb = variant.rgb
    cfg.train.seed = seed
    reader, cache_dir = read_demo_samples, demo_dir / ".cache"
    if variant.gripper_only:
        reader = functools.partial(read_demo_samples, gripper_only=True)
        cache_dir = demo_dir / ".cache_gripper_only"
    arrays, _ = load_demos(demo_dir, cfg.data, cache_dir, reader)
    tr, va = split_by_demo(arrays, cfg.data.val_fraction)
    result = train_restarts(
        cfg, tr, va if len(va["phase_index"]) else None, run_dir, restarts=restarts, steps=steps
    )
    return {"step": result.step, **result.val}


def _read_json(path: Path) -> Any:
    return json.loads(path.read_text()) if path.exists() else None


def run_bench(
    out: str | Path,
    tasks: Sequence[str] = ("reach_target", "pick_and_lift"),
    variants: Sequence[str] = tuple(VARIANTS),
    demos: int = 100,
    episodes: int = 500,
    config: str | Config = "cpu",
    steps: int | None = None,
    seed: int = 0,
    image_size: int = 128,
    jobs: int = 1,
    restarts: int = 1,
    report_only: bool = False,
    log: Callable[[str], None] = print,
    trainer: Callable[..., dict[str, Any]] = train_run,
    demo_generator: Callable[..., list[str]] = generate_demo_set,
) -> dict[str, Any]:
    """Run (or resume) the benchmark; returns the ``results.json`` dict. ``report_only``
    runs nothing: the tables cover the evaluations the folder holds with these episodes and seed
    (for runs made by several invocations, e.g. with different ``restarts``). ``trainer`` and
    ``demo_generator`` are injectable for tests."""
    out = Path(out)
    cfg = get_config(config) if isinstance(config, str) else config
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        raise ValueError(f"unknown variants {unknown}; choose from {list(VARIANTS)}")
    work = {"demos": 0, "train": 0, "eval": 0}
    results: dict[str, Any] = {
        "config": cfg.name,
        "widths": {
            "emb_dims": cfg.model.emb_dims,
            "n_heads": cfg.model.n_heads,
            "ff_dims": cfg.model.ff_dims,
        },
        "steps": steps or cfg.train.steps,
        "demos": demos,
        "episodes": episodes,
        "seed": seed,
        "tasks": {},
    }
    for task in tasks:
        tdir = out / task
        task_res: dict[str, Any] = {}
        for vname in variants:
            v = VARIANTS[vname]
            ddir = tdir / ("demos" if v.wrist else "demos_nowrist")
            want = {"task": task, "demos": demos, "seed": seed, "image_size": image_size}
            if not report_only and _read_json(ddir / "done.json") != want:
                log(f"[{task}] generating {demos} demos -> {ddir}")
                t0 = time.perf_counter()
                demo_generator(task, demos, seed, ddir, image_size, v.wrist, jobs)
                write_json(ddir / "done.json", want)
                work["demos"] += 1
                log(f"[{task}]   {time.perf_counter() - t0:.1f} s")
            rdir: Path | None = tdir / "runs" / v.run if v.run else None
            spec = {"config": cfg.to_dict(), "steps": steps, "seed": seed, "demos": want}
            if restarts != 1 and v.run:
                spec["restarts"] = restarts  # absent for one, as in runs made before restarts
            want_run = json.loads(json.dumps(spec))
            done = (_read_json(rdir / "done.json") if rdir else None) or {}
            stale = not done or done.get("spec") != want_run or not (rdir / "checkpoint.pt").exists()
            if rdir and stale and not report_only:
                log(f"[{task}] training {v.run} ({cfg.name}, {steps or cfg.train.steps} steps) -> {rdir}")
                t0 = time.perf_counter()
                val = trainer(task, ddir, rdir, cfg, v, steps, seed, restarts)
                write_json(
                    rdir / "done.json", {"spec": want_run, "val": val, "train_s": time.perf_counter() - t0}
                )
                work["train"] += 1
                done = _read_json(rdir / "done.json")
            epath = tdir / "eval" / f"{vname}.json"
            ev = _read_json(epath)
            policy = v.policy(image_size)
            if report_only and (not ev or ev.get("episodes") != episodes or ev.get("seed") != seed):
                continue
            if not report_only and (
                not ev
                or ev.get("episodes") != episodes
                or ev.get("seed") != seed
                or ev.get("policy") != json.loads(json.dumps(policy.to_dict()))
            ):
                log(f"[{task}] evaluating {vname} on {episodes} episodes")
                ev, timing = evaluate_checkpoint(task, rdir, episodes, seed, policy, jobs, demos=ddir)
                write_json(epath, ev)
                write_json(epath.with_suffix(".timing.json"), timing)
                work["eval"] += 1
                log(format_summary(ev))
            timing = _read_json(epath.with_suffix(".timing.json")) or {}
            task_res[vname] = {
                k: ev[k] for k in ("successes", "episodes", "success_rate", "ci95", "per_phase_failures")
            }
            task_res[vname]["train_s"] = done.get("train_s")
            task_res[vname]["val"] = done.get("val")
            task_res[vname]["eval_s"] = timing.get("wall_s")
        if task_res:
            results["tasks"][task] = task_res
    results["work_done"] = work
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "results.json", {k: v for k, v in results.items() if k != "work_done"})
    (out / "table.md").write_text(markdown_tables(results))
    try:
        plot(results, out / "success.png")
    except ImportError:
        log("matplotlib is not installed: no success.png")
    return results


# ----------------------------------------------------------------------------- reporting


def _short(task: str) -> str:
    return task if len(task) <= 22 else task[:15] + "..."


def _cell(r: dict[str, Any] | None) -> str:
    if not r:
        return "-"
    lo, hi = r["ci95"]
    return f"{100 * r['success_rate']:.1f}% ({100 * lo:.0f}-{100 * hi:.0f})"


def _pub(v: float | None) -> str:
    return "-" if v is None else f"{v:.1f}%"


def _ours_row(results: dict[str, Any], vname: str, label: str) -> str:
    per_task = [results["tasks"].get(t, {}).get(vname) for t in TASK_ORDER]
    rates = [r["success_rate"] for r in per_task if r]
    mean = f"{100 * sum(rates) / len(rates):.1f}%" if rates else "-"
    return "| " + " | ".join([label, mean] + [_cell(r) for r in per_task]) + " |"


def markdown_tables(results: dict[str, Any]) -> str:
    head = "| Method | Overall (mean) | " + " | ".join(_short(t) for t in TASK_ORDER) + " |"
    sep = "|" + "---|" * (len(TASK_ORDER) + 2)
    ran = {v for t in results["tasks"].values() for v in t}
    w = results.get("widths")  # absent from results written before the width options
    widths = f"emb {w['emb_dims']}, {w['n_heads']} heads, FFN {w['ff_dims']}, " if w else ""
    lines = [
        f"# Results ({results['config']} config, {widths}{results.get('steps', '?')} training steps, "
        f"{results['demos']} demos, {results['episodes']} episodes)",
        "",
        "Rows marked *published* are the numbers reported in the TAX-Policy paper (RLBench on CoppeliaSim,",
        "a different simulator); rows marked *taxsim* are ours, measured here. Our cells: success rate",
        "(95% Wilson interval); the overall mean is over the tasks run.",
        "",
        "## Table 1",
        "",
        head,
        sep,
    ]
    for name, vals in PUBLISHED_TABLE1.items():
        lines.append("| " + " | ".join([f"{name} (published)"] + [_pub(v) for v in vals]) + " |")
    for vname, label in (
        (OURS, "TAX-Policy (ours, taxsim)"),
        ("baseline", "Gripper-centric baseline (taxsim)"),
        ("oracle", "Oracle ceiling: expert waypoints, same execution (taxsim)"),
    ):
        if vname in ran:
            lines.append(_ours_row(results, vname, label))
    lines += ["", "## Table 2 (ablations)", "", head, sep]
    for name, vals in PUBLISHED_TABLE2.items():
        lines.append("| " + " | ".join([f"{name} (published)"] + [_pub(v) for v in vals]) + " |")
    for vname in TABLE2:
        if vname in ran:
            lines.append(_ours_row(results, vname, f"{VARIANTS[vname].label} (taxsim)"))
    return "\n".join(lines) + "\n"


def plot(results: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    tasks = [t for t in TASK_ORDER if t in results["tasks"]] + [
        t for t in results["tasks"] if t not in TASK_ORDER
    ]
    vnames = [v for v in VARIANTS if any(v in results["tasks"][t] for t in tasks)]
    fig, ax = plt.subplots(figsize=(max(6, 1.8 * len(tasks) + 2), 4))
    width = 0.8 / (len(vnames) + 1)
    x = np.arange(len(tasks))
    pub = dict(zip(TASK_ORDER, PUBLISHED_TABLE1["TAX-Policy"][1:], strict=True))
    ax.bar(
        x,
        [pub.get(t, 0) for t in tasks],
        width,
        color="lightgray",
        hatch="//",
        label="TAX-Policy (published)",
    )
    for i, v in enumerate(vnames, start=1):
        rs = [results["tasks"][t].get(v) for t in tasks]
        rate = np.array([100 * r["success_rate"] if r else 0.0 for r in rs])
        lo = np.array([100 * r["ci95"][0] if r else 0.0 for r in rs])
        hi = np.array([100 * r["ci95"][1] if r else 0.0 for r in rs])
        ax.bar(x + i * width, rate, width, yerr=[rate - lo, hi - rate], capsize=2, label=VARIANTS[v].label)
    ax.set_xticks(x + width * len(vnames) / 2, [_short(t) for t in tasks])
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(0, 105)
    ax.set_title(f"TAX-Policy on taxsim ({results['episodes']} episodes per bar, 95% Wilson CI)")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ----------------------------------------------------------------------------- CLI


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bench",
        help="demos -> train -> eval for tasks and ablation variants; tables, JSON and a bar chart",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--tasks", nargs="+", default=["reach_target", "pick_and_lift"], help="or 'all'")
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    p.add_argument("--demos", type=int, default=100)
    p.add_argument("--episodes", type=int, default=500)
    p.add_argument("--config", default="cpu", choices=["cpu", "paper"])
    p.add_argument("--steps", type=int, default=None, help="training steps (default: the preset's)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--image-size", type=int, default=128)
    add_model_size_arguments(p)
    p.add_argument("--jobs", type=int, default=1, help="processes for demos and evaluation (0: all cores)")
    p.add_argument("--out", default="bench_results", help="results folder (resumed when it exists)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument(
        "--restarts",
        type=int,
        default=1,
        help="train this many seeds per run and keep the lowest validation error (taxpolicy.restarts)",
    )
    p.add_argument(
        "--report-only",
        action="store_true",
        help="run nothing; write the tables from the evaluations OUT holds with these episodes and seed",
    )
    p.set_defaults(func=_cmd)


def _cmd(args: argparse.Namespace) -> int:
    configure_cpu(args.threads)
    import pytax

    tasks = list(pytax.tasks()) if args.tasks == ["all"] else args.tasks
    res = run_bench(
        args.out,
        tasks,
        args.variants,
        args.demos,
        args.episodes,
        with_model_sizes(get_config(args.config), args.emb_dims, args.heads, args.ff_dims),
        args.steps,
        args.seed,
        args.image_size,
        args.jobs,
        args.restarts,
        args.report_only,
    )
    print(markdown_tables(res))
    w = res["work_done"]
    print(f"work done: {w['demos']} demo sets, {w['train']} trainings, {w['eval']} evaluations -> {args.out}")
    return 0

"""Policy evaluation and the ``taxpolicy eval`` sub-command.

Seeds. Demonstrations use scene seeds in ``[0, 1_000_000)`` (``taxpolicy bench``/``quickstart``
generate demos from seed S, S+1, ...); evaluation episode i with ``--seed S`` uses scene seed
``1_000_000 + S + i``, so evaluation scenes never overlap demonstrations.

``results.json`` holds: task, checkpoint, episodes, successes, success_rate, ci95 (95% Wilson
interval [low, high]), seed, seeds [first, last], policy (the PolicyConfig), per_phase_failures
({phase: {reason: rollouts ending there for that reason}}), attempt_failures ({phase: {reason:
failed attempts}}, including those a retry recovered from), mean_attempts per phase and the per-episode
records. It holds no timings, so the same command writes the same file; they go to
``<out>.timing.json`` (wall time, episodes/min, prediction ms per step, ``rss_mb``). ``--log-dir``
writes one MCAP log per rollout (``episode_<seed>.mcap``, the demo format: ``taxsim info``,
``taxsim replay``, Foxglove).

``--oracle`` evaluates without a model: each phase's target is the expert's waypoint for the scene,
run through the same policy loop, planner and heuristics, so its success rate is the ceiling that
execution allows and a learned policy's shortfall below it is prediction error. ``--oracle-phases K``
with a checkpoint gives only phases K to the oracle: what perfect predictions of those phases would
gain, so the phases whose error costs success can be found. Progress goes to
stderr (a bar on a terminal, a line every 30 s otherwise), with the resident set every 100 episodes.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from taxpolicy.policy import (
    REASONS,
    ModelPredictor,
    OraclePredictor,
    PhaseOraclePredictor,
    PolicyConfig,
    Predictor,
    RolloutResult,
    TaxPolicy,
    auxiliary_from_episode,
    make_env,
)
from taxpolicy.progress import Progress
from taxpolicy.runtime import configure_cpu

DEMO_SEED_END = 1_000_000
EVAL_SEED_BASE = 1_000_000


def eval_seeds(episodes: int, seed: int = 0) -> list[int]:
    """Scene seeds of an evaluation: ``1_000_000 + seed + i``."""
    if seed < 0:
        raise ValueError("the evaluation seed must be >= 0")
    return [EVAL_SEED_BASE + seed + i for i in range(episodes)]


def wilson_ci(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95% Wilson score interval of a binomial proportion."""
    if n <= 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # The interval holds p; at p = 0 or 1 rounding would put the bound a hair inside it (200 of
    # 200 gave 0.9999999999999999, and a negative error bar in the bench's plot).
    return (min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half)))


def summarize(
    task: str,
    results: Sequence[RolloutResult],
    phases: Sequence[dict],
    config: PolicyConfig,
    seed: int,
    checkpoint: str | None = None,
) -> dict[str, Any]:
    names = [p["name"] for p in phases]
    per_phase = {n: dict.fromkeys(REASONS, 0) for n in names}
    attempts = {n: dict.fromkeys(REASONS, 0) for n in names}
    for r in results:
        if not r.success and r.failure_phase is not None:
            per_phase[names[r.failure_phase]][r.failure_reason] += 1
        for f in r.attempt_failures:
            attempts[names[f["phase"]]][f["reason"]] += 1
    n = len(results)
    k = sum(r.success for r in results)
    lo, hi = wilson_ci(k, n)
    mean_attempts = {}
    for i, name in enumerate(names):
        tried = [r.attempts[i] for r in results if len(r.attempts) > i]
        mean_attempts[name] = round(sum(tried) / len(tried), 4) if tried else 0.0
    return {
        "task": task,
        "checkpoint": checkpoint,
        "episodes": n,
        "successes": k,
        "success_rate": k / n if n else 0.0,
        "ci95": [lo, hi],
        "seed": seed,
        "seeds": [results[0].seed, results[-1].seed] if results else [],
        "policy": config.to_dict(),
        "phases": names,
        "per_phase_failures": per_phase,
        "attempt_failures": attempts,
        "mean_attempts": mean_attempts,
        # Rollouts that started over after a lift left the object behind, and how many then won.
        "regrasped": {
            "episodes": sum(r.regrasps > 0 for r in results),
            "successes": sum(r.regrasps > 0 and r.success for r in results),
        },
        "records": [
            {
                "seed": r.seed,
                "success": r.success,
                "phases_completed": r.phases_completed,
                "failure_phase": r.failure_phase_name,
                "failure_reason": r.failure_reason,
                "failure_detail": r.failure_detail,
                "attempts": r.attempts,
                "regrasps": r.regrasps,
                "steps": r.steps,
            }
            for r in results
        ],
    }


def run_rollouts(
    task: str,
    predictor: Predictor,
    seeds: Sequence[int],
    config: PolicyConfig,
    auxiliary: Sequence[tuple[bool, bool]] | None = None,
    log_dir: str | Path | None = None,
    env_factory: Callable | None = None,
    env: Any = None,
    on_episode: Callable[[RolloutResult], None] | None = None,
) -> tuple[list[RolloutResult], list[dict]]:
    """Roll the policy out on each seed in one Env (``env``, or a new one); returns the results and
    the task's phases. ``on_episode`` is called after each rollout (progress)."""
    if env is None:
        env = make_env(task, config, env_factory=env_factory)
    policy = TaxPolicy(predictor, config, auxiliary)
    out = []
    for s in seeds:
        r = policy.rollout(env, s)
        out.append(r)
        if log_dir is not None:
            Path(log_dir).mkdir(parents=True, exist_ok=True)
            env.episode(images=True).write(str(Path(log_dir) / f"episode_{s}.mcap"))
        if on_episode is not None:
            on_episode(r)
    return out, list(env.phases)


# The state of a worker process of the evaluation pool (set by its initializer, one per process).
_WORKER: dict[str, Any] = {}


def make_predictor(checkpoint: str | Path | None, oracle_phases: Sequence[int] = ()) -> Predictor:
    """The trained model of ``checkpoint``, or with None the oracle: the expert's waypoints of each
    evaluation scene, executed by the same policy loop, planner and heuristics (the success ceiling
    that execution alone allows). ``oracle_phases`` hands those phases of the model to the oracle."""
    if checkpoint is None:
        return OraclePredictor()
    from taxpolicy.checkpoint import load_checkpoint

    model = ModelPredictor(load_checkpoint(checkpoint))
    if not oracle_phases:
        return model
    bad = sorted(k for k in oracle_phases if not 0 <= k < model.n_phases)
    if bad:
        raise ValueError(f"oracle phases {bad} are not phases of this {model.n_phases}-phase model")
    return PhaseOraclePredictor(model, oracle_phases)


def _worker_init(checkpoint: str | None, oracle_phases: tuple[int, ...] = ()) -> None:
    # The workers share the cores, so each gets one thread of pytax's rayon pool (the cameras, the
    # kNN graphs) as it gets one torch thread, unless RAYON_NUM_THREADS says otherwise. With rayon's
    # default of one thread per core, two workers on two cores ran about 5% fewer episodes per
    # minute, within the machine's spread, with the same records (docs/performance.md, 2026-12-23
    # night). The pool starts at the first parallel pytax call, which comes after this.
    os.environ.setdefault("RAYON_NUM_THREADS", "1")
    configure_cpu(1)
    _WORKER.clear()
    _WORKER.update(predictor=make_predictor(checkpoint, oracle_phases), envs={})


def _worker_run(task: str, seed: int, config: dict, auxiliary: Any, log_dir: str | None) -> tuple:
    """One rollout in a pool worker: (result dict, worker pid, its resident set in MiB)."""
    policy = PolicyConfig.from_dict(config)
    # One Env per worker and task: an episode resets it, and building one costs more than a rollout
    # of an easy task.
    key = (task, json.dumps(config, sort_keys=True))
    env = _WORKER["envs"].get(key)
    if env is None:
        env = _WORKER["envs"][key] = make_env(task, policy)
    results, _ = run_rollouts(task, _WORKER["predictor"], [seed], policy, auxiliary, log_dir, env=env)
    return results[0].to_dict(), os.getpid(), current_rss_mb()


def load_policy_config(checkpoint: str | Path) -> PolicyConfig:
    """``policy.json`` of a run directory (written by bench/quickstart) or the defaults."""
    p = Path(checkpoint)
    run_dir = p if p.is_dir() else p.parent
    f = run_dir / "policy.json"
    return PolicyConfig.from_dict(json.loads(f.read_text())) if f.exists() else PolicyConfig()


def auxiliary_from_demos(demo_dir: str | Path | None) -> list[tuple[bool, bool]] | None:
    """The open-loop auxiliary of the first demo of ``demo_dir`` (None: use the task's phase table)."""
    if demo_dir is None:
        return None
    import pytax
    from taxpolicy.data import demo_files

    return auxiliary_from_episode(pytax.read_episode(str(demo_files(demo_dir)[0])))


def current_rss_mb() -> float:
    """This process's resident set now (MiB): /proc/self/statm on Linux, else the peak."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


RSS_EVERY = 100


def evaluate_checkpoint(
    task: str,
    checkpoint: str | Path | None,
    episodes: int,
    seed: int = 0,
    config: PolicyConfig | None = None,
    jobs: int = 1,
    log_dir: str | Path | None = None,
    demos: str | Path | None = None,
    progress: bool = True,
    oracle_phases: Sequence[int] = (),
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Evaluate a checkpoint (None: the oracle of ``make_predictor``; ``oracle_phases``: the oracle on
    those phases only); returns (results dict, timing dict). ``jobs`` > 1 spreads the seeds over
    worker processes (one torch and one rayon thread each); the results do not depend on ``jobs``.
    The timing dict also holds ``rss_mb``: every ``RSS_EVERY`` episodes, the resident set of the
    evaluating process(es), to show memory stays flat over long runs."""
    config = config or (load_policy_config(checkpoint) if checkpoint is not None else PolicyConfig())
    seeds = eval_seeds(episodes, seed)
    aux = auxiliary_from_demos(demos)
    t0 = time.perf_counter()
    log = str(log_dir) if log_dir is not None else None
    jobs = max(1, min(jobs if jobs > 0 else (os.cpu_count() or 1), len(seeds)))
    ckpt = str(checkpoint) if checkpoint is not None else None
    if oracle_phases and ckpt is None:
        raise ValueError("oracle phases need a checkpoint for the other phases")
    oracle = tuple(sorted({int(k) for k in oracle_phases}))
    # Built here for one job; with workers too when phases go to the oracle, so that a bad phase
    # index fails before any worker starts.
    predictor = make_predictor(ckpt, oracle) if jobs == 1 or oracle else None
    name = "oracle" if ckpt is None else "eval"
    bar = Progress(len(seeds), f"{name} {task}", "episodes", enabled=progress)
    rss: list[dict[str, float]] = []
    successes = 0

    def tick(r: RolloutResult, worker_rss: dict[int, float]) -> None:
        nonlocal successes
        successes += bool(r.success)
        bar.set_postfix({"success": f"{successes}/{bar.n + 1}"})
        bar.update(1)
        if bar.n % RSS_EVERY == 0 or bar.n == len(seeds):
            row = {"episodes": bar.n, "main_mb": round(current_rss_mb(), 1)}
            if worker_rss:
                row["workers_mb"] = round(sum(worker_rss.values()), 1)
            rss.append(row)

    if jobs == 1:
        results, phases = run_rollouts(
            task, predictor, seeds, config, aux, log, on_episode=lambda r: tick(r, {})
        )
    else:
        # spawn, not fork: a forked child of a process that already ran torch ops can deadlock.
        ctx = multiprocessing.get_context("spawn")
        results, worker_rss = [], {}
        with ProcessPoolExecutor(jobs, ctx, initializer=_worker_init, initargs=(ckpt, oracle)) as pool:
            futs = [pool.submit(_worker_run, task, s, config.to_dict(), aux, log) for s in seeds]
            for f in as_completed(futs):
                d, pid, mb = f.result()
                worker_rss[pid] = mb
                results.append(RolloutResult(**d))
                tick(results[-1], worker_rss)
        results.sort(key=lambda r: r.seed)
        phases = list(make_env(task, config).phases)
    bar.close()
    wall = time.perf_counter() - t0
    summary = summarize(task, results, phases, config, seed, ckpt or "oracle")
    if oracle:
        summary["oracle_phases"] = list(oracle)
    steps = sum(r.steps for r in results)
    predict_s = sum(r.predict_s for r in results)
    timing = {
        "wall_s": wall,
        "episodes_per_min": 60 * len(results) / wall if wall > 0 else 0.0,
        # Per step, attempts that reused a prediction included; per prediction actually made.
        "predict_ms_per_step": 1000 * predict_s / max(1, steps),
        "predict_ms_per_prediction": 1000 * predict_s / max(1, sum(r.predictions for r in results)),
        "rss_mb": rss,
    }
    return summary, timing


def write_json(path: str | Path, data: Any) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
    os.replace(tmp, path)


def format_summary(r: dict[str, Any]) -> str:
    lo, hi = r["ci95"]
    lines = [
        f"{r['task']}: {r['successes']}/{r['episodes']} successes = {100 * r['success_rate']:.1f}% "
        f"(95% Wilson CI {100 * lo:.1f}-{100 * hi:.1f}%)"
    ]
    for phase, counts in r["per_phase_failures"].items():
        nz = {k: v for k, v in counts.items() if v}
        if nz:
            lines.append(f"  failed in {phase}: " + ", ".join(f"{k} {v}" for k, v in nz.items()))
    return "\n".join(lines)


# ----------------------------------------------------------------------------- CLI


def add_policy_flags(p: argparse.ArgumentParser) -> None:
    """Flags that override the run's policy.json (or the defaults)."""
    p.add_argument("--no-repeat", action="store_true", help="turn the action repeat off (action_repeats=0)")
    p.add_argument("--no-jitter", action="store_true", help="no 1 cm jitter on retried attempts")
    p.add_argument("--attempts", type=int, default=None, help="attempts per phase (default 20)")
    p.add_argument("--no-wrist", action="store_true", help="drop the wrist camera from the fused cloud")
    p.add_argument("--gripper-only", action="store_true", help="gripper-only action cloud")
    p.add_argument("--z-offset", type=float, default=None, help="policy post-grasp z waypoint (m, 0 off)")
    p.add_argument("--image-size", type=int, default=None, help="camera resolution (default 128)")
    p.add_argument(
        "--release-raise",
        type=float,
        default=None,
        help="a release goal in collision is retried this much higher (m) per such failure (0 off)",
    )
    p.add_argument(
        "--regrasps",
        type=int,
        default=None,
        help="start-overs after a lift that left the object behind (default 2, 0 off)",
    )
    p.add_argument(
        "--no-reuse-prediction",
        action="store_true",
        help="predict again after an attempt that moved nothing (a deterministic model repeats itself)",
    )


def policy_from_flags(base: PolicyConfig, args: argparse.Namespace) -> PolicyConfig:
    c = PolicyConfig.from_dict(base.to_dict())
    if args.no_repeat:
        c.action_repeat = False
    if args.no_jitter:
        c.jitter = False
    if args.attempts is not None:
        c.max_attempts = args.attempts
    if args.no_wrist:
        c.wrist_camera = False
    if args.gripper_only:
        c.gripper_only = True
    if args.z_offset is not None:
        c.z_offset_waypoint = args.z_offset
    if args.image_size is not None:
        c.image_size = args.image_size
    if args.no_reuse_prediction:
        c.reuse_unchanged_prediction = False
    if args.release_raise is not None:
        c.release_raise = args.release_raise
    if args.regrasps is not None:
        c.regrasps = args.regrasps
    return c


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "eval",
        help="evaluate a trained checkpoint on unseen scenes (success rate, Wilson CI, failures)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--task", required=True)
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--checkpoint", help="checkpoint.pt or its run directory")
    src.add_argument(
        "--oracle",
        action="store_true",
        help="no model: the expert's waypoints of each scene through the same policy loop (the ceiling)",
    )
    p.add_argument(
        "--oracle-phases",
        type=int,
        nargs="+",
        default=(),
        metavar="K",
        help="with --checkpoint: the expert's waypoints on these phase indices, the model on the rest",
    )
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=0, help="episode i uses scene seed 1_000_000 + SEED + i")
    p.add_argument("--out", required=True, help="results JSON path")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (0: one per core)")
    p.add_argument("--log-dir", default=None, help="write one MCAP log per rollout here")
    p.add_argument("--demos", default=None, help="demo dir: its first demo gives the gripper/collision flags")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar or progress lines")
    add_policy_flags(p)
    p.set_defaults(func=_cmd)


def _cmd(args: argparse.Namespace) -> int:
    configure_cpu(args.threads)
    base = load_policy_config(args.checkpoint) if args.checkpoint else PolicyConfig()
    config = policy_from_flags(base, args)
    summary, timing = evaluate_checkpoint(
        args.task,
        None if args.oracle else args.checkpoint,
        args.episodes,
        args.seed,
        config,
        args.jobs,
        args.log_dir,
        args.demos,
        progress=not args.no_progress,
        oracle_phases=args.oracle_phases,
    )
    write_json(args.out, summary)
    # Timings and the resident set vary run to run, so they stay out of the results file.
    write_json(Path(args.out).with_suffix(".timing.json"), timing)
    print(format_summary(summary))
    print(
        f"  {timing['wall_s']:.1f} s, {timing['episodes_per_min']:.1f} episodes/min, "
        f"{timing['predict_ms_per_prediction']:.1f} ms per prediction -> {args.out}"
    )
    if timing["rss_mb"]:
        print(
            "  resident set (MiB) per episodes done: "
            + ", ".join(
                f"{r['episodes']}: {r['main_mb'] + r.get('workers_mb', 0.0):.0f}" for r in timing["rss_mb"]
            )
        )
    if args.log_dir:
        print(f"  rollout logs in {args.log_dir}: taxsim info / taxsim replay FILE, or open in Foxglove")
    return 0

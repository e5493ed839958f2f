"""Evaluation determinism, bench resume and a tiny quickstart (tiny sizes: 32 px, 2-3 episodes)."""

import json
import os
import subprocess
import sys
import textwrap

import pytest
from _taxpose_tiny import tiny_config

import pytax
from taxpolicy import bench
from taxpolicy.cli import main
from taxpolicy.quickstart import quickstart

IMG = 32


@pytest.fixture(scope="module")
def bench_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    calls = []

    def trainer(*args):
        calls.append(args)
        return bench.train_run(*args)

    kw = dict(
        tasks=["reach_target"],
        variants=["wrist", "repeat"],
        demos=2,
        episodes=2,
        config=tiny_config(n_points=32, steps=2, n_phases=1),
        image_size=IMG,
        trainer=trainer,
        log=lambda msg: None,
    )
    first = bench.run_bench(out, **kw)
    return out, kw, calls, first


def test_bench_writes_tables_and_resumes(bench_dir):
    out, kw, calls, first = bench_dir
    assert first["work_done"] == {"demos": 2, "train": 2, "eval": 2}
    assert len(calls) == 2
    table = (out / "table.md").read_text()
    assert "HiveFormer (published)" in table and "TAX-Policy (ours, taxsim)" in table
    assert "+ repeat-action (taxsim)" in table
    assert (out / "success.png").stat().st_size > 0
    res = json.loads((out / "results.json").read_text())
    assert set(res["tasks"]["reach_target"]) == {"wrist", "repeat"}
    stamp = (out / "reach_target" / "eval" / "wrist.json").stat().st_mtime_ns
    second = bench.run_bench(out, **kw)
    assert second["work_done"] == {"demos": 0, "train": 0, "eval": 0}
    assert len(calls) == 2
    assert (out / "reach_target" / "eval" / "wrist.json").stat().st_mtime_ns == stamp


def test_report_only_runs_nothing(bench_dir):
    out, kw, calls, first = bench_dir

    def fail(*args):
        raise AssertionError("report_only must not train or generate demos")

    kw = dict(kw, trainer=fail, demo_generator=fail, tasks=["reach_target", "push_button"], restarts=3)
    res = bench.run_bench(out, report_only=True, **kw)
    assert res["work_done"] == {"demos": 0, "train": 0, "eval": 0}
    # push_button was never run here: left out, not an error.
    assert list(res["tasks"]) == ["reach_target"]
    assert res["tasks"]["reach_target"]["wrist"] == first["tasks"]["reach_target"]["wrist"]
    # Another episode count matches no evaluation in the folder.
    assert bench.run_bench(out, report_only=True, **dict(kw, episodes=5))["tasks"] == {}


def test_eval_is_deterministic_per_seed(bench_dir, tmp_path):
    out = bench_dir[0]
    run = out / "reach_target" / "runs" / "taxpose_rgb"
    paths = [tmp_path / "a.json", tmp_path / "b.json"]
    for p in paths:
        args = ["eval", "--task", "reach_target", "--checkpoint", str(run), "--episodes", "2", "--seed", "7"]
        assert main(args + ["--out", str(p), "--image-size", str(IMG), "--attempts", "3"]) == 0
    a, b = (p.read_text() for p in paths)
    assert a == b
    r = json.loads(a)
    assert r["episodes"] == 2 and r["seeds"] == [1_000_007, 1_000_008]
    for key in ("task", "successes", "success_rate", "ci95", "per_phase_failures"):
        assert key in r
    logged = ["--out", str(tmp_path / "c.json"), "--image-size", str(IMG), "--attempts", "3"]
    assert main(args + logged + ["--log-dir", str(tmp_path / "logs")]) == 0
    logs = sorted((tmp_path / "logs").glob("*.mcap"))
    assert [p.name for p in logs] == ["episode_1000007.mcap", "episode_1000008.mcap"]
    assert pytax.read_episode(str(logs[0])).task == "reach_target"


def test_quickstart_tiny(tmp_path, capsys):
    res = quickstart(tmp_path / "qs", demos=2, steps=2, episodes=2, image_size=IMG, jobs=1)
    assert res["episodes"] == 2 and 0.0 <= res["success_rate"] <= 1.0
    assert json.loads((tmp_path / "qs" / "results.json").read_text())["task"] == "reach_target"
    assert pytax.read_episode(str(tmp_path / "qs" / "rollout.mcap")).task == "reach_target"
    assert (tmp_path / "qs" / "success.png").exists()
    assert "taxsim replay" in capsys.readouterr().out


def test_oracle_eval_with_jobs_matches_one_process_and_logs_memory(tmp_path):
    """The oracle (expert waypoints through the policy loop) solves reach_target; two worker
    processes give the same results file as one; the timing file carries the resident set."""
    base = ["eval", "--task", "reach_target", "--oracle", "--episodes", "3", "--image-size", str(IMG)]
    one, two = tmp_path / "one.json", tmp_path / "two.json"
    assert main(base + ["--out", str(one), "--no-progress"]) == 0
    assert main(base + ["--out", str(two), "--jobs", "2", "--no-progress"]) == 0
    assert one.read_text() == two.read_text()
    r = json.loads(one.read_text())
    assert r["checkpoint"] == "oracle" and r["successes"] == 3
    timing = json.loads((tmp_path / "two.timing.json").read_text())
    (last,) = timing["rss_mb"]
    assert last["episodes"] == 3 and last["main_mb"] > 0 and last["workers_mb"] > 0


# A fresh process, as an evaluation worker is: the threads that pytax's first parallel call starts,
# after the worker's initializer or without it.
_POOL_THREADS = textwrap.dedent(
    """
    import os, sys
    import numpy as np
    import pytax
    from taxpolicy.evaluate import _worker_init
    if sys.argv[1] == "worker":
        _worker_init(None)
    before = len(os.listdir("/proc/self/task"))
    pytax.knn(np.random.default_rng(0).random((64, 3), dtype=np.float32), 4)
    print(len(os.listdir("/proc/self/task")) - before)
    """
)


def _pool_threads(mode: str) -> int:
    env = {k: v for k, v in os.environ.items() if k != "RAYON_NUM_THREADS"}
    out = subprocess.run(
        [sys.executable, "-c", _POOL_THREADS, mode], capture_output=True, text=True, check=True, env=env
    )
    return int(out.stdout.strip())


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="counts threads in /proc")
def test_an_evaluation_worker_runs_one_rayon_thread():
    """Workers share the cores: each starts one rayon thread, where a plain process starts one per
    core it may run on (the second check shows the count tells them apart on a machine of several)."""
    assert _pool_threads("worker") == 1
    if len(os.sched_getaffinity(0)) > 1:
        assert _pool_threads("plain") > 1


def test_demos_without_the_wrist_camera_are_the_expert_demos_with_four_cameras(tmp_path):
    (path,) = bench.generate_demo_set("reach_target", 1, 0, tmp_path, IMG, wrist=False)
    ep = pytax.read_episode(path)
    assert sorted(ep.observation(0)["images"]) == ["front", "left_shoulder", "overhead", "right_shoulder"]
    cams = [c for c in pytax.DEFAULT_CAMERAS if c != "wrist"]
    same = pytax.run_expert("reach_target", ep.seed, image_size=IMG, cameras=cams)
    assert (same.joint_positions == ep.joint_positions).all() and ep.keyframes == same.keyframes

"""``benchmarks/compare_peers.py --beside-evals``: the background evaluations that load the machine."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import compare_peers
import pytest


def test_background_evaluations_run_through_the_block_and_stop_after_it() -> None:
    with compare_peers.evaluations_beside(1, start_s=6.0) as procs:
        assert len(procs) == 1
        assert procs[0].poll() is None, "the evaluation should still be running"
    assert procs[0].poll() is not None, "the evaluation should have been stopped"


def test_a_background_evaluation_that_stopped_is_an_error_with_its_message() -> None:
    load = compare_peers.evaluations_beside(1, task="no_such_task", start_s=6.0)
    with pytest.raises(SystemExit, match="unknown task"), load:
        pass


def test_a_failing_peer_keeps_our_figure_and_the_other_sections_still_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "perf.json"
    # /bin/false stands in for a peer venv whose import fails: every peer script exits with 1.
    argv = ["compare_peers.py", "--only", "fps", "procrustes", "--repeats", "1"]
    monkeypatch.setattr(sys, "argv", [*argv, "--peer-python", "/bin/false", "--out", str(out)])
    assert compare_peers.main() == 1
    results = json.loads(out.read_text())
    assert "open3d_fps.py exited with 1" in results["fps"]["open3d_error"]
    assert results["fps"]["ours_ms"] > 0 and "ratio_vs_open3d" not in results["fps"]
    assert results["procrustes"]["ratio_vs_numpy"] > 0
    assert results["cpu_model"]
    assert "failed sections: fps (open3d)" in capsys.readouterr().err


def test_each_peer_script_runs_once_for_all_the_sections_that_read_it(tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    python = tmp_path / "python"
    # A stand-in peer Python: counts its runs and prints the figures a script would.
    python.write_text(f'#!/bin/sh\necho "$1" >> {runs}\necho \'{{"physics": 1, "render": 2}}\'\n')
    python.chmod(0o755)
    peers = compare_peers.Peers(str(python))
    physics_section: dict = {}
    render_section: dict = {}
    assert peers.figures(physics_section, "mujoco", "mujoco_arm.py") == {"physics": 1, "render": 2}
    assert peers.figures(render_section, "mujoco", "mujoco_arm.py") == {"physics": 1, "render": 2}
    assert runs.read_text().count("mujoco_arm.py") == 1
    failing = compare_peers.Peers("/bin/false")
    assert failing.figures(physics_section, "pybullet", "pybullet_panda.py") is None
    assert failing.figures(render_section, "pybullet", "pybullet_panda.py") is None
    assert "exited with 1" in physics_section["pybullet_error"]
    assert render_section["pybullet_error"] == physics_section["pybullet_error"]

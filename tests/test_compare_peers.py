"""``benchmarks/compare_peers.py --beside-evals``: the background evaluations that load the machine."""

from __future__ import annotations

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

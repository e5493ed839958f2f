"""The ``taxsim`` console script of the wheel (``pytax._cli:main``): tasks, help, errors, Ctrl-C."""

import signal
import subprocess
import sys
import time
from importlib.metadata import entry_points

import pytest

ENTRY = [sys.executable, "-c", "from pytax._cli import main; main()"]


def taxsim(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*ENTRY, *args], capture_output=True, text=True, timeout=120)


def test_the_wheel_declares_the_taxsim_console_script():
    scripts = {ep.name: ep.value for ep in entry_points(group="console_scripts")}
    assert scripts.get("taxsim") == "pytax._cli:main"


def test_tasks_lists_the_tasks_with_their_phases():
    out = taxsim("tasks")
    assert out.returncode == 0, out.stderr
    assert "reach_target" in out.stdout
    assert "0. " in out.stdout


def test_help_exits_0_and_names_the_program_taxsim():
    out = taxsim("--help")
    assert out.returncode == 0, out.stderr
    assert "Usage: taxsim <COMMAND>" in out.stdout
    assert "replay" in out.stdout


def test_bad_commands_exit_non_zero_with_a_message():
    out = taxsim("frobnicate")
    assert out.returncode == 2
    assert "frobnicate" in out.stderr
    out = taxsim("info", "/nonexistent/taxsim-test.mcap")
    assert out.returncode == 2
    assert "taxsim: error:" in out.stderr


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_stops_a_long_demo_run(tmp_path):
    out_dir = tmp_path / "demos"
    # reach_target records about 2500 demos a minute on one core (16-pixel cameras), so this run
    # would take half an hour; Ctrl-C has to end it at once.
    args = ["demos", "--task", "reach_target", "--episodes", "100000", "--image-size", "16"]
    proc = subprocess.Popen(
        [*ENTRY, *args, "--no-images", "--jobs", "1", "--out", str(out_dir)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        # The Rust code creates the output folder, so once it exists the run is inside Rust.
        deadline = time.monotonic() + 60
        while not out_dir.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert out_dir.exists(), proc.stderr.read() if proc.poll() is not None else "no output folder"
        proc.send_signal(signal.SIGINT)
        # Generous: a killed process is gone in milliseconds; with Python's own SIGINT handler
        # the interrupt would wait for the whole run.
        assert proc.wait(timeout=30) == -signal.SIGINT
    finally:
        proc.kill()
        proc.wait()

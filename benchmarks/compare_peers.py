"""Our figures beside the peers', measured back to back in one run, with the ratios.

    python benchmarks/compare_peers.py --setup      # once: the peers' venv from PyPI (pinned)
    python benchmarks/compare_peers.py              # everything, ~3 min; --only physics render ...
    python benchmarks/compare_peers.py --out perf.json

Run it with the project's venv (it imports pytax and numpy). The peer scripts in
``benchmarks/peers/`` run in their own venv (``--peer-python``, default
``$TAXPOLICY_CACHE/venv-peers``). Sections, each ours then the peer's, on the same machine:

* ``physics``: Panda + 3 cubes under motor targets at 240 Hz: criterion's
  ``physics_step_panda_3_cubes_240hz`` (``crates/taxsim/benches/sim.rs``) and the per-joint tracking
  error (``examples/tracking.rs``), against MuJoCo and PyBullet with control every step; both
  also without the inertial feed-forward (``PhysicsSettings::inertial_feedforward``), and the
  steps/s with the resting fingers not welded (``weld_resting_fingers``) and the cubes kept
  awake (``objects_sleep``).
* ``render``: our five cameras, RGB + depth + labels, at 128 and 256 px (criterion
  ``render_5_cameras_*``), against one camera of MuJoCo (EGL, no shadows or MSAA, RGB + depth +
  segmentation) and PyBullet's TinyRenderer.
* ``fps``: farthest-point sampling 100k -> 512 points (``pytax.farthest_point_sample``) against
  Open3D's ``farthest_point_down_sample``.
* ``procrustes``: 10,000 weighted Procrustes problems of 512 points (``pytax.procrustes_batch``)
  against numpy's batched einsum + SVD, in this process on the same arrays.
* ``demos``: 100 pick_and_lift expert demos with keyframe rendering (``pytax.generate_demos``),
  with one worker and with two; ours only.

A machine shared with other work slows both sides; every result records the load average and
the CPU's model. A section whose command fails is recorded with the command's error, the other
sections still run, and the exit status is 1; a peer that fails takes only its own figures and
ratios with it (``<peer>_error`` in the section), ours stay. Each peer script runs once: the
``render`` section reads the MuJoCo and PyBullet figures of the run the ``physics`` section made.
``--beside-evals N`` adds that load on purpose: N ``taxpolicy eval --oracle`` runs (stack_wine)
work in the background for the whole run, the load the issue-17 Procrustes goal is stated under
(``--only procrustes --beside-evals 2``).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PEERS = ROOT / "benchmarks" / "peers"
CACHE = Path(os.environ.get("TAXPOLICY_CACHE", Path.home() / ".cache" / "taxpolicy"))
PEER_PACKAGES = [
    "numpy==2.4.6",
    "scipy==1.17.1",
    "pybullet==3.2.7",
    "mujoco==4.0.1",
    "open3d==0.20.0",
    "PyOpenGL",
]
SECTIONS = ("physics", "render", "fps", "procrustes", "demos")


sys.path.insert(0, str(ROOT / "benchmarks"))
from numpy_core_ops import procrustes_batch, repeat_times, surface_cloud  # noqa: E402

from taxpolicy.runtime import cpu_model  # noqa: E402


def _median_time(fn: Callable[[], object], repeats: int) -> float:
    return statistics.median(repeat_times(fn, repeats))


class SectionError(RuntimeError):
    """A command of a section failed; the message ends with the tail of what it printed."""


def _run(cmd: list[str], **kwargs: Any) -> str:
    done = subprocess.run(cmd, capture_output=True, text=True, **kwargs)
    if done.returncode != 0:
        tail = "\n".join((done.stdout + done.stderr).strip().splitlines()[-8:])
        raise SectionError(f"{' '.join(map(str, cmd))} exited with {done.returncode}:\n{tail}")
    return done.stdout


class Peers:
    """The peer scripts' figures, each script run once per run of this command: ``mujoco_arm.py``
    and ``pybullet_panda.py`` measure physics and rendering in one go, and both sections read them."""

    def __init__(self, python: str) -> None:
        self.python = python
        self._runs: dict[str, dict[str, Any] | SectionError] = {}

    def figures(self, section: dict[str, Any], name: str, script: str) -> dict[str, Any] | None:
        """``script``'s figures, or None with its error in ``section[name + "_error"]``: a peer that
        fails (a missing system library, say) loses its own ratios, not our figures beside it."""
        if script not in self._runs:
            try:
                self._runs[script] = self._measure(script)
            except SectionError as exc:
                self._runs[script] = exc
        got = self._runs[script]
        if isinstance(got, SectionError):
            section[f"{name}_error"] = str(got)
            return None
        return got

    def _measure(self, script: str) -> dict[str, Any]:
        out = _run([self.python, str(PEERS / script)], cwd=PEERS)
        try:
            return json.loads(out[out.index("{") :])
        except ValueError as exc:
            raise SectionError(f"{script} printed no JSON results ({exc}):\n{out[-500:]}") from exc


def _criterion(package: str, bench: str, filters: list[str]) -> dict[str, float]:
    """Mean seconds per iteration of the criterion benchmarks matching ``filters``, by full id."""
    with tempfile.TemporaryDirectory() as home:
        env = dict(os.environ, CRITERION_HOME=home)
        cmd = ["cargo", "bench", "-q", "-p", package, "--bench", bench, "--", *filters]
        cmd += ["--warm-up-time", "1", "--measurement-time", "3", "--noplot"]
        _run(cmd, cwd=ROOT, env=env)
        found = {}
        for meta in Path(home).glob("**/new/benchmark.json"):
            full_id = json.loads(meta.read_text())["full_id"]
            est = json.loads((meta.parent / "estimates.json").read_text())
            found[full_id] = est["mean"]["point_estimate"] * 1e-9
        return found


def _tracking(*args: str) -> list[float]:
    """Max tracking error per joint (mrad) from ``examples/tracking.rs`` with ``args``."""
    cmd = ["cargo", "run", "-q", "--release", "-p", "taxsim", "--example", "tracking", "--", *args]
    out = _run(cmd, cwd=ROOT)
    listed = re.search(r"max error per joint \(mrad\): \[([^\]]*)\]", out)
    return [float(x) for x in listed.group(1).split(",")] if listed else []


def physics(peers: Peers) -> dict[str, Any]:
    ours = _criterion("taxsim", "sim", ["physics_step_panda_3_cubes_240hz"])
    step_s = ours["physics_step_panda_3_cubes_240hz"]
    plain_s = ours["physics_step_panda_3_cubes_240hz_no_feedforward"]
    fingers_free_s = ours["physics_step_panda_3_cubes_240hz_fingers_free"]
    awake_s = ours["physics_step_panda_3_cubes_240hz_objects_awake"]
    per_joint, per_joint_plain = _tracking(), _tracking("--no-feedforward")
    out: dict[str, Any] = {
        "ours_steps_per_s": 1.0 / step_s,
        "ours_tracking_mrad_per_joint": per_joint,
        "ours_no_feedforward_steps_per_s": 1.0 / plain_s,
        "ours_no_feedforward_tracking_mrad_per_joint": per_joint_plain,
        "ours_fingers_free_steps_per_s": 1.0 / fingers_free_s,
        "ours_objects_awake_steps_per_s": 1.0 / awake_s,
        "note": "steps of 1/240 s (ours, PyBullet) and 2 ms (MuJoCo's scene)",
    }
    mj = peers.figures(out, "mujoco", "mujoco_arm.py")
    if mj is not None:
        mj_rate = mj["physics"]["steps_per_s_with_position_control_median"]
        out["mujoco_steps_per_s"] = mj_rate
        out["ratio_vs_mujoco"] = (1.0 / step_s) / mj_rate
        out["ratio_no_feedforward_vs_mujoco"] = (1.0 / plain_s) / mj_rate
    pb = peers.figures(out, "pybullet", "pybullet_panda.py")
    if pb is not None:
        pb_rate = pb["physics"]["steps_per_s_with_position_control_median"]
        out["pybullet_steps_per_s"] = pb_rate
        out["ratio_vs_pybullet"] = (1.0 / step_s) / pb_rate
    return out


def render(peers: Peers) -> dict[str, Any]:
    ours = _criterion("taxsim", "sim", ["render_5_cameras"])
    out: dict[str, Any] = {}
    mj = (peers.figures(out, "mujoco", "mujoco_arm.py") or {}).get("render", {}).get("egl", {})
    pb = (peers.figures(out, "pybullet", "pybullet_panda.py") or {}).get("camera_tiny_renderer")
    for size in (128, 256):
        five = ours[f"render_5_cameras_{size}px"] * 1e3
        row = {"ours_5_cameras_ms": five, "ours_per_camera_ms": five / 5}
        key = f"no_shadow_no_msaa {size}x{size}"
        if mj.get("ok") and key in mj:
            row["mujoco_per_camera_ms"] = mj[key]["rgb+depth+seg"]["ms_per_frame_median"]
            row["ratio_per_camera_vs_mujoco"] = row["mujoco_per_camera_ms"] / row["ours_per_camera_ms"]
        if pb is not None:
            row["pybullet_per_camera_ms"] = pb[f"{size}x{size} rgb_depth_seg(object)"]["ms_per_image_median"]
            row["ratio_per_camera_vs_pybullet"] = row["pybullet_per_camera_ms"] / row["ours_per_camera_ms"]
        out[str(size)] = row
    return out


def fps(peers: Peers, repeats: int) -> dict[str, Any]:
    import pytax

    pts = surface_cloud(100_000, np.random.default_rng(0)).astype(np.float64)
    ours = _median_time(lambda: pytax.farthest_point_sample(pts, 512), repeats) * 1e3
    out: dict[str, Any] = {"ours_ms": ours}
    o3d = peers.figures(out, "open3d", "open3d_fps.py")
    if o3d is not None:
        out["open3d_ms"] = o3d["surface"]["o3d_fps_512_ms_median"]
        out["ratio_vs_open3d"] = out["open3d_ms"] / ours
    return out


def procrustes(repeats: int) -> dict[str, Any]:
    import pytax

    rng = np.random.default_rng(0)
    src = rng.normal(size=(10_000, 512, 3))
    dst = src + rng.normal(scale=0.01, size=src.shape)
    w = rng.uniform(0.1, 1.0, size=(10_000, 512))
    ours = _median_time(lambda: pytax.procrustes_batch(src, dst, w), repeats)
    ref = _median_time(lambda: procrustes_batch(src, dst, w), repeats)
    return {
        "ours_us_per_problem": ours * 1e2,
        "numpy_us_per_problem": ref * 1e2,
        "ratio_vs_numpy": ref / ours,
    }


def demos() -> dict[str, Any]:
    import pytax

    out = {}
    for jobs, key in ((1, "pick_and_lift_100_demos_s"), (2, "pick_and_lift_100_demos_jobs2_s")):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            pytax.generate_demos("pick_and_lift", 100, 0, d, jobs=jobs)
            out[key] = time.perf_counter() - t0
    return out


# Seconds the background evaluations get to import and start their first scenes.
LOAD_START_S = 15.0


@contextlib.contextmanager
def evaluations_beside(
    count: int, task: str = "stack_wine", start_s: float = LOAD_START_S
) -> Iterator[list[subprocess.Popen[bytes]]]:
    """``count`` oracle evaluations of ``task`` running in the background for the whole block,
    given ``start_s`` seconds to start first; one that has stopped by then is an error."""
    with tempfile.TemporaryDirectory() as d:
        logs = [Path(d) / f"load{i}.log" for i in range(count)]
        procs: list[subprocess.Popen[bytes]] = []
        for i, log in enumerate(logs):
            cmd = [sys.executable, "-m", "taxpolicy.cli", "eval", "--task", task, "--oracle"]
            cmd += ["--episodes", "1000000", "--seed", str(i * 1_000_000), "--out", str(Path(d) / f"load{i}")]
            with log.open("w") as err:
                procs.append(subprocess.Popen([*cmd, "--no-progress"], stdout=subprocess.DEVNULL, stderr=err))
        try:
            time.sleep(start_s if count else 0.0)
            for proc, log in zip(procs, logs, strict=True):
                if proc.poll() is not None:
                    tail = log.read_text()[-500:]
                    raise SystemExit(f"a background evaluation stopped (exit {proc.returncode}): {tail}")
            yield procs
        finally:
            for proc in procs:
                proc.terminate()
            for proc in procs:
                proc.wait()


def setup(python: Path) -> int:
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(python.parents[1])], check=True)
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", *PEER_PACKAGES], check=True)
    print(f"peers installed in {python.parents[1]}")
    return 0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--setup", action="store_true", help="create the peers' venv and install them")
    p.add_argument("--peer-python", default=str(CACHE / "venv-peers" / "bin" / "python"))
    p.add_argument("--only", nargs="+", choices=SECTIONS, default=list(SECTIONS))
    p.add_argument("--repeats", type=int, default=5, help="timed repeats of the in-process figures")
    p.add_argument("--out", help="write the results as JSON here")
    p.add_argument(
        "--beside-evals",
        type=int,
        default=0,
        metavar="N",
        help="run N oracle evaluations in the background meanwhile (a loaded machine)",
    )
    args = p.parse_args()
    if args.beside_evals < 0:
        raise SystemExit("--beside-evals must be 0 or more")
    if args.setup:
        return setup(Path(args.peer_python))
    if not Path(args.peer_python).exists():
        raise SystemExit(f"no peer Python at {args.peer_python}: run with --setup first")
    peers = Peers(args.peer_python)
    run: dict[str, Callable[[], dict[str, Any]]] = {
        "physics": lambda: physics(peers),
        "render": lambda: render(peers),
        "fps": lambda: fps(peers, args.repeats),
        "procrustes": lambda: procrustes(args.repeats),
        "demos": demos,
    }
    results: dict[str, Any] = {
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "cpus": os.cpu_count(),
        "cpu_model": cpu_model(),
        "beside_evals": args.beside_evals,
    }
    failed: list[str] = []
    with evaluations_beside(args.beside_evals):
        results["loadavg_at_start"] = os.getloadavg()
        for name in args.only:
            t0 = time.perf_counter()
            try:
                results[name] = run[name]()
            except SectionError as exc:
                # The other sections still run and the JSON is still written.
                results[name] = {"error": str(exc)}
            peers_failed = [k.removesuffix("_error") for k in results[name] if k.endswith("_error")]
            if "error" in results[name] or peers_failed:
                failed.append(f"{name} ({', '.join(peers_failed)})" if peers_failed else name)
            results[name]["section_wall_s"] = round(time.perf_counter() - t0, 1)
            print(f"{name}: {json.dumps(results[name])}", flush=True)
        results["loadavg_at_end"] = os.getloadavg()
    if args.out:
        Path(args.out).write_text(json.dumps(results, indent=1))
    if failed:
        print(f"failed sections: {', '.join(failed)} (their errors are above)", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())

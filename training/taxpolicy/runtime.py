"""Process-wide settings for CPU work, set once by the commands that predict (``eval``, ``bench``,
``quickstart``, ``diagnose``) and by evaluation workers: torch's thread count, and how the C library
hands freed memory back to the kernel. (``train`` sets its thread count alone: training steps gained
nothing from the memory setting, 3.34 against 3.35-3.39 steps/s.)

glibc gives the top of its heap back once more than 128 KiB of it is free, and serves large blocks
with fresh pages (its thresholds adapt, but not to a pattern of many blocks of a few hundred KiB
freed together). Each forward pass of the ``cpu`` model with RGB frees 4 MB of intermediates that
the next one asks for again, so it faulted about 1000 pages back in: 1.2-2.3 ms of an 11-13 ms
forward pass on one thread (``training/benchmarks/inference_profile.py --malloc default``).
``retain_freed_memory`` raises both thresholds, so that those pages stay with the process; what it
costs is up to the trim threshold of freed memory kept per heap. (pytax's own allocations go
through mimalloc, which keeps its freed pages anyway.)

``cpu_model`` names the CPU, which the benchmarks record beside their figures.
"""

from __future__ import annotations

import ctypes
import platform

# mallopt parameters (glibc's malloc.h).
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3


def retain_freed_memory(trim_threshold: int = 64 << 20, mmap_threshold: int = 32 << 20) -> bool:
    """Keep up to ``trim_threshold`` bytes of freed heap mapped, and serve blocks below
    ``mmap_threshold`` (glibc's largest is 32 MiB) from the heap. Returns whether the C library took
    both (False off glibc, where nothing changes)."""
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError, TypeError):  # no C library to open (Windows), or no mallopt
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    trimmed = bool(mallopt(_M_TRIM_THRESHOLD, trim_threshold))
    return bool(mallopt(_M_MMAP_THRESHOLD, mmap_threshold)) and trimmed


def configure_cpu(threads: int) -> None:
    """``torch.set_num_threads(max(1, threads))`` and ``retain_freed_memory()``."""
    import torch

    torch.set_num_threads(max(1, threads))
    retain_freed_memory()


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``, else the platform's processor string): the figures
    of ``docs/performance.md`` differ 1.5-3x between the CI machine class's CPUs."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"

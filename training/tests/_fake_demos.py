"""Placeholder demo directories for tests that pass their own sample reader to ``load_demos``."""

from pathlib import Path


def placeholder_demos(root: Path, n: int) -> Path:
    """``root/demos`` with ``ep0.mcap`` .. ``ep{n-1}.mcap``, file i holding i + 1 bytes (distinct
    sizes, so that the cache key tells them apart); their content is never read."""
    demos = root / "demos"
    demos.mkdir()
    for i in range(n):
        (demos / f"ep{i}.mcap").write_bytes(b"x" * (i + 1))
    return demos

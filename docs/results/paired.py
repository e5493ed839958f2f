"""Scene-by-scene comparison of two evaluations of the same scenes, for the results folders'
``compare.py`` scripts: the records by scene seed, a markdown table row, the scenes won and lost,
and McNemar's exact p on them."""

import json
import math
from pathlib import Path


def records(path: Path) -> dict[int, dict]:
    return {r["seed"]: r for r in json.loads(path.read_text())["records"]}


def row(label: str, task: str, new: dict[int, dict], old: dict[int, dict]) -> str:
    seeds = sorted(new)
    before = sum(old[s]["success"] for s in seeds)
    now = sum(new[s]["success"] for s in seeds)
    won, lost = won_lost(new, old)
    same = sum(
        new[s]["success"] == old[s]["success"] and new[s]["attempts"] == old[s]["attempts"] for s in seeds
    )
    return f"| {label} | {task} | {len(seeds)} | {before} | {now} | {won} | {lost} | {same} |"


def won_lost(new: dict[int, dict], old: dict[int, dict]) -> tuple[int, int]:
    """Scenes ``new`` succeeds on and ``old`` fails, and the other way round."""
    won = sum(new[s]["success"] and not old[s]["success"] for s in new)
    return won, sum(old[s]["success"] and not new[s]["success"] for s in new)


def exact_p(won: int, lost: int) -> float:
    """Two-sided exact p of the scenes won against those lost (the binomial test on the discordant)."""
    n, k = won + lost, min(won, lost)
    return min(1.0, 2 * sum(math.comb(n, i) for i in range(k + 1)) / 2**n) if n else 1.0


def mcnemar(new: dict[int, dict], old: dict[int, dict]) -> float:
    return exact_p(*won_lost(new, old))

"""Scene-by-scene comparisons of this folder's evaluations, with McNemar's exact p.

Usage: python docs/results/ten_tasks_small/compare.py (from the repository root). Prints the
tables of README.md: the put_knife gripper-only check against ``../finger_weld_check/``'s model,
the smaller model at 1500 and 2100 steps against the preset's widths on the same code,
demos and scenes (``base_same_code/``), and the two widths over three seeds (seed 0 from those
folders, seeds 1000 and 2000 from ``seeds/``).
"""

import statistics
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE.parent
sys.path.insert(0, str(RESULTS))
from paired import exact_p, mcnemar, records, row, won_lost  # noqa: E402


def shown(p: float) -> str:
    return f"{p:.3f}" if p >= 0.001 else f"{p:.1e}"


def compared(label: str, task: str, new_path: Path, old_path: Path) -> str:
    new, old = records(new_path), records(old_path)
    return f"{row(label, task, new, old)} {mcnemar(new, old):.3f} |"


def main() -> None:
    head = "| model | task | scenes | before | now | won | lost | same outcome and attempts | p |"
    print(head)
    print("|---|---|---|---|---|---|---|---|---|")
    knife = "put_knife_on_chopping_board"
    old = RESULTS / "finger_weld_check" / "put_knife_500" / "welded.json"
    for name in ("96_2_192", "96_3_192"):
        print(
            compared(
                f"gripper-only {name.replace('_', ' / ')}",
                knife,
                HERE / "knife_gripper_only" / f"{name}.json",
                old,
            )
        )
    for f in sorted((HERE / "base_same_code").glob("*/wrist.json")):
        task = f.parent.name
        print(compared("1500 steps", task, HERE / task / "wrist.json", f))
        longer = HERE / "steps_2100" / task / "wrist.json"
        if longer.exists():
            print(compared("2100 steps", task, longer, f))


def seed_paths(seed: int, task: str) -> tuple[Path, Path]:
    """(96 / 2 / 192, 128 / 4 / 256) records of one training seed."""
    if seed == 0:
        return HERE / task / "wrist.json", HERE / "base_same_code" / task / "wrist.json"
    d = HERE / "seeds" / f"seed_{seed}"
    return d / "96_2_192" / task / "wrist.json", d / "128_4_256" / task / "wrist.json"


def seeds_table() -> None:
    """Per seed: each width's successes, the scenes won and lost, p; then the seeds together:
    the discordant scenes pooled, and the mean and spread of the per-seed differences."""
    print("| task | seed | 128 / 4 / 256 | 96 / 2 / 192 | difference | won | lost | p |")
    print("|---|---|---|---|---|---|---|---|")
    for task in ("put_knife_on_chopping_board", "put_money_in_safe", "take_money_out_safe"):
        diffs, total_won, total_lost = [], 0, 0
        for seed in (0, 1000, 2000):
            small_path, base_path = seed_paths(seed, task)
            small, base = records(small_path), records(base_path)
            n_small = sum(r["success"] for r in small.values())
            n_base = sum(r["success"] for r in base.values())
            won, lost = won_lost(small, base)
            diffs.append(n_small - n_base)
            total_won, total_lost = total_won + won, total_lost + lost
            counts = f"{n_base} | {n_small} | {n_small - n_base:+d} | {won} | {lost}"
            print(f"| {task} | {seed} | {counts} | {shown(exact_p(won, lost))} |")
        if len(diffs) > 1:
            spread = f"{statistics.mean(diffs):+.1f} (sd {statistics.stdev(diffs):.1f})"
            pooled = f"{total_won} | {total_lost} | {shown(exact_p(total_won, total_lost))}"
            print(f"| {task} | {len(diffs)} seeds | | | {spread} | {pooled} |")


if __name__ == "__main__":
    main()
    print()
    seeds_table()

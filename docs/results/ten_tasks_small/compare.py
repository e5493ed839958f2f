"""Scene-by-scene comparisons of this folder's evaluations, with McNemar's exact p.

Usage: python docs/results/ten_tasks_small/compare.py (from the repository root). Prints the
tables of README.md: the put_knife gripper-only check against ``../finger_weld_check/``'s model,
and the smaller model at 1500 and 2100 steps against the preset's widths on the same code,
demos and scenes (``base_same_code/``).
"""

import importlib.util
import math
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE.parent

# The same records reader and table row as the feed-forward check's.
_FF = RESULTS / "feedforward_check" / "compare.py"
_spec = importlib.util.spec_from_file_location("feedforward_compare", _FF)
_ff = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_ff)
records, row = _ff.records, _ff.row


def mcnemar(new: dict[int, dict], old: dict[int, dict]) -> float:
    """Two-sided exact p of the scenes won against those lost (the binomial test on the discordant)."""
    won = sum(new[s]["success"] and not old[s]["success"] for s in new)
    lost = sum(old[s]["success"] and not new[s]["success"] for s in new)
    n, k = won + lost, min(won, lost)
    return min(1.0, 2 * sum(math.comb(n, i) for i in range(k + 1)) / 2**n) if n else 1.0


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


if __name__ == "__main__":
    main()

"""Scene-by-scene comparison of this folder's evaluations with the records they repeat.

Usage: python docs/results/feedforward_check/compare.py (from the repository root). Prints the
markdown tables of README.md.
"""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE.parent
sys.path.insert(0, str(RESULTS))
from paired import records, row, won_lost  # noqa: E402


def main() -> None:
    print("| policy | task | scenes | before | now | won | lost | same outcome and attempts |")
    print("|---|---|---|---|---|---|---|---|")
    for f in sorted((HERE / "oracle").glob("*.json")):
        old = records(RESULTS / "ten_tasks_regrasp" / f.stem / "oracle.json")
        print(row("oracle", f.stem, records(f), old))
    for f in sorted((HERE / "gripper_only").glob("*.json")):
        old = records(RESULTS / "ablations_regrasp" / f.stem / "gripper_only.json")
        print(row("gripper-only", f.stem, records(f), old))
    knife = HERE / "put_knife_500"
    print()
    print("| put_knife_on_chopping_board, gripper-only model, 500 scenes | successes | won | lost |")
    print("|---|---|---|---|")
    on, off = records(knife / "feedforward.json"), records(knife / "no_feedforward.json")
    print(f"| feed-forward off | {sum(r['success'] for r in off.values())} | | |")
    won, lost = won_lost(on, off)
    print(f"| feed-forward on | {sum(r['success'] for r in on.values())} | {won} | {lost} |")


if __name__ == "__main__":
    main()

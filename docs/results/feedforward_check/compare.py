"""Scene-by-scene comparison of this folder's evaluations with the records they repeat.

Usage: python docs/results/feedforward_check/compare.py (from the repository root). Prints the
markdown tables of README.md.
"""

import json
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE.parent


def records(path: Path) -> dict[int, dict]:
    return {r["seed"]: r for r in json.loads(path.read_text())["records"]}


def row(label: str, task: str, new: dict[int, dict], old: dict[int, dict]) -> str:
    seeds = sorted(new)
    before = sum(old[s]["success"] for s in seeds)
    now = sum(new[s]["success"] for s in seeds)
    won = sum(new[s]["success"] and not old[s]["success"] for s in seeds)
    lost = sum(old[s]["success"] and not new[s]["success"] for s in seeds)
    same = sum(
        new[s]["success"] == old[s]["success"] and new[s]["attempts"] == old[s]["attempts"] for s in seeds
    )
    return f"| {label} | {task} | {len(seeds)} | {before} | {now} | {won} | {lost} | {same} |"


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
    won = sum(on[s]["success"] and not off[s]["success"] for s in on)
    lost = sum(off[s]["success"] and not on[s]["success"] for s in on)
    print(f"| feed-forward on | {sum(r['success'] for r in on.values())} | {won} | {lost} |")


if __name__ == "__main__":
    main()

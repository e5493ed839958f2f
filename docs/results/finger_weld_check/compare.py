"""Scene-by-scene comparison of this folder's evaluations with the records they repeat.

Usage: python docs/results/finger_weld_check/compare.py (from the repository root). Prints the
markdown tables of README.md. "Before" is the same policy on the same scenes with the fingers
never welded and every object awake: the oracle and gripper-only records of
``../feedforward_check/`` and put_knife's of ``../performance/predictor_2026-12-20/``.
"""

import json
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE.parent


def records(path: Path) -> dict[int, dict]:
    return {r["seed"]: r for r in json.loads(path.read_text())["records"]}


def counts(new: dict[int, dict], old: dict[int, dict]) -> tuple[int, int, int, int, int]:
    seeds = sorted(new)
    before = sum(old[s]["success"] for s in seeds)
    now = sum(new[s]["success"] for s in seeds)
    won = sum(new[s]["success"] and not old[s]["success"] for s in seeds)
    lost = sum(old[s]["success"] and not new[s]["success"] for s in seeds)
    same = sum(
        new[s]["success"] == old[s]["success"] and new[s]["attempts"] == old[s]["attempts"] for s in seeds
    )
    return before, now, won, lost, same


def row(label: str, task: str, new: dict[int, dict], old: dict[int, dict]) -> str:
    return f"| {label} | {task} | {len(new)} | " + " | ".join(map(str, counts(new, old))) + " |"


def main() -> None:
    print("| policy | task | scenes | before | now | won | lost | same outcome and attempts |")
    print("|---|---|---|---|---|---|---|---|")
    for folder, label in (("oracle", "oracle"), ("gripper_only", "gripper-only")):
        for f in sorted((HERE / folder).glob("*.json")):
            old = records(RESULTS / "feedforward_check" / folder / f.name)
            print(row(label, f.stem, records(f), old))
    new = records(HERE / "put_knife_500" / "welded.json")
    old = records(RESULTS / "performance" / "predictor_2026-12-20" / "after.json")
    print(row("gripper-only", "put_knife_on_chopping_board", new, old))


if __name__ == "__main__":
    main()

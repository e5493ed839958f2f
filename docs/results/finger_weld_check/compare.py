"""Scene-by-scene comparison of this folder's evaluations with the records they repeat.

Usage: python docs/results/finger_weld_check/compare.py (from the repository root). Prints the
markdown table of README.md. "Before" is the same policy on the same scenes with the fingers
never welded and every object awake: the oracle and gripper-only records of
``../feedforward_check/`` and put_knife's of ``../performance/predictor_2026-12-20/``.
"""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE.parent
sys.path.insert(0, str(RESULTS))
from paired import records, row  # noqa: E402


def main() -> None:
    print("| policy | task | scenes | before | now | won | lost | same outcome and attempts |")
    print("|---|---|---|---|---|---|---|---|")
    for folder, label in (("oracle", "oracle"), ("gripper_only", "gripper-only")):
        for f in sorted((HERE / folder).glob("*.json")):
            print(row(label, f.stem, records(f), records(RESULTS / "feedforward_check" / folder / f.name)))
    new = records(HERE / "put_knife_500" / "welded.json")
    old = records(RESULTS / "performance" / "predictor_2026-12-20" / "after.json")
    print(row("gripper-only", "put_knife_on_chopping_board", new, old))


if __name__ == "__main__":
    main()

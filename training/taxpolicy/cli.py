"""The ``taxpolicy`` command. Each sub-command lives in its own module and registers itself
through ``add_parser(subparsers)``, which returns nothing and sets ``func`` on its parser."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from taxpolicy import __version__, bench, demo_geometry, diagnose, evaluate, quickstart, train

SUBCOMMANDS = [demo_geometry, train, evaluate, diagnose, bench, quickstart]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="taxpolicy",
        description="TAX-Policy on the taxsim Panda simulator: demos, training, rollouts, benchmarks.",
    )
    parser.add_argument("--version", action="version", version=f"taxpolicy {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in SUBCOMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, RuntimeError, FileNotFoundError) as exc:
        print(f"taxpolicy {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

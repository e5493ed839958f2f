"""The ``taxsim`` console script: the simulator's command line, run by the Rust core."""

import signal
import sys

from pytax._native import taxsim_main


def main() -> None:
    """Runs ``taxsim`` with this process's arguments and exits with its code."""
    # Python's SIGINT handler only sets a flag that is checked between bytecodes, and none run
    # while Rust records demos: with it Ctrl-C would wait for the whole run. The default action
    # stops the process at once, as it does the Rust binary.
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    # argv[0] is the script's path (or "-c"); clap shows its file name in the usage line.
    sys.exit(taxsim_main(["taxsim", *sys.argv[1:]]))

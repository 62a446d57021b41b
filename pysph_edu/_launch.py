"""The ``pysph-edu`` command's entry point: light, so that Ctrl-C while numpy, matplotlib
and the compiled core load is answered in one line (exit status 130), not a traceback."""

from __future__ import annotations

import signal
import sys
from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    """Load the command line, then run it."""
    try:
        from .cli import main as cli_main
    except KeyboardInterrupt:
        print("pysph-edu: interrupted", file=sys.stderr)
        return 130
    try:
        code = cli_main(argv)
    except KeyboardInterrupt:  # a second Ctrl-C while a run was writing its checkpoint
        print("pysph-edu: interrupted", file=sys.stderr)
        code = 130
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the answer is given: Ctrl-C while Python
    return code                                   # shuts down changes it no more

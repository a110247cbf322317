"""The ``boomkit`` command's entry point: Ctrl-C is quiet even while the imports load.

Importing numpy and Pinocchio takes a few tenths of a second; a Ctrl-C in that time
would otherwise end in a traceback, before :func:`boomkit.cli.main` could catch it.
"""

from __future__ import annotations

import os
import signal
import sys


def _interrupted(signum: int, frame: object) -> None:
    print("boomkit: interrupted", file=sys.stderr, flush=True)
    # Not sys.exit: an exception raised inside a C extension's import (numpy's, say)
    # comes out as an ImportError with a traceback. Nothing is open or half-written yet.
    os._exit(130)


def run() -> None:
    """Run the command line with Ctrl-C handled from the first instant."""
    previous = signal.signal(signal.SIGINT, _interrupted)
    from boomkit.cli import main  # the slow part

    signal.signal(signal.SIGINT, previous)  # a KeyboardInterrupt from here on
    try:
        code = main()
    except KeyboardInterrupt:  # while the arguments are parsed, before main's own guard
        print("boomkit: interrupted", file=sys.stderr)
        code = 130
    # The work is done and written: a Ctrl-C now would only kill the interpreter's
    # shutdown (Python restores the default handler there) and lose the exit status.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.exit(code)

"""The ``boomkit`` command's entry point: Ctrl-C is quiet even while the imports load.

Importing numpy and Pinocchio takes a few tenths of a second; a Ctrl-C in that time
would otherwise end in a traceback, before :func:`boomkit.cli.main` could catch it.
The console script runs :func:`run`, whose first statement installs a SIGINT handler;
before it, only ``boomkit/__init__.py`` (a few literals: its names load on first use)
and this module's imports (:mod:`signal`; the rest is loaded with the interpreter) have
run. From there on a Ctrl-C ends the command with one line, ``boomkit: interrupted``,
and status 130. Earlier still, while the interpreter itself starts, Python's default
handler is in place and a Ctrl-C ends in a traceback: that window is not boomkit's.

Importing this module installs nothing, nor does ``import boomkit``: only the command
handles signals.

Test hook:
    With ``BOOMKIT_ANNOUNCE_START=1`` in the environment the command says on stderr
    how far its start has come, so that a test can send its signal at a known point
    instead of after a guessed delay:

    - ``boomkit: start: Ctrl-C handled`` (:data:`HANDLER_IN_PLACE`) as soon as the
      handler is installed, before the slow imports;
    - ``boomkit: start: imports done`` (:data:`IMPORTS_DONE`) once they are done and a
      Ctrl-C is a ``KeyboardInterrupt`` again, caught by :func:`run` while the
      arguments are parsed and by :func:`boomkit.cli.main` after.

    The hook changes nothing else.
"""

from __future__ import annotations

import os
import signal
import sys

__all__ = ["ANNOUNCE", "HANDLER_IN_PLACE", "IMPORTS_DONE", "run"]

#: The environment variable of the test hook (set to ``1``).
ANNOUNCE = "BOOMKIT_ANNOUNCE_START"

#: Said on stderr under the test hook once the SIGINT handler is installed.
HANDLER_IN_PLACE = "boomkit: start: Ctrl-C handled"

#: Said on stderr under the test hook once the imports are done.
IMPORTS_DONE = "boomkit: start: imports done"


def _interrupted(signum: int, frame: object) -> None:
    # os.write, not print: the handler can run while the main thread is inside a
    # write to sys.stderr, and a buffered stream refuses a reentrant call.
    os.write(2, b"boomkit: interrupted\n")
    # Not sys.exit: an exception raised inside a C extension's import (numpy's, say)
    # comes out as an ImportError with a traceback. Nothing is open or half-written yet.
    os._exit(130)


def _announce(line: str) -> None:
    """Say ``line`` on stderr when the test hook is on (see the module's docstring)."""
    if os.environ.get(ANNOUNCE) == "1":
        print(line, file=sys.stderr, flush=True)


def run() -> None:
    """Run the command line with Ctrl-C handled from the first instant."""
    # First of all: every statement before this one widens the window of tracebacks.
    previous = signal.signal(signal.SIGINT, _interrupted)
    _announce(HANDLER_IN_PLACE)
    from boomkit.cli import main  # the slow part

    try:
        # Inside the try: a Ctrl-C just after the handler is handed back is caught too.
        signal.signal(signal.SIGINT, previous)  # a KeyboardInterrupt from here on
        _announce(IMPORTS_DONE)
        code = main()
    except KeyboardInterrupt:  # while the arguments are parsed, before main's own guard
        print("boomkit: interrupted", file=sys.stderr)
        code = 130
    # The work is done and written: a Ctrl-C now would only kill the interpreter's
    # shutdown (Python restores the default handler there) and lose the exit status.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.exit(code)

"""Commands the tests run as processes: signalled on what they say, never killed late.

A test that signals a process waits for a line the process writes (or a file it
produces), never for a delay: :class:`Command` reads the process's output in threads
and waits for a line with a generous deadline (:data:`PATIENCE`), which only a hung
process reaches. The process runs in a session of its own and leaving the ``with``
block kills its whole process group — the command and any workers it started — so
that a failed test leaves nothing running to slow the next.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from boomkit.entry import ANNOUNCE, HANDLER_IN_PLACE, IMPORTS_DONE

__all__ = [
    "BOOMKIT",
    "HANDLER_IN_PLACE",
    "IMPORTS_DONE",
    "PATIENCE",
    "Command",
    "group_alive",
    "kill_group",
    "open_in",
    "said",
]

#: What the ``boomkit`` console script runs, wherever (and whether) it is installed.
BOOMKIT = (
    sys.executable,
    "-c",
    "import sys; from boomkit.entry import run; sys.argv[0] = 'boomkit'; sys.exit(run())",
)

#: Seconds to wait for a line, a file or an exit: long enough for a loaded machine; a
#: process that takes longer is hung.
PATIENCE = 60.0


def kill_group(process: subprocess.Popen) -> None:
    """SIGKILL the process group ``process`` leads (started with a session of its own)."""
    with contextlib.suppress(ProcessLookupError):  # every member is gone already
        os.killpg(process.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):
        process.wait(timeout=PATIENCE)


class Command:
    """A process started in its own session, its stdout and stderr read line by line.

    It runs with the entry point's test hook on (:data:`boomkit.entry.ANNOUNCE`), so a
    ``boomkit`` command says on stderr when its Ctrl-C handler is in place
    (:data:`HANDLER_IN_PLACE`) and when its imports are done (:data:`IMPORTS_DONE`).
    Use it in a ``with`` block: leaving the block kills the process group first thing.

    Args:
        argv: the command line (e.g. ``[*BOOMKIT, "study", ...]``).
    """

    def __init__(self, argv: Sequence[str]) -> None:
        self.argv = list(argv)
        self._lines: dict[str, list[str]] = {"stdout": [], "stderr": []}
        self._open = {"stdout": True, "stderr": True}
        self._changed = threading.Condition()
        self.process = subprocess.Popen(
            self.argv,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, ANNOUNCE: "1"},
            start_new_session=True,  # its own process group, killed whole at the end
        )
        self._readers = [
            threading.Thread(target=self._read, args=(name, stream), daemon=True)
            for name, stream in (("stdout", self.process.stdout), ("stderr", self.process.stderr))
        ]
        for reader in self._readers:
            reader.start()

    def __enter__(self) -> Command:
        return self

    def __exit__(self, *exc: object) -> None:
        self.kill()

    @property
    def pid(self) -> int:
        """The process id."""
        return self.process.pid

    def _read(self, name: str, stream) -> None:
        for line in stream:
            with self._changed:
                self._lines[name].append(line)
                self._changed.notify_all()
        with self._changed:
            self._open[name] = False
            self._changed.notify_all()

    def text(self, stream: str = "stderr") -> str:
        """What the process has written to ``stream`` ("stdout" or "stderr") so far."""
        with self._changed:
            return "".join(self._lines[stream])

    def _story(self) -> str:
        """The command, its status and the end of its output, for a failure message."""
        argv = self.argv
        if argv[:3] == list(BOOMKIT):
            argv = ["boomkit", *argv[3:]]
        return (
            f"{' '.join(argv)}: status {self.process.poll()}, "
            f"stdout {self.text('stdout')[-2000:]!r}, stderr {self.text('stderr')[-2000:]!r}"
        )

    def wait_for_line(self, start: str, stream: str = "stderr") -> str:
        """Wait until the process writes a line beginning with ``start``; return it.

        Fails if the stream closes first (the process ended without saying it), or after
        :data:`PATIENCE` seconds.
        """

        def found() -> str | None:
            return next((line for line in self._lines[stream] if line.startswith(start)), None)

        with self._changed:
            self._changed.wait_for(
                lambda: found() is not None or not self._open[stream], timeout=PATIENCE
            )
            line = found()
        if line is None:
            raise AssertionError(f"never said {start!r} on {stream}: {self._story()}")
        return line

    def wait_until(self, condition: Callable[[], bool], what: str) -> None:
        """Wait until ``condition()`` holds (a file the process writes, say).

        Fails, naming ``what``, if the process ends first or after :data:`PATIENCE`
        seconds.
        """
        deadline = time.monotonic() + PATIENCE
        while not condition():
            if self.process.poll() is not None and not condition():
                raise AssertionError(f"ended before {what}: {self._story()}")
            if time.monotonic() > deadline:
                raise AssertionError(f"no {what} within {PATIENCE:g} s: {self._story()}")
            time.sleep(0.05)  # polling (a file): the process says nothing on the way

    def send(self, signum: int) -> None:
        """Send ``signum`` to the process (not to its workers: the command handles it)."""
        self.process.send_signal(signum)

    def finish(self) -> int:
        """Wait for the process to end and its output to be read whole; its status."""
        try:
            code = self.process.wait(timeout=PATIENCE)
        except subprocess.TimeoutExpired:
            raise AssertionError(f"still running after {PATIENCE:g} s: {self._story()}") from None
        for reader in self._readers:
            reader.join(timeout=PATIENCE)
        if any(reader.is_alive() for reader in self._readers):
            raise AssertionError(f"its output is held open by a child: {self._story()}")
        return code

    def kill(self) -> None:
        """Kill the process and everything in its process group; wait for the process."""
        kill_group(self.process)
        # The group is dead, so the pipes close: the readers end (daemons, in any case).
        for reader in self._readers:
            reader.join(timeout=PATIENCE)
        for stream in (self.process.stdout, self.process.stderr):
            if stream is not None and not any(r.is_alive() for r in self._readers):
                stream.close()


def open_in(pid: int, folder: str | os.PathLike) -> list[int]:
    """The sizes [bytes] of the files process ``pid`` has open in ``folder``.

    Named or not: a file opened with ``O_TMPFILE`` (a scratch that gets its name only
    when done) counts too, so a test can wait for what a process is writing before its
    file appears.
    """
    where = str(Path(folder)) + os.sep
    sizes = []
    with contextlib.suppress(OSError):  # the process is gone
        for fd in Path(f"/proc/{pid}/fd").iterdir():
            with contextlib.suppress(OSError):  # that descriptor closed meanwhile
                if str(fd.readlink()).startswith(where):
                    sizes.append(fd.stat().st_size)
    return sizes


def group_alive(pgid: int) -> list[int]:
    """The processes still in process group ``pgid`` (zombies, already dead, left out)."""
    alive = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        with contextlib.suppress(OSError, IndexError, ValueError):
            # pid (comm) state ppid pgrp …: comm may hold spaces and parentheses.
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            if int(fields[2]) == pgid and fields[0] != "Z":
                alive.append(int(entry.name))
    return alive


def said(text: str) -> list[str]:
    """The lines of ``text`` (a command's stderr) but the test hook's announcements."""
    return [line for line in text.splitlines() if line not in (HANDLER_IN_PLACE, IMPORTS_DONE)]

"""Writing results so that nothing is lost: no input overwritten, no file half-written.

* :func:`refuse_overwriting_input`: an output that is one of the inputs (the same file,
  by device and inode, whatever the path says) is refused before anything is written.
* :func:`write_atomically`: a regular file is written to a temporary file in the same
  folder and renamed over the target, so a full disk or a crash leaves the old file
  whole; a device (``/dev/null``, ``/dev/full``) is written in place.
* :class:`ScratchFile`: the file being written, unnamed until it is put in place
  (Linux's ``O_TMPFILE``), so that not even a SIGKILL leaves a scratch file behind.
* :func:`write_checked`: the same, for a file that must pass a check (a URDF loaded
  back) first: the check reads a scratch copy, and only a file that passes replaces
  the target.
* :func:`atomic_stream`: the same for a file written as it comes (a long trajectory):
  on an error or Ctrl-C the temporary file goes, and the old file stays.
* :func:`to_json`: JSON as RFC 8259 has it, with no ``Infinity`` or ``NaN``: a non-finite
  number is written as ``null`` (an unbounded joint limit, a rigid ``EI="inf"``).
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import signal
import stat
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any, TypeVar

import numpy as np

from boomkit.errors import BoomkitError, FileError
from boomkit.numbers import decimal

__all__ = [
    "MAX_INPUT_BYTES",
    "ScratchFile",
    "StagedText",
    "atomic_stream",
    "read_text",
    "refuse_overwriting_input",
    "to_json",
    "write_atomically",
    "write_checked",
]

#: Input files larger than this are refused: a boom description is kilobytes; what is
#: larger is the wrong file (or ``/dev/zero``) and would take minutes and gigabytes.
MAX_INPUT_BYTES = 20_000_000

T = TypeVar("T")


def check_input_file(path: str | Path, what: str) -> Path:
    """A regular, readable file of a sane size, or a one-line reason why not.

    Raises:
        BoomkitError: naming the file and what is wrong with it.
    """
    path = Path(path)
    try:
        info = path.stat()
    except OSError as exc:
        raise BoomkitError(f"{path}: cannot read {what} ({exc.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        raise BoomkitError(f"{path}: not a regular file; give {what} as a file")
    if info.st_size > MAX_INPUT_BYTES:
        raise BoomkitError(
            f"{path}: {info.st_size / 1e6:.0f} MB is too large for {what} (at most "
            f"{MAX_INPUT_BYTES / 1e6:.0f} MB)"
        )
    return path


def read_text(path: str | Path, what: str) -> str:
    """The text of an input file: UTF-8, with or without a byte-order mark.

    Raises:
        BoomkitError: not a regular file, too large, unreadable, or not UTF-8.
    """
    path = check_input_file(path, what)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise BoomkitError(f"{path}: cannot read {what} ({exc.strerror})") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise BoomkitError(
            f"{path}: {what} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
            f"{exc.start}); save it as UTF-8"
        ) from None


def refuse_overwriting_input(
    output: str | Path | None, *inputs: str | Path | None, option: str = "-o"
) -> None:
    """Raise when ``output`` is the same file as one of ``inputs``.

    Every command checks each of its outputs (``-o``, ``--html``, ``--png``) against
    each of its input files here, before any work: the same file by device and inode,
    whatever the paths say (a hard link, a symbolic link, ``./x`` for ``x``).

    Args:
        output: the output file (``None``: not given, nothing to check).
        inputs: the input files (``None`` for an option not given).
        option: the output's option, as the message names it.

    Raises:
        BoomkitError: naming the option and the input it would destroy.
    """
    if output is None:
        return
    try:
        out = Path(output).stat()
    except OSError:
        return  # does not exist yet: cannot be an input
    for given in inputs:
        if given is None:
            continue
        with contextlib.suppress(OSError):
            source = Path(given).stat()
            if (source.st_dev, source.st_ino) == (out.st_dev, out.st_ino):
                raise BoomkitError(
                    f"{option} {output} is the input {given}: writing it would destroy the "
                    "input; give another output file"
                )


class ScratchFile:
    """A file written beside ``path`` and put in place whole, or dropped: never left over.

    On Linux the file has no name while it is written (``O_TMPFILE``): however the
    process ends — SIGKILL, a power cut — nothing is left in the folder, and
    :meth:`place` links it in under a hidden name and renames that over ``path``.
    Where the system or the filesystem lacks ``O_TMPFILE`` it is a hidden file
    ``.NAME.XXXXXXXX`` in the same folder, removed by :meth:`drop` (a SIGKILL leaves it).

    Args:
        path: the file the scratch becomes.

    Attributes:
        file: the binary stream to write.

    Raises:
        OSError: the folder is missing or not writable.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.folder = self.path.parent
        #: The scratch's name in the folder (``None``: unnamed, ``O_TMPFILE``).
        self.name: Path | None = None
        fd = None
        unnamed = getattr(os, "O_TMPFILE", 0)
        if unnamed and Path("/proc/self/fd").is_dir():  # /proc links it in at the end
            # Not every filesystem has O_TMPFILE; any failure falls back to a named file,
            # whose own error (a missing folder) is then the one raised.
            with contextlib.suppress(OSError):
                fd = os.open(self.folder, unnamed | os.O_WRONLY | os.O_CLOEXEC, 0o600)
        if fd is None:
            import tempfile  # here: tempfile takes milliseconds to import

            fd, name = tempfile.mkstemp(prefix=f".{self.path.name}.", dir=self.folder)
            self.name = Path(name)
        self.file = os.fdopen(fd, "wb")

    @property
    def where(self) -> str:
        """A path that opens the scratch, for a writer that opens files itself."""
        return str(self.name) if self.name is not None else f"/proc/self/fd/{self.file.fileno()}"

    def place(self) -> None:
        """Sync the file and put it at ``path``, replacing what is there.

        It gets the mode of the file it replaces, or the one a new file gets (the umask).

        Raises:
            OSError: the file cannot be synced, linked in or renamed (then dropped).
        """
        try:
            self.file.flush()
            os.fsync(self.file.fileno())
            if self.path.is_file():
                mode = self.path.stat().st_mode & 0o7777
            else:
                umask = os.umask(0)
                os.umask(umask)
                mode = 0o666 & ~umask
            os.fchmod(self.file.fileno(), mode)
            if self.name is None:
                import secrets

                name = f".{self.path.name}.{secrets.token_hex(4)}"
                folder = os.open(self.folder, os.O_DIRECTORY | os.O_RDONLY)
                try:
                    # A directory fd makes os.link use linkat() with AT_SYMLINK_FOLLOW,
                    # which links the open file itself (/proc's link names no file).
                    os.link(
                        f"/proc/self/fd/{self.file.fileno()}",
                        name,
                        dst_dir_fd=folder,
                        follow_symlinks=True,
                    )
                finally:
                    os.close(folder)
                self.name = self.folder / name
            self.name.replace(self.path)
            self.name = None
        except OSError:
            self.drop()
            raise
        self.file.close()

    def drop(self) -> None:
        """Close and remove the file (``path`` is left as it was)."""
        with contextlib.suppress(OSError):
            self.file.close()
        if self.name is not None:
            with contextlib.suppress(OSError):
                self.name.unlink()
            self.name = None


def write_atomically(path: str | Path, text: str | bytes, what: str = "the file") -> None:
    """Write ``text`` (or bytes) to ``path`` whole or not at all.

    Raises:
        BoomkitError: the folder is not writable or the disk is full (the old file, if
            any, is left as it was).
    """
    data = text.encode("utf-8") if isinstance(text, str) else text
    with atomic_stream(path, what, binary=True) as staged:
        staged.write(data)


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back (in the main thread) until the block is done.

    The handlers are swapped for ones that note the signal, which is raised again once
    the block is done. (Blocking the signals in the main thread would not do: Arrow's
    threads do not block them, and a signal one of them receives still runs its Python
    handler in the main thread, in the middle of the block.)
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []

    def hold(signum: int, frame: object) -> None:
        caught.append(signum)

    previous = {s: signal.signal(s, hold) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for noted in dict.fromkeys(caught):
            signal.raise_signal(noted)  # to the handler that was in place


@contextlib.contextmanager
def scratch_folder(prefix: str, parent: str | Path | None = None) -> Iterator[Path]:
    """A temporary folder for the block, removed after it however the block ends.

    Made and removed with SIGINT and SIGTERM held back (:func:`signals_deferred`): a
    Ctrl-C (or a SIGTERM, which the command line turns into one) landing inside
    :class:`tempfile.TemporaryDirectory`'s own bookkeeping — after the folder is made but
    before its removal is arranged, or while it is being removed — would leave it behind.

    Args:
        prefix: the start of the folder's name (``boomkit-…-``).
        parent: where to make it; the system's temporary folder when ``None``.
    """
    import tempfile

    with signals_deferred():
        scratch = tempfile.TemporaryDirectory(prefix=prefix, dir=parent)
    try:
        yield Path(scratch.name)
    finally:
        with signals_deferred():
            scratch.cleanup()


def write_checked(
    path: str | Path, text: str, check: Callable[[Path], T], what: str = "the file"
) -> T:
    """Write ``text`` to ``path`` only if a scratch copy of it passes ``check``.

    The check (loading a URDF back, say) reads a copy of the same name in a temporary
    folder; what it raises names ``path``, and ``path`` is left as it was. A file that
    passes is written with :func:`write_atomically`.

    Args:
        path: the target file.
        text: what to write.
        check: called with the scratch copy's path; raises to refuse the text.
        what: the file, as messages name it.

    Returns:
        What ``check`` returned.

    Raises:
        BoomkitError: what ``check`` raised (naming ``path``), or the file cannot be
            written.
    """
    path = Path(path)
    with scratch_folder("boomkit-check-") as folder:
        scratch = folder / (path.name or "file")
        scratch.write_text(text, encoding="utf-8")
        try:
            result = check(scratch)
        except BoomkitError as exc:
            # The message (and the error's data) name the file the user asked for.
            exc.args = tuple(
                a.replace(str(scratch), str(path)) if isinstance(a, str) else a for a in exc.args
            )
            for name, value in vars(exc).items():
                if isinstance(value, str) and str(scratch) in value:
                    setattr(exc, name, value.replace(str(scratch), str(path)))
            raise
    write_atomically(path, text, what)
    return result


class StagedText:
    """A file written as it comes, beside its target (see :func:`atomic_stream`)."""

    def __init__(self, stream: IO[Any]) -> None:
        self._stream = stream
        #: Whether the file is to be published at the end (:meth:`discard` clears it).
        self.keep = True

    def write(self, data: str | bytes) -> None:
        """Add ``data`` to the file (text, or bytes for a binary one)."""
        self._stream.write(data)

    def discard(self) -> None:
        """Publish nothing at the end: the target stays as it was."""
        self.keep = False


@contextlib.contextmanager
def atomic_stream(
    path: str | Path, what: str = "the file", binary: bool = False
) -> Iterator[StagedText]:
    """Write a file as it comes, and have it appear whole or not at all.

    The data go to a :class:`ScratchFile` beside ``path``; at a normal end it is put in
    place over ``path`` (unless :meth:`StagedText.discard` was called); on any exception
    — a refusal, a full disk, Ctrl-C — it is dropped and the exception goes on, the old
    file (if any) left as it was. A device (``/dev/null``) or a pipe, with nothing to
    rename over, is written in place.

    Args:
        path: the target file.
        what: the file, as messages name it.
        binary: bytes are written, not UTF-8 text.

    Raises:
        BoomkitError: the folder is not writable or the disk is full.
    """
    path = Path(path)
    if path.exists() and not path.is_file():
        try:
            with path.open("wb") if binary else path.open("w", encoding="utf-8") as handle:
                yield StagedText(handle)
        except OSError as exc:
            raise BoomkitError(f"{path}: cannot write {what} ({exc.strerror})") from None
        return
    try:
        scratch = ScratchFile(path)
    except OSError as exc:
        raise BoomkitError(f"{path}: cannot write {what} ({exc.strerror})") from None
    stream: IO[Any] = (
        scratch.file if binary else io.TextIOWrapper(scratch.file, encoding="utf-8", newline="")
    )
    try:
        staged = StagedText(stream)
        yield staged
        stream.flush()
        if staged.keep:
            scratch.place()
    except OSError as exc:
        raise BoomkitError(
            f"{path}: cannot write {what} ({exc.strerror}); nothing was changed"
        ) from None
    finally:
        if isinstance(stream, io.TextIOWrapper):
            # The scratch closes its own file; a wrapper left attached would try again.
            with contextlib.suppress(ValueError):
                stream.detach()
        scratch.drop()


def _finite(value: object) -> object:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def to_json(data: object, indent: int | None = 2) -> str:
    """``data`` as strict JSON: non-finite numbers become ``null``."""
    import json  # here, as csv below: a command that writes neither does not load them

    return json.dumps(_finite(data), indent=indent, allow_nan=False)


def check_writable(path: str | Path, option: str) -> None:
    """Refuse, before any work, an output that cannot be written.

    Raises:
        BoomkitError: ``path`` is a folder, or its folder is missing or not writable.
    """
    folder = Path(path).parent
    if Path(path).is_dir() or not folder.is_dir() or not os.access(folder, os.W_OK):
        raise BoomkitError(f"{option} {path}: cannot write there; give a file in a writable folder")


def read_table(
    path: str | Path, what: str, error: type[FileError] = FileError
) -> tuple[list[str], list[list[str]]]:
    """The stripped header and the rows after it of a CSV file; blank lines skipped.

    Raises:
        FileError (or ``error``): unreadable, empty, or a column named twice.
    """
    try:
        text = read_text(path, what)
    except BoomkitError as exc:
        raise error(str(path), str(exc).split(": ", 1)[-1]) from None
    import csv

    rows = [r for r in csv.reader(io.StringIO(text, newline="")) if any(c.strip() for c in r)]
    if not rows:
        raise error(str(path), f"empty file; expected a header and the rows of {what}")
    header = [h.strip() for h in rows[0]]
    repeated = sorted({h for h in header if header.count(h) > 1})
    if repeated:
        raise error(
            str(path), f"column(s) {', '.join(repeated)} appear more than once; keep one of each"
        )
    return header, rows[1:]


def table_numbers(
    path: str | Path,
    header: list[str],
    rows: list[list[str]],
    columns: list[str],
    error: type[FileError] = FileError,
) -> np.ndarray:
    """The finite decimal numbers of ``columns`` in every row, (len(rows), len(columns)).

    Raises:
        FileError (or ``error``): a row of the wrong length, a cell that is not a finite
            number (with row and column), or no rows.
    """
    index = {h: k for k, h in enumerate(header)}
    out = np.empty((len(rows), len(columns)))
    for line, row in enumerate(rows, start=2):
        if len(row) != len(header):
            raise error(str(path), f"row {line} has {len(row)} cells, the header has {len(header)}")
        for k, col in enumerate(columns):
            cell = row[index[col]].strip()
            try:
                value = decimal(cell)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise error(
                    str(path), f"row {line}, column '{col}': '{cell}' is not a finite number"
                )
            out[line - 2, k] = value
    if not rows:
        raise error(str(path), "no rows after the header")
    return out

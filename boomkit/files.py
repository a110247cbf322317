"""Writing results so that nothing is lost: no input overwritten, no file half-written.

* :func:`refuse_overwriting_input`: an output that is one of the inputs (the same file,
  by device and inode, whatever the path says) is refused before anything is written.
* :func:`write_atomically`: a regular file is written to a temporary file in the same
  folder and renamed over the target, so a full disk or a crash leaves the old file
  whole; a device (``/dev/null``, ``/dev/full``) is written in place.
* :func:`atomic_stream`: the same for a file written as it comes (a long trajectory):
  on an error or Ctrl-C the temporary file goes, and the old file stays.
* :func:`to_json`: JSON as RFC 8259 has it, with no ``Infinity`` or ``NaN``: a non-finite
  number is written as ``null`` (an unbounded joint limit, a rigid ``EI="inf"``).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

import numpy as np

from boomkit.errors import BoomkitError, FileError
from boomkit.numbers import decimal

__all__ = [
    "MAX_INPUT_BYTES",
    "StagedText",
    "atomic_stream",
    "read_text",
    "refuse_overwriting_input",
    "to_json",
    "write_atomically",
]

#: Input files larger than this are refused: a boom description is kilobytes; what is
#: larger is the wrong file (or ``/dev/zero``) and would take minutes and gigabytes.
MAX_INPUT_BYTES = 20_000_000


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


def refuse_overwriting_input(output: str | Path, *inputs: str | Path | None) -> None:
    """Raise when ``output`` is the same file as one of ``inputs``.

    Raises:
        BoomkitError: naming the option and the input it would destroy.
    """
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
                    f"-o {output} is the input {given}: writing it would destroy the input; "
                    "give another output file"
                )


def write_atomically(path: str | Path, text: str | bytes, what: str = "the file") -> None:
    """Write ``text`` (or bytes) to ``path`` whole or not at all.

    Raises:
        BoomkitError: the folder is not writable or the disk is full (the old file, if
            any, is left as it was).
    """
    path = Path(path)
    if path.exists() and not path.is_file():
        # A device or a pipe: there is nothing to rename over.
        try:
            with path.open("wb") as handle:
                handle.write(text.encode("utf-8") if isinstance(text, str) else text)
        except OSError as exc:
            raise BoomkitError(f"{path}: cannot write {what} ({exc.strerror})") from None
        return
    folder = path.parent if str(path.parent) else Path()
    try:
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", dir=folder)
    except OSError as exc:
        raise BoomkitError(f"{path}: cannot write {what} ({exc.strerror})") from None
    temporary = Path(name)
    try:
        with os.fdopen(fd, "wb") as stream:
            stream.write(text.encode("utf-8") if isinstance(text, str) else text)
            stream.flush()
            os.fsync(stream.fileno())
        _publish(temporary, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            temporary.unlink()
        raise BoomkitError(
            f"{path}: cannot write {what} ({exc.strerror}); nothing was changed"
        ) from None


def _publish(temporary: Path, path: Path) -> None:
    """Rename a written temporary file over ``path``, keeping the mode ``path`` has."""
    if path.exists():
        temporary.chmod(path.stat().st_mode & 0o7777)
    else:
        umask = os.umask(0)
        os.umask(umask)
        temporary.chmod(0o666 & ~umask)
    temporary.replace(path)


class StagedText:
    """A text file written as it comes, beside its target (see :func:`atomic_stream`)."""

    def __init__(self, stream: IO[str]) -> None:
        self._stream = stream
        #: Whether the file is to be published at the end (:meth:`discard` clears it).
        self.keep = True

    def write(self, text: str) -> None:
        """Add ``text`` to the file."""
        self._stream.write(text)

    def discard(self) -> None:
        """Publish nothing at the end: the target stays as it was."""
        self.keep = False


@contextlib.contextmanager
def atomic_stream(path: str | Path, what: str = "the file") -> Iterator[StagedText]:
    """Write a text file as it comes, and have it appear whole or not at all.

    The text goes to a temporary file in the target's folder; at a normal end it is
    synced and renamed over ``path`` (unless :meth:`StagedText.discard` was called); on
    any exception — a refusal, a full disk, Ctrl-C — it is removed and the exception
    goes on, the old file (if any) left as it was. A device is written in place.

    Raises:
        BoomkitError: the folder is not writable or the disk is full.
    """
    path = Path(path)
    if path.exists() and not path.is_file():
        try:
            with path.open("w", encoding="utf-8") as handle:
                yield StagedText(handle)
        except OSError as exc:
            raise BoomkitError(f"{path}: cannot write {what} ({exc.strerror})") from None
        return
    folder = path.parent if str(path.parent) else Path()
    try:
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", dir=folder)
    except OSError as exc:
        raise BoomkitError(f"{path}: cannot write {what} ({exc.strerror})") from None
    temporary = Path(name)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as stream:
            staged = StagedText(stream)
            yield staged
            stream.flush()
            os.fsync(stream.fileno())
        if staged.keep:
            _publish(temporary, path)
        else:
            temporary.unlink()
    except OSError as exc:
        raise BoomkitError(
            f"{path}: cannot write {what} ({exc.strerror}); nothing was changed"
        ) from None
    finally:
        with contextlib.suppress(OSError):
            temporary.unlink()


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

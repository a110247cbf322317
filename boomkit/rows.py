"""Writers of a study's rows: chunks of arrays (:class:`~boomkit.pipeline.ChunkArrays`) out.

A study hands its writer the header once, then chunk after chunk of arrays
(:func:`boomkit.study.run_study`). :class:`CsvRows` formats them as CSV text, whole rows
whatever fails; :class:`boomkit.parquet.ParquetRows` builds typed columns from the same
arrays. Both write the same numbers: what :func:`as_written` gives is what the CSV's
text reads back as.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import stat
from collections.abc import Sequence
from dataclasses import dataclass
from typing import IO, Protocol, runtime_checkable

import numpy as np

from boomkit.errors import BoomkitError
from boomkit.pipeline import ChunkArrays

__all__ = [
    "ZERO",
    "CsvRows",
    "Layout",
    "RowWriter",
    "StudyWriteError",
    "WholeRows",
    "as_written",
    "load_cell",
]

#: Numbers smaller than this are written as 0 in a study's CSV [SI].
ZERO = 1e-12
#: Significant digits of a study's numbers (``%.10g``).
DIGITS = 10


@dataclass(frozen=True)
class Layout:
    """The columns of a study's rows.

    Attributes:
        header: every column's name, units in the names: ``pose``, the load columns,
            then the chunks' columns.
        loads: per load case, the values of the load columns (``None``: an empty cell,
            a null), in the header's order after ``pose``.
    """

    header: tuple[str, ...]
    loads: tuple[tuple[float | None, ...], ...]

    def __post_init__(self) -> None:
        widths = {len(values) for values in self.loads}
        if len(widths) > 1 or (widths and widths.pop() >= len(self.header)):
            raise ValueError("Layout.loads must give every load case the same load columns")

    @property
    def load_names(self) -> tuple[str, ...]:
        """The load columns' names."""
        width = len(self.loads[0]) if self.loads else 0
        return self.header[1 : 1 + width]


def load_cell(value: float | None) -> str:
    """A load column's CSV cell: ``{value:g}``, empty for ``None`` (URDF masses)."""
    return "" if value is None else f"{value:g}"


def load_as_written(value: float | None) -> float | None:
    """A load value as its CSV cell reads back."""
    return None if value is None else float(load_cell(value))


def as_written(values: np.ndarray) -> np.ndarray:
    """Float values as the CSV writes them and reads them back (``%.10g``, < ZERO as 0).

    Exactly ``float("%.10g" % v)`` for every value, computed with numpy: ``v·10ᵏ`` is
    rounded to an integer of ten digits and divided by the exact power of ten (one
    correctly rounded operation); the few values whose product lies too near a half for
    that to be sure are formatted one by one.

    Args:
        values: any float array.

    Returns:
        A new float64 array of the same shape.
    """
    x = np.asarray(values, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        magnitude = np.abs(x)
        small = magnitude < ZERO
        normal = np.isfinite(x) & ~small
        safe = np.where(normal, magnitude, 1.0)
        k = (DIGITS - 1) - np.floor(np.log10(safe)).astype(np.int64)
        # 10**k is exact for 0 ≤ k ≤ 22; values ≥ 1e10 (k < 0) are divided by 10**-k.
        up = np.power(10.0, np.clip(k, 0, 22))
        down = np.power(10.0, np.clip(-k, 0, 22))
        scaled = safe * up / down
        digits = np.rint(scaled)
        out = np.sign(x) * (digits / up * down)
        doubtful = normal & (
            (np.abs(np.abs(scaled - np.floor(scaled)) - 0.5) < 1e-5)
            | (digits < 10 ** (DIGITS - 1))
            | (digits >= 10**DIGITS)
            | (k > 22)
            | (k < -22)
        )
    out = np.where(normal, out, np.where(small, 0.0, x))
    for i in np.flatnonzero(doubtful).tolist():
        out.flat[i] = float(f"{x.flat[i]:.10g}")
    return out


@runtime_checkable
class RowWriter(Protocol):
    """Where a study's rows go: the header first, then chunk by chunk of arrays.

    Attributes:
        cut: a chunk went out in part (down a pipe, as Ctrl-C came).
    """

    cut: bool

    def write_header(self) -> None:
        """Write the header (before any chunk)."""
        ...

    def write(self, chunk: ChunkArrays, rows_so_far: int) -> None:
        """Write a chunk's rows (``rows_so_far`` written before it)."""
        ...


class StudyWriteError(BoomkitError):
    """The study's output could not be written (a full disk, a closed device)."""


class WholeRows:
    """Text to a stream in whole pieces: whatever fails, a file ends after the last one.

    A full disk mid-write would leave half a row: a regular file is cut back to the end
    of the last piece written whole, and the error says how many rows it holds. What
    went down a pipe cannot be taken back; :attr:`cut` then says a piece went out in part.

    Args:
        out: the text stream (a file, or stdout).
        what: the output, as the error names it ("the CSV", "the sweep").
    """

    def __init__(self, out: IO[str], what: str = "the CSV") -> None:
        self.out = out
        self.what = what
        self.regular = False  # only a regular file can be cut back
        with contextlib.suppress(OSError, ValueError, AttributeError):
            self.regular = stat.S_ISREG(os.fstat(out.fileno()).st_mode)
        self.good = out.tell() if self.regular else 0
        self.started = False
        self.cut = False  # a piece went out in part (a pipe, interrupted)

    def write_text(self, text: str, rows_so_far: int) -> None:
        """Write ``text`` (whole lines) after ``rows_so_far`` rows, whole or not at all.

        Raises:
            StudyWriteError: the stream cannot take it (the file then holds the header
                and ``rows_so_far`` whole rows).
        """
        try:
            self.out.write(text)
            self.out.flush()
        except BrokenPipeError:
            raise  # the reader went away (`| head`): not a failure to report
        except KeyboardInterrupt:
            # Ctrl-C in the middle of a piece: a file is cut back to whole rows; what
            # went down a pipe cannot be taken back, and the summary says so.
            if self.regular:
                self._cut_back()
            else:
                self.cut = True
            raise
        except OSError as exc:
            where = getattr(self.out, "name", "the output")
            if self.regular:
                self._cut_back()
            if not self.started:
                kept = "nothing was written"
            elif self.regular:
                kept = f"it holds the header and {rows_so_far} whole row(s)"
            else:
                kept = f"after the header and {rows_so_far} row(s)"
            raise StudyWriteError(
                f"{where}: cannot write {self.what} ({exc.strerror}); {kept}"
            ) from None
        self.started = True
        if self.regular:
            self.good = self.out.tell()

    def _cut_back(self) -> None:
        with contextlib.suppress(OSError, ValueError):
            self.out.seek(self.good)
            self.out.truncate()


class CsvRows(WholeRows):
    """A study's CSV, chunk by chunk, so that whatever fails it ends after a whole row.

    Numbers are written ``%.10g``, those below :data:`ZERO` as 0 (so that a rerun does
    not flip the sign of 1e-25), counts ``%d``, the load columns ``{value:g}`` (the
    density empty for URDF masses). A full disk mid-chunk would leave half a row: a file
    is cut back to the end of the last chunk written whole, and the error says how many
    rows it holds (:class:`WholeRows`).

    Args:
        out: the text stream (a file, or stdout).
        layout: the columns.
    """

    def __init__(self, out: IO[str], layout: Layout) -> None:
        super().__init__(out, "the CSV")
        self.layout = layout
        # The load cells of each case, after the pose number.
        self.fixed = ["".join("," + load_cell(v) for v in values) for values in layout.loads]

    def write_header(self) -> None:
        """Write the header line."""
        text = io.StringIO()
        csv.writer(text, lineterminator="\n").writerow(self.layout.header)
        self.write_text(text.getvalue(), 0)

    def write(self, chunk: ChunkArrays, rows_so_far: int) -> None:
        """Write a chunk's rows."""
        if chunk.rows:
            self.write_text(self.text(chunk), rows_so_far)

    def text(self, chunk: ChunkArrays) -> str:
        """A chunk's CSV lines, each ended by a newline."""
        fixed = self.fixed[chunk.case]
        pieces: list[list[str]] = [[f"{i}{fixed}" for i in chunk.pose.tolist()]]
        # One format string per run of numeric columns: formatting cell by cell costs
        # more than the physics.
        run: list[np.ndarray] = []
        formats: list[str] = []
        for column in chunk.columns.values():
            if column.dtype == object:
                if run:
                    pieces.append(_formatted(run, formats))
                    run, formats = [], []
                pieces.append(column.tolist())
            elif np.issubdtype(column.dtype, np.integer):
                run.append(column)
                formats.append("%d")
            else:
                run.append(np.where(np.abs(column) < ZERO, 0.0, column))
                formats.append("%.10g")
        if run:
            pieces.append(_formatted(run, formats))
        return "".join([",".join(cells) + "\n" for cells in zip(*pieces, strict=True)])


def _formatted(run: Sequence[np.ndarray], formats: Sequence[str]) -> list[str]:
    """The cells of a run of numeric columns, one comma-joined string per row."""
    fmt = ",".join(formats)
    # Integer columns stacked with floats stay exact (counts far below 2⁵³); ``%d``
    # writes them as integers.
    block = np.column_stack(run)
    return [fmt % tuple(row) for row in block.tolist()]

"""Parquet output of a study: typed columns, units and load cases in the schema, row groups.

A study hands its writer CSV text chunk by chunk (:func:`boomkit.study.run_study`);
:class:`ParquetRows` parses each chunk with pyarrow's CSV reader against a fixed schema
— so a Parquet study holds exactly the numbers its CSV would — and writes them in row
groups as they come, in constant memory. The file is written beside the target and
renamed when closed: an interrupted study (Ctrl-C) is closed properly and reads back
with the rows done; a failed one leaves no file (and an older one as it was).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import signal
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from boomkit.errors import BoomkitError
from boomkit.extras import need

__all__ = ["ParquetRows", "column_type", "column_unit"]

#: Rows gathered before a row group is written (large groups read fastest).
ROW_GROUP = 65_536

#: Unit of a column by the suffix of its name, longest first.
UNITS = (
    ("_kg_m3", "kg/m³"),
    ("_kg_m", "kg/m"),
    ("_kg", "kg"),
    ("_Nm", "N·m"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_m", "m"),
)


def column_unit(name: str) -> str:
    """The unit a study column's name states (empty for counts, flags and ratios)."""
    return next((unit for suffix, unit in UNITS if name.endswith(suffix)), "")


def column_type(name: str) -> str:
    """``int64`` for pose numbers and iteration counts, ``string`` for clamped joints."""
    if name == "pose" or name.endswith("iterations"):
        return "int64"
    if name.endswith("_limited"):
        return "string"
    return "float64"


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back (in the main thread) until the block is done."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = {signal.SIGINT, signal.SIGTERM}
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


class ParquetRows:
    """A study writer to a Parquet file (the interface of the study's CSV writer).

    Args:
        path: the Parquet file.
        metadata: what the schema carries besides the units (boom, theory, load cases),
            JSON-serialisable.
    """

    def __init__(self, path: str | Path, metadata: dict[str, Any]) -> None:
        self.pa = need("pyarrow")
        import pyarrow.csv
        import pyarrow.parquet

        self._csv, self._pq = pyarrow.csv, pyarrow.parquet
        self.path = Path(path)
        self.metadata = metadata
        self.cut = False  # a file, never a pipe: nothing goes out in part
        self.header = ""
        self.schema: Any = None
        self.writer: Any = None
        self.pending: list[Any] = []
        self.pending_rows = 0
        #: Rows taken so far: what the file holds once closed.
        self.rows = 0
        folder = self.path.parent
        try:
            handle, name = tempfile.mkstemp(prefix=f".{self.path.name}.", dir=folder)
        except OSError as exc:
            raise BoomkitError(f"{self.path}: cannot write there ({exc.strerror})") from None
        os.close(handle)
        self.scratch = Path(name)

    def write(self, text: str, rows_so_far: int) -> None:
        """Take the header (the first call) or a chunk of CSV lines."""
        if self.schema is None:
            self.header = text
            names = next(csv.reader(io.StringIO(text)))
            pa = self.pa
            fields = [
                pa.field(n, getattr(pa, column_type(n))(), metadata={"unit": column_unit(n)})
                for n in names
            ]
            meta = {"boomkit": json.dumps(self.metadata, allow_nan=False)}
            self.schema = pa.schema(fields, metadata=meta)
            return
        table = self._csv.read_csv(
            io.BytesIO((self.header + text).encode()),
            convert_options=self._csv.ConvertOptions(
                column_types=self.schema,
                strings_can_be_null=False,
                quoted_strings_can_be_null=False,
            ),
        )
        with _signals_deferred():  # the rows are taken, and counted, together
            self.pending.append(table.cast(self.schema))
            self.pending_rows += table.num_rows
            self.rows += table.num_rows
        if self.pending_rows >= ROW_GROUP:
            self._flush(rows_so_far)

    def _flush(self, rows_so_far: int) -> None:
        if not self.pending:
            return
        tables, self.pending, self.pending_rows = self.pending, [], 0
        # A row group is written whole or not at all: Ctrl-C waits until it is out (a
        # KeyboardInterrupt between writing it and forgetting it would write it twice).
        with _signals_deferred():
            try:
                if self.writer is None:
                    self.writer = self._pq.ParquetWriter(str(self.scratch), self.schema)
                self.writer.write_table(self.pa.concat_tables(tables), row_group_size=ROW_GROUP)
            except OSError as exc:
                self.abort()
                raise BoomkitError(
                    f"{self.path}: cannot write the Parquet file ({exc}); nothing was written"
                ) from None

    def close(self) -> None:
        """Write what is pending, close the file and put it in place."""
        self._flush(0)
        if self.writer is None:
            # No row at all: still a valid file, with the schema.
            self.writer = self._pq.ParquetWriter(str(self.scratch), self.schema)
        self.writer.close()
        self.scratch.replace(self.path)

    def abort(self) -> None:
        """Drop the file being written (the target, if any, is left as it was)."""
        if self.writer is not None:
            with contextlib.suppress(Exception):
                self.writer.close()
        with contextlib.suppress(OSError):
            self.scratch.unlink()

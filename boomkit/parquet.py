"""Parquet output of a study: typed columns, units and load cases in the schema, row groups.

A study hands its writer arrays chunk by chunk (:func:`boomkit.study.run_study`);
:class:`ParquetRows` builds typed columns from them against a fixed schema — the numbers
as the CSV writes them (:func:`boomkit.rows.as_written`), so a Parquet study holds
exactly the numbers its CSV would — and writes them in row groups as they come, in
constant memory. The file is written beside the target — unnamed on Linux, so that
not even a SIGKILL leaves a scratch file — and put in place when closed: an
interrupted study (Ctrl-C) is closed properly and reads back with the rows done; a
failed one leaves no file (and an older one as it was).
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from boomkit.errors import BoomkitError
from boomkit.extras import need
from boomkit.files import ScratchFile, signals_deferred
from boomkit.pipeline import ChunkArrays
from boomkit.rows import Layout, as_written, load_as_written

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


class ParquetRows:
    """A study writer to a Parquet file (a :class:`boomkit.rows.RowWriter`).

    Args:
        path: the Parquet file.
        metadata: what the schema carries besides the units (boom, theory, load cases),
            JSON-serialisable.
        layout: the columns.
    """

    def __init__(self, path: str | Path, metadata: dict[str, Any], layout: Layout) -> None:
        self.pa = need("pyarrow")
        import pyarrow.parquet

        self._pq = pyarrow.parquet
        pa = self.pa
        self.path = Path(path)
        self.layout = layout
        self.cut = False  # a file, never a pipe: nothing goes out in part
        fields = [
            pa.field(n, getattr(pa, column_type(n))(), metadata={"unit": column_unit(n)})
            for n in layout.header
        ]
        meta = {"boomkit": json.dumps(metadata, allow_nan=False)}
        self.schema = pa.schema(fields, metadata=meta)
        #: Per load case, the load columns' values as the CSV writes them.
        self.loads = [[load_as_written(v) for v in values] for values in layout.loads]
        self.writer: Any = None
        self.pending: list[Any] = []
        self.pending_rows = 0
        #: Rows taken so far: what the file holds once closed.
        self.rows = 0
        try:
            # Unnamed until closed (O_TMPFILE on Linux): a killed study leaves no scratch.
            self.scratch = ScratchFile(self.path)
        except OSError as exc:
            raise BoomkitError(f"{self.path}: cannot write there ({exc.strerror})") from None

    def write_header(self) -> None:
        """Nothing to write: the schema goes with the first row group."""

    def _writer(self) -> Any:
        # Arrow opens the scratch by its path and writes natively: a Python file object
        # would run Python code inside a row group's write, where a Ctrl-C (delivered
        # to another thread, so not held back) would cut the row group short.
        return self._pq.ParquetWriter(self.scratch.where, self.schema)

    def table(self, chunk: ChunkArrays) -> Any:
        """A chunk's rows as a table of the file's schema."""
        pa, n = self.pa, chunk.rows
        columns = [pa.array(chunk.pose, pa.int64())]
        for value in self.loads[chunk.case]:
            if value is None:
                columns.append(pa.nulls(n, pa.float64()))
            else:
                columns.append(pa.array(np.full(n, value), pa.float64()))
        types = self.schema.types[len(columns) :]
        for column, kind in zip(chunk.columns.values(), types, strict=True):
            if kind == pa.string():
                columns.append(pa.array(column, pa.string()))
            elif kind == pa.int64():
                columns.append(pa.array(np.asarray(column, dtype=np.int64), pa.int64()))
            else:
                columns.append(pa.array(as_written(column), pa.float64()))
        return pa.Table.from_arrays(columns, schema=self.schema)

    def write(self, chunk: ChunkArrays, rows_so_far: int) -> None:
        """Take a chunk's rows (written in row groups of :data:`ROW_GROUP`)."""
        if not chunk.rows:
            return
        table = self.table(chunk)
        with signals_deferred():  # the rows are taken, and counted, together
            self.pending.append(table)
            self.pending_rows += table.num_rows
            self.rows += table.num_rows
        if self.pending_rows >= ROW_GROUP:
            self._flush(rows_so_far)

    def _flush(self, rows_so_far: int) -> None:
        if not self.pending:
            return
        # A row group is written whole or not at all: Ctrl-C waits until it is out (a
        # KeyboardInterrupt between writing it and forgetting it would write it twice,
        # one between forgetting it and writing it would lose it).
        with signals_deferred():
            tables, self.pending, self.pending_rows = self.pending, [], 0
            try:
                if self.writer is None:
                    self.writer = self._writer()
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
            self.writer = self._writer()
        try:
            self.writer.close()  # the footer; the scratch's own descriptor stays open
            self.scratch.place()
        except OSError as exc:
            self.abort()
            raise BoomkitError(
                f"{self.path}: cannot write the Parquet file ({exc}); nothing was written"
            ) from None

    def abort(self) -> None:
        """Drop the file being written (the target, if any, is left as it was)."""
        if self.writer is not None:
            with contextlib.suppress(Exception):
                self.writer.close()
        self.scratch.drop()

"""Result files of a sweep: an append-only JSON Lines journal, and Parquet from it.

``--out NAME.jsonl`` is itself the journal; ``--out NAME.parquet`` keeps its journal beside
it as ``NAME.parquet.journal.jsonl`` and writes the Parquet file (rows in point order) from
it when the sweep ends, also when it is interrupted; the journal is removed once the sweep is
complete.  Each finished chunk's rows are appended as one line each and flushed to the
operating system at once, so a sweep that is killed loses no finished point.  A line being
written when the process died is incomplete: it is cut off when the file is opened again
(its point is planned again).

``--resume`` reads the rows already there -- the journal when there is one, else the
Parquet file -- and the sweep skips every point whose parameter values (SI, compared
exactly) are in it with the same fixed (``--set``) values.  Without ``--resume`` an existing
file is not overwritten.  Rows are read back as a :class:`pyarrow.Table`, so a file of
millions of rows is summarised without a Python object per row.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from dexlang.errors import UsageError
from dexlang.sweep.point import RESULT_COLUMNS

__all__ = ["ResultFile", "SUFFIXES", "schema", "done_mask", "select"]

SUFFIXES = (".parquet", ".jsonl")

_STRINGS = {"status", "binding_finger", "binding_constraint", "insertion", "insertion_phase", "error"}
_INTEGERS = {"point", "binding_move", "binding_step"}


def schema(parameters: Iterable[tuple[str, bool]]) -> Any:
    """The Arrow schema of a sweep's rows; ``parameters``: (name, is a list of numbers)."""
    import pyarrow as pa

    fields = [pa.field("point", pa.int64())]
    fields += [
        pa.field(name, pa.list_(pa.float64()) if is_list else pa.float64()) for name, is_list in parameters
    ]
    for name in RESULT_COLUMNS:
        kind = pa.string() if name in _STRINGS else pa.int64() if name in _INTEGERS else pa.float64()
        fields.append(pa.field(name, kind))
    return pa.schema(fields)


def _cut_torn_line(path: Path) -> None:
    """Drop an incomplete last line (the process died while writing it)."""
    with path.open("rb+") as f:
        size = f.seek(0, os.SEEK_END)
        if size == 0:
            return
        f.seek(size - 1)
        if f.read(1) == b"\n":
            return
        block = min(size, 1 << 20)
        while True:
            f.seek(size - block)
            data = f.read(block)
            cut = data.rfind(b"\n")
            if cut >= 0 or block == size:
                f.truncate(size - block + cut + 1)
                return
            block = min(size, block * 2)


class ResultFile:
    """The rows of one sweep on disk (``path`` ending in ``.parquet`` or ``.jsonl``)."""

    def __init__(self, path: Path, arrow_schema: Any) -> None:
        if path.suffix not in SUFFIXES:
            raise UsageError(f"--out {path}: the results file must end in .parquet or .jsonl")
        self.path = path
        self.schema = arrow_schema
        self.parquet = path.suffix == ".parquet"
        self.journal = path.with_name(path.name + ".journal.jsonl") if self.parquet else path
        self._out: Any = None

    def exists(self) -> bool:
        """Whether rows of an earlier sweep are there."""
        return self.path.exists() or self.journal.exists()

    def open(self, *, resume: bool) -> Any:
        """Check the file and return the rows already there (a :class:`pyarrow.Table`); the
        journal is created with the first rows appended."""
        if self.exists() and not resume:
            raise UsageError(
                f"--out {self.path}: the file exists\nhint: --resume completes that sweep; "
                "or remove the file, or choose another name"
            )
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if self.parquet and self.path.exists() and not self.journal.exists():
                self._journal_from_parquet()
            if self.journal.exists():
                _cut_torn_line(self.journal)
            rows = self.read()
        except OSError as exc:
            raise UsageError(f"--out {self.path}: {exc.strerror}") from None
        return rows

    def _journal_from_parquet(self) -> None:
        import pyarrow.parquet as pq

        rows = pq.read_table(self.path).to_pylist()
        with self.journal.open("w", encoding="utf-8") as out:
            out.writelines(json.dumps(row) + "\n" for row in rows)

    def read(self) -> Any:
        """Every row in the file (an empty table when there is none)."""
        import pyarrow.json as pj
        import pyarrow.parquet as pq

        if self.journal.exists() and self.journal.stat().st_size > 0:
            with self.journal.open(encoding="utf-8") as f:
                first = f.readline()
            try:
                self._check_columns(list(json.loads(first)))
                table = pj.read_json(self.journal, parse_options=pj.ParseOptions(explicit_schema=self.schema))
            except (ValueError, AttributeError) as exc:  # pyarrow's ArrowInvalid is a ValueError
                raise UsageError(
                    f"--out {self.path}: {self.journal.name} holds no rows of a sweep ({exc})"
                ) from None
        elif self.path.exists() and self.parquet:
            table = pq.read_table(self.path)
            self._check_columns(table.column_names)
        else:
            return self.schema.empty_table()
        return table.select(self.schema.names).cast(self.schema)

    def _check_columns(self, names: list[str]) -> None:
        if sorted(names) != sorted(self.schema.names):
            raise UsageError(
                f"--out {self.path}: it holds another sweep (columns {', '.join(names)})"
                "\nhint: sweep the same names with --resume, or write to another file"
            )

    def append(self, rows: list[dict[str, Any]]) -> None:
        """Append rows (one line each) and flush them to the operating system."""
        if self._out is None:
            self._out = self.journal.open("a", encoding="utf-8")
        self._out.write("".join(json.dumps(row) + "\n" for row in rows))
        self._out.flush()

    def close(self, *, complete: bool) -> None:
        """Close the journal; for Parquet write the file from it, and remove the journal when
        the sweep is ``complete``."""
        if self._out is not None:
            self._out.close()
            self._out = None
        if not self.parquet or not self.journal.exists():
            return
        import pyarrow.parquet as pq

        table = self.read()
        table = table.sort_by("point")
        part = self.path.with_name(self.path.name + ".part")
        pq.write_table(table, part)
        os.replace(part, self.path)
        if complete:
            self.journal.unlink(missing_ok=True)


def _void_rows(values: np.ndarray) -> np.ndarray:
    values = np.ascontiguousarray(np.asarray(values, dtype=float) + 0.0)  # -0.0 is 0.0
    return values.view(np.dtype((np.void, values.dtype.itemsize * values.shape[1]))).ravel()


def _matching(table: Any, fixed: dict[str, Any]) -> np.ndarray:
    """Which rows of ``table`` have the ``fixed`` values."""
    keep = np.ones(table.num_rows, dtype=bool)
    for name, value in fixed.items():
        column = table.column(name)
        if isinstance(value, list):
            keep &= np.array([c == value for c in column.to_pylist()], dtype=bool)
        else:
            keep &= column.to_numpy(zero_copy_only=False) == value
    return keep


def _swept(table: Any, names: list[str]) -> np.ndarray:
    return np.column_stack([table.column(n).to_numpy(zero_copy_only=False) for n in names])


def done_mask(points: np.ndarray, table: Any, names: list[str], fixed: dict[str, Any]) -> np.ndarray:
    """Which of ``points`` (n x k, SI, columns ``names``) have a row in ``table`` with the
    same ``fixed`` values."""
    if table.num_rows == 0 or len(points) == 0:
        return np.zeros(len(points), dtype=bool)
    done = _swept(table, names)[_matching(table, fixed)]
    return np.isin(_void_rows(points), _void_rows(done))


def select(table: Any, points: np.ndarray, names: list[str], fixed: dict[str, Any]) -> Any:
    """The rows of ``table`` that are ``points`` with the ``fixed`` values (a file may hold
    rows of other sweeps too)."""
    if table.num_rows == 0:
        return table
    mine = _matching(table, fixed) & np.isin(_void_rows(_swept(table, names)), _void_rows(points))
    return table.filter(mine)

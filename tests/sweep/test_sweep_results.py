"""Result files: the journal, torn lines, Parquet from it, and which points are done."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from dexlang.errors import UsageError
from dexlang.sweep.point import RESULT_COLUMNS
from dexlang.sweep.results import ResultFile, done_mask, schema, select

SCHEMA = schema([("x", False), ("mu", False)])


def _row(point: int, x: float, mu: float = 0.4, status: str = "ok") -> dict[str, Any]:
    row: dict[str, Any] = {"point": point, "x": x, "mu": mu, **dict.fromkeys(RESULT_COLUMNS)}
    row.update(status=status, least_margin=0.1 * point, binding_step=point, wall_time=0.01)
    return row


def test_the_schema() -> None:
    s = schema([("err_x", False), ("start", True)])
    assert s.names == ["point", "err_x", "start", *RESULT_COLUMNS]
    assert s.field("start").type == pa.list_(pa.float64())
    assert {s.field(n).type for n in ("status", "binding_finger", "error")} == {pa.string()}
    assert {s.field(n).type for n in ("point", "binding_move", "binding_step")} == {pa.int64()}


def test_jsonl_rows_are_appended_and_read_back(tmp_path: Path) -> None:
    f = ResultFile(tmp_path / "r.jsonl", SCHEMA)
    assert f.open(resume=False).num_rows == 0
    assert not (tmp_path / "r.jsonl").exists()  # created with the first rows
    f.append([_row(0, 0.0), _row(1, 0.001)])
    f.append([_row(2, 0.002, status="failed")])
    lines = (tmp_path / "r.jsonl").read_text().splitlines()
    assert [json.loads(line)["point"] for line in lines] == [0, 1, 2]
    table = f.read()
    assert table.schema == SCHEMA
    assert table.column("status").to_pylist() == ["ok", "ok", "failed"]
    assert table.column("error").to_pylist() == [None, None, None]
    f.close(complete=True)
    assert (tmp_path / "r.jsonl").exists()


def test_an_existing_file_needs_resume(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    path.write_text(json.dumps(_row(0, 0.0)) + "\n")
    with pytest.raises(UsageError) as err:
        ResultFile(path, SCHEMA).open(resume=False)
    assert str(err.value) == (
        f"--out {path}: the file exists\n"
        "hint: --resume completes that sweep; or remove the file, or choose another name"
    )


def test_a_torn_last_line_is_cut_off_on_resume(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    good = json.dumps(_row(0, 0.0)) + "\n" + json.dumps(_row(1, 0.001)) + "\n"
    path.write_text(good + json.dumps(_row(2, 0.002))[:40])  # killed while writing the third
    f = ResultFile(path, SCHEMA)
    table = f.open(resume=True)
    assert table.column("point").to_pylist() == [0, 1]
    assert path.read_text() == good
    f.append([_row(2, 0.002)])
    assert f.read().column("point").to_pylist() == [0, 1, 2]


def test_a_file_of_another_sweep_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    other = {k: v for k, v in _row(0, 0.0).items() if k != "mu"} | {"err_phi": 0.0}
    path.write_text(json.dumps(other) + "\n")
    with pytest.raises(UsageError) as err:
        ResultFile(path, SCHEMA).open(resume=True)
    assert str(err.value).startswith(f"--out {path}: it holds another sweep (columns point, x, status, ")
    assert str(err.value).endswith("\nhint: sweep the same names with --resume, or write to another file")
    path.write_text("not json\n")
    with pytest.raises(UsageError) as err:
        ResultFile(path, SCHEMA).open(resume=True)
    assert str(err.value).startswith(f"--out {path}: r.jsonl holds no rows of a sweep (")


def test_parquet_is_written_from_its_journal(tmp_path: Path) -> None:
    path = tmp_path / "r.parquet"
    journal = tmp_path / "r.parquet.journal.jsonl"
    f = ResultFile(path, SCHEMA)
    f.open(resume=False)
    f.append([_row(3, 0.003), _row(1, 0.001)])
    assert journal.exists() and not path.exists()
    f.close(complete=False)  # interrupted: Parquet written, journal kept for --resume
    assert pq.read_table(path).column("point").to_pylist() == [1, 3]
    assert journal.exists()
    g = ResultFile(path, SCHEMA)
    assert g.open(resume=True).num_rows == 2
    g.append([_row(0, 0.0), _row(2, 0.002)])
    g.close(complete=True)
    table = pq.read_table(path)
    assert table.schema == SCHEMA
    assert table.column("point").to_pylist() == [0, 1, 2, 3]  # in point order
    assert not journal.exists()
    h = ResultFile(path, SCHEMA)  # resuming a finished Parquet file: its rows, kept
    assert h.open(resume=True).column("point").to_pylist() == [0, 1, 2, 3]
    h.close(complete=True)
    assert pq.read_table(path).num_rows == 4


def test_bad_suffix() -> None:
    with pytest.raises(UsageError) as err:
        ResultFile(Path("r.csv"), SCHEMA)
    assert str(err.value) == "--out r.csv: the results file must end in .parquet or .jsonl"


def test_points_done_are_matched_by_their_values_and_the_fixed_ones() -> None:
    rows = [_row(0, 0.0), _row(1, -0.001), _row(2, 0.002, mu=0.5), _row(3, 0.1 + 0.2)]
    table = pa.Table.from_pylist(rows, schema=SCHEMA)
    points = np.array([[-0.0], [-0.001], [0.002], [0.3], [0.30000000000000004]])
    assert done_mask(points, table, ["x"], {"mu": 0.4}).tolist() == [True, True, False, False, True]
    assert done_mask(points, table, ["x"], {"mu": 0.5}).tolist() == [False, False, True, False, False]
    assert done_mask(points, table.slice(0, 0), ["x"], {}).tolist() == [False] * 5
    assert select(table, points[:2], ["x"], {"mu": 0.4}).column("point").to_pylist() == [0, 1]

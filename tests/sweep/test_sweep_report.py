"""What a person reads after a sweep: the summary and the figures."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.image as mpimg
import numpy as np
import pyarrow as pa
import pytest

from dexlang.sweep.plots import OUTCOME_COLOURS, sweep_grid, write_plots
from dexlang.sweep.point import OUTCOMES, RESULT_COLUMNS
from dexlang.sweep.results import schema
from dexlang.sweep.space import parse_range
from dexlang.sweep.summary import summary

X = parse_range("err_x=-2mm..2mm:3")
MU = parse_range("mu=0.2..0.6:2")


def _row(
    point: int, x: float, mu: float, status: str, margin: float | None, insertion: str | None
) -> dict[str, Any]:
    row: dict[str, Any] = {"point": point, "err_x": x, "mu": mu, **dict.fromkeys(RESULT_COLUMNS)}
    row.update(status=status, least_margin=margin, insertion=insertion, wall_time=0.5)
    if margin is not None:
        row.update(binding_move=2, binding_step=10 + point, binding_finger="f2", binding_constraint="cone x+")
        row["torque_ratio"] = 0.1 * (point + 1)
    if status == "failed":
        row["error"] = (
            "a fingertip is out of reach" if point % 2 else "the guard did not fire\nclosest: 0.1 N"
        )
    return row


def _table() -> Any:
    rows = [
        _row(0, -0.002, 0.2, "failed", None, None),
        _row(1, -0.002, 0.6, "failed", 0.05, None),
        _row(2, 0.0, 0.2, "ok", 0.4, "inserted"),
        _row(3, 0.0, 0.6, "ok", 0.9, "inserted"),
        _row(4, 0.002, 0.2, "infeasible", -0.3, "inserted"),
        _row(5, 0.002, 0.6, "ok", 0.2, "wedge"),
    ]
    return pa.Table.from_pylist(rows, schema=schema([("err_x", False), ("mu", False)]))


def test_summary() -> None:
    assert summary(_table(), [X, MU], "s.parquet").splitlines() == [
        "6 points in s.parquet; planning took 3.0 s in all, 0.500 s per point",
        "outcome     points margin min    median       max  (least margin per point, N)",
        "ok               2     0.4000    0.6500    0.9000",
        "jam              1     0.2000    0.2000    0.2000",
        "infeasible       1    -0.3000   -0.3000   -0.3000",
        "failed           2     0.0500    0.0500    0.0500",
        "status: ok 3, failed 2, infeasible 1",
        "insertion: inserted 3, none 2, wedge 1",
        "least margin -0.3 N at err_x = 2 mm, mu = 0.2 (move 2, step 14, finger f2, cone x+)",
        "largest torque ratio 0.6 (1 = at the limit) at err_x = 2 mm, mu = 0.6",
        "failed: 1 x the guard did not fire",
        "failed: 1 x a fingertip is out of reach",
    ]
    assert summary(_table().slice(0, 0), [X, MU], "s.parquet") == "no points in s.parquet"


def test_a_grid_of_two_parameters() -> None:
    grid = sweep_grid(_table(), [X, MU])
    assert grid is not None
    assert grid.x.tolist() == [-2.0, 0.0, 2.0]  # mm, as the user wrote the range
    assert grid.y.tolist() == [0.2, 0.6]
    assert np.array_equal(grid.margin, [[np.nan, 0.4, -0.3], [0.05, 0.9, 0.2]], equal_nan=True)
    names = [[OUTCOMES[c] for c in row] for row in grid.outcome]
    assert names == [["failed", "ok", "infeasible"], ["failed", "ok", "jam"]]
    assert sweep_grid(_table().slice(0, 5), [X, MU]) is None  # a hole: not a grid


def _has_colour(image: np.ndarray, colour: str) -> bool:
    from matplotlib.colors import to_rgb

    rgb = np.asarray(to_rgb(colour))
    return bool((np.abs(image[:, :, :3] - rgb).max(axis=2) < 0.02).any())


@pytest.mark.slow
def test_figures(tmp_path: Path) -> None:
    (two,) = write_plots(_table(), [X, MU], tmp_path / "two")
    assert two == tmp_path / "two" / "margin_map.png"
    image = mpimg.imread(two)
    assert image.shape[1] > 1000
    for kind in OUTCOMES:  # every outcome has its region
        assert _has_colour(image, OUTCOME_COLOURS[kind]), kind
    one_table = _table().filter(pa.array([r == 0.2 for r in _table().column("mu").to_pylist()]))
    (one,) = write_plots(one_table, [X], tmp_path / "one")
    assert one.name == "margin.png"
    image = mpimg.imread(one)
    assert _has_colour(image, OUTCOME_COLOURS["ok"])
    assert _has_colour(image, OUTCOME_COLOURS["infeasible"])
    assert _has_colour(image, OUTCOME_COLOURS["failed"])  # the cross of the point without margin
    assert not _has_colour(image, OUTCOME_COLOURS["jam"])

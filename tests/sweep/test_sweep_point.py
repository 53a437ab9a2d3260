"""One point: its row read from the plan's records, failures as rows, and chunk sizes."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from sweep_testlib import QUICK, expected_plan

from dexlang.compiler import compile_file
from dexlang.dimensions import ANGLE, LENGTH
from dexlang.plan import read_plan
from dexlang.runtime import plan_program
from dexlang.sweep.bundle import Prepared, make_bundle
from dexlang.sweep.engine import MAX_CHUNK, ChunkSizer
from dexlang.sweep.point import (
    RESULT_COLUMNS,
    PointResult,
    SweepJob,
    evaluate_chunk,
    outcome,
    row_from_plan,
    torque_ratio,
)


def _ratio(taus: list[Any], limits: list[Any]) -> float | None:
    """torque_ratio of per-step joint torques (NaN: a finger without contact) and limits."""
    return torque_ratio(np.array(taus, dtype=float).reshape(-1, len(limits)), np.array(limits, dtype=float))


def test_torque_ratio_against_the_limit_on_the_torques_side() -> None:
    nan = math.nan
    limits = [[-1.0, 2.0], [-0.5, 0.5], [-1.0, 1.0]]  # two joints of one finger, one of another
    assert _ratio([[1.5, 0.1, nan]], limits) == 0.75  # 1.5 of +2
    assert _ratio([[-0.9, 0.1, nan]], limits) == pytest.approx(0.9)  # -0.9 of -1
    assert _ratio([[0.2, -0.45, 0.3], [0.0, 0.0, -1.2]], limits) == pytest.approx(1.2)
    zero = [[0.0, 1.0], [-1.0, 1.0], [0.0, 0.0]]
    assert _ratio([[0.0, 0.0, 0.0]], zero) == 0.0
    assert _ratio([[-0.1, 0.0, nan]], zero) == math.inf  # a torque against a zero limit
    assert _ratio([], limits) is None
    assert _ratio([[nan, nan, nan]], limits) is None  # no finger in contact


def test_the_row_of_a_real_plan() -> None:
    plan = expected_plan(-0.003, math.radians(4))
    row = row_from_plan(read_plan(plan))
    margins = [s["margin"] for s in plan["steps"]]
    k = margins.index(min(margins))
    assert row["status"] == "ok"
    assert row["least_margin"] == min(margins)
    assert (row["binding_step"], row["binding_move"]) == (k, 0)
    assert row["binding_finger"] == plan["steps"][k]["binding"]["finger"] in ("f1", "f2", "f3")
    assert row["binding_constraint"] == plan["steps"][k]["binding"]["row_name"]
    (wedge,) = [e for e in plan["moves"][0]["events"] if e["kind"] == "wedge"]
    assert (row["insertion"], row["insertion_phase"], row["insertion_depth"]) == (
        "wedge",
        "two_point",
        wedge["depth"],
    )
    assert 0.0 < row["torque_ratio"] < 1.0
    assert row["error"] is None
    infeasible = expected_plan(-0.005, -math.radians(4))
    assert row_from_plan(read_plan(infeasible))["status"] == infeasible["status"] == "infeasible"
    assert row_from_plan(read_plan(infeasible))["least_margin"] < 0


def test_the_row_of_a_plan_that_failed_before_its_first_step() -> None:
    row = row_from_plan(read_plan(expected_plan(-0.008, 0.0)))
    assert row == {
        "status": "failed",
        "least_margin": None,
        "binding_move": None,
        "binding_step": None,
        "binding_finger": None,
        "binding_constraint": None,
        "insertion": None,
        "insertion_phase": None,
        "insertion_depth": None,
        "torque_ratio": None,
        "error": "the peg misses the chamfer and lands on the block's top face",
    }


def test_an_exception_in_a_point_is_an_error_row_and_the_chunk_goes_on() -> None:
    job = SweepJob(make_bundle(QUICK, Prepared(QUICK)), "bogus", ("err_x", "err_phi"), (LENGTH, ANGLE))
    with pytest.raises(ValueError) as raised:  # not a DexError: a bug, as far as a sweep can tell
        plan_program(compile_file(QUICK), "bogus")
    results = evaluate_chunk(job, [(0, (0.0, 0.0)), (1, (0.001, 0.0))])
    assert [r.row["point"] for r in results] == [0, 1]
    for r in results:
        assert list(r.row) == ["point", "err_x", "err_phi", *RESULT_COLUMNS]
        assert r.row["status"] == "error"
        assert r.row["error"] == f"ValueError: {raised.value}"
        assert r.row["wall_time"] > 0
        assert r.plan is None


def test_kept_plans_travel_with_their_rows() -> None:
    job = SweepJob(
        make_bundle(QUICK, Prepared(QUICK)), "lp", ("err_x", "err_phi"), (LENGTH, ANGLE), keep_plans=True
    )
    (result,) = evaluate_chunk(job, [(7, (0.002, 0.0))])
    assert result.plan is not None
    assert result.plan["program"] == str(QUICK)
    assert result.row["least_margin"] == min(s["margin"] for s in result.plan["steps"])


@pytest.mark.parametrize(
    ("status", "insertion", "kind"),
    [
        ("ok", "inserted", "ok"),
        ("ok", None, "ok"),
        ("ok", "jam", "jam"),
        ("ok", "wedge", "jam"),
        ("infeasible", "wedge", "infeasible"),
        ("infeasible", None, "infeasible"),
        ("failed", "jam", "failed"),
        ("error", None, "failed"),
    ],
)
def test_outcomes(status: str, insertion: str | None, kind: str) -> None:
    assert outcome(status, insertion) == kind


def _done(seconds: float, n: int) -> list[PointResult]:
    return [PointResult({"wall_time": seconds}) for _ in range(n)]


def test_chunks_grow_to_about_a_second_of_planning_and_shrink_at_the_end() -> None:
    sizer = ChunkSizer(seconds=1.0)
    assert sizer.size(10_000, threads=2) == 1  # nothing measured yet
    sizer.observe(_done(0.02, 10))
    assert sizer.mean == pytest.approx(0.02)
    assert sizer.size(10_000, threads=2) == 50
    assert sizer.size(60, threads=2) == 15  # the rest over twice the threads
    assert sizer.size(3, threads=2) == 1
    sizer.observe(_done(0.3, 500))  # slower points: smaller chunks (the mean follows the last 50 or so)
    assert sizer.mean == pytest.approx(0.3, rel=1e-3)
    assert sizer.size(10_000, threads=2) == 4
    large = ChunkSizer(seconds=1.0)
    large.observe(_done(0.01, 10))
    assert large.size(10**7, threads=2) == 100  # 1 s of 10 ms points
    assert large.size(10**7, threads=200) == 100
    assert large.size(10**7, threads=1000) == 500  # 5 s: 200 tasks a second, the scheduler 20 % busy
    fast = ChunkSizer(seconds=1.0)
    fast.observe(_done(1e-7, 5))
    assert fast.size(10**7, threads=1) == MAX_CHUNK

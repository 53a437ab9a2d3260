"""Sensor readings recomputed from the plan's records (dexlang.runtime.readings) against what the
executor saw: the guard fires where its comparison crosses the threshold, the environment
wrench is zero before contact, and during an insertion it is the Whitney simulator's reaction
moved from the peg's tip to the object's origin; a plan read back from its file reads the same."""

from pathlib import Path

import numpy as np
import pytest

from dexlang.plan import read_plan
from dexlang.runtime.readings import comparisons, guard_series, plan_environment_wrenches

ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = Path(__file__).parent / "programs"


def guarded(plan) -> list:
    return [m for m in plan.moves if m.kind == "GUARDED_MOVE"]


@pytest.mark.slow
@pytest.mark.parametrize(
    "path",
    [
        PROGRAMS / "guarded_table.dex",
        ROOT / "programs" / "peg_in_hole.dex",
        ROOT / "programs" / "table_approach.dex",
    ],
    ids=lambda p: p.name,
)
def test_the_guard_fires_where_the_recomputed_condition_starts_to_hold(planned, path):
    plan = planned(path)
    for move in guarded(plan):
        (fired,) = [e for e in move.events if e.kind == "guard_fired"]
        series = guard_series(plan, move)
        assert series is not None and fired.step == move.last_step
        assert series.t[-1] == pytest.approx(fired.t, abs=1e-12)
        # the condition's margin: negative on every step before, zero (located to 1e-9 s) at the end
        assert np.all(series.margin[:-1] < 0.0)
        assert 0.0 <= series.margin[-1] < 1e-6
        # some comparison that decides it sits on its threshold
        at_end = np.abs(series.values[:, -1] - [c.threshold for c in series.comparisons])
        assert at_end.min() < 1e-6


def test_the_guard_of_the_table_program_reads_object_fz(planned):
    plan = planned(PROGRAMS / "guarded_table.dex")
    (move,) = guarded(plan)
    series = guard_series(plan, move)
    (comparison,) = series.comparisons
    assert comparison.text == "object.fz > 300 mN" and comparison.threshold == pytest.approx(0.3)
    assert series.values[0, -1] == pytest.approx(0.3, abs=1e-6) and series.held[0, -1]
    # the ball (r = 30 mm, centre at -160 mm) reaches the table at -200 mm after 10 mm at 10 mm/s:
    # no reading before 1 s, then the 20 N/mm table pushes up 0.3 N after another 15 um
    touching = series.t - move.t_start > 1.0 + 1e-9
    assert np.all(series.values[0, ~touching] == pytest.approx(0.0, abs=1e-12))
    assert series.t[-1] - move.t_start == pytest.approx(1.0 + 0.3 / 20e3 / 0.01, abs=1e-6)


@pytest.mark.slow
def test_compound_conditions_come_back_from_the_plan_file(plan_json):
    data = plan_json(ROOT / "programs" / "table_approach.dex")
    plan = read_plan(data)
    (move, *_) = guarded(plan)
    assert move.sensor.timeout == data["moves"][move.index]["sensor"]["timeout"]
    assert [c.text for c in comparisons(move.sensor.condition)] == [
        "object.fz > 300 mN",
        "finger(f1).magnitude > 10 N",
        "joint(f1, 2).torque > 0.8 N*m",
    ]
    assert comparisons(move.sensor.condition)[0].span.line == data["moves"][move.index]["line"] + 2
    series = guard_series(plan, move)
    step = data["steps"][move.last_step]
    f1 = next(c for c in step["contacts"] if c["finger"] == "f1")
    assert series.values[1, -1] == pytest.approx(np.linalg.norm(f1["force"]), rel=1e-12)
    assert series.values[2, -1] == pytest.approx(step["joint_torques"][0][1], rel=1e-12)


def test_the_environment_wrench_is_the_insertion_reaction_about_the_object_origin(planned, plan_json):
    path = ROOT / "programs" / "peg_in_hole.dex"
    plan = plan_json(path)
    wrenches = plan_environment_wrenches(planned(path))
    np.testing.assert_array_equal(wrenches, plan_environment_wrenches(read_plan(plan)))
    free, _, insert = plan["moves"]
    np.testing.assert_allclose(wrenches[free["first_step"] : free["last_step"] + 1], 0.0, atol=1e-12)
    half_length = plan["object"]["length"] / 2.0
    rows = [k for k in range(insert["first_step"], insert["last_step"] + 1) if plan["steps"][k]["insertion"]]
    assert len(rows) > 100
    for k in rows:
        w = wrenches[k]
        sim = plan["steps"][k]["insertion"]
        # planar insertion in the x-z plane of the hole (the peg tilted a degree or so)
        assert abs(w[1]) < 1e-9 and abs(w[3]) < 1e-9 and abs(w[5]) < 1e-9
        assert w[0] == pytest.approx(sim["fx"], abs=0.03 * np.hypot(sim["fx"], sim["fz"]) + 1e-9)
        assert w[2] == pytest.approx(sim["fz"], abs=0.03 * np.hypot(sim["fx"], sim["fz"]) + 1e-9)
        # the simulator's moment is about the peg's tip, half a length below the origin
        assert w[4] == pytest.approx(sim["my"] - half_length * sim["fx"], abs=5e-4)

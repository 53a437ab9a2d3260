"""Parameter spaces: ``--param`` and ``--set`` read with the language's units, grids, Sobol'."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import qmc

from dexlang.dimensions import ANGLE, DIMENSIONLESS, LENGTH, LINEAR_STIFFNESS
from dexlang.errors import UsageError
from dexlang.semantics.evaluate import evaluate
from dexlang.sweep.space import grid, parse_fixed, parse_range, sobol
from dexlang.syntax.parser import parse_expression


def _value(text: str) -> float:
    """What the language makes of a literal."""
    return float(evaluate(parse_expression(text), {}).value)


def test_range_in_the_languages_units() -> None:
    r = parse_range("err_x=-5mm..5mm:21")
    assert (r.name, r.lo, r.hi, r.n, r.dim, r.unit) == ("err_x", -0.005, 0.005, 21, LENGTH, "mm")
    values = r.values()
    # each value is exactly the language's value of its literal: -5 mm, -4.5 mm, ..., 5 mm
    assert values == [_value(f"{-5 + k / 2:g} mm") for k in range(21)]
    assert r.shown(values[3]) == "-3.5 mm"


def test_range_units_and_spacing() -> None:
    phi = parse_range("err_phi=-7 deg..7deg:3")
    assert phi.dim == ANGLE
    assert phi.unit == "deg"
    assert phi.values() == [_value("-7 deg"), 0.0, _value("7 deg")]
    assert parse_range("mu=0.2..0.6:9").values()[3] == _value("0.35") != 0.2 + 3 * 0.05
    mu = parse_range("mu=0.2..0.6:9")
    assert (mu.dim, mu.unit) == (DIMENSIONLESS, "")
    assert mu.shown(0.25) == "0.25"
    k = parse_range("k=0.5N/mm..2 N/mm:4")
    assert (k.dim, k.unit, k.lo, k.hi) == (LINEAR_STIFFNESS, "N/mm", 500.0, 2000.0)
    assert parse_range("d=-(1 + 2) mm..3mm:2").lo == pytest.approx(-0.003)
    assert parse_range("x=-5mm..5mm", need_count=False).n is None


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("err_x", "--param err_x: expected NAME=LO..HI:N, e.g. err_x=-5mm..5mm:21"),
        ("2x=1..2:3", "--param 2x=1..2:3: expected NAME=LO..HI:N, e.g. err_x=-5mm..5mm:21"),
        ("err_x=-1mm:3", "--param err_x=-1mm:3: expected NAME=LO..HI:N, e.g. err_x=-5mm..5mm:21"),
        (
            "err_x=-1mm..1mm",
            "--param err_x=-1mm..1mm: how many values? expected NAME=LO..HI:N, e.g. err_x=-5mm..5mm:21",
        ),
        (
            "err_x=-1mm..1mm:1",
            "--param err_x=-1mm..1mm:1: N must be a whole number of at least 2 (for one value use --set NAME=VALUE)",
        ),
        (
            "err_x=-1mm..1mm:2.5",
            "--param err_x=-1mm..1mm:2.5: N must be a whole number of at least 2 (for one value use --set NAME=VALUE)",
        ),
        ("err_x=1mm..-1mm:3", "--param err_x=1mm..-1mm:3: LO must be below HI"),
        ("err_x=1mm..1mm:3", "--param err_x=1mm..1mm:3: LO must be below HI"),
        ("k=1..2 N/mm:2", "--param k=1..2 N/mm:2: LO is a plain number but HI is a stiffness (N/mm)"),
        ("err_x=-1mm..2deg:3", "--param err_x=-1mm..2deg:3: LO is a length (mm) but HI is an angle (deg)"),
        (
            "p=(1,2,3)mm..(2,3,4)mm:2",
            "--param p=(1,2,3)mm..(2,3,4)mm:2: '(1,2,3)mm' is a vector of lengths (mm); a range runs over numbers",
        ),
        ("err_x=..1mm:3", "--param err_x: a value is missing"),
        (
            "err_x=-1 furlong..1mm:3",
            "--param err_x: bad value '-1 furlong': unexpected 'furlong'\n"
            "hint: 'furlong' is not a unit; units are: um mm cm m deg rad ms s min mN N kN mg g kg",
        ),
        ("err_x=-a..1mm:3", "--param err_x: bad value '-a': unknown name 'a'"),
        ("err_x=1mm/0..2mm:3", "--param err_x: bad value '1mm/0': division by zero"),
    ],
)
def test_bad_ranges_are_usage_errors(text: str, message: str) -> None:
    with pytest.raises(UsageError) as err:
        parse_range(text)
    assert str(err.value) == message
    assert err.value.exit_status == 2


def test_fixed_values() -> None:
    start = parse_fixed("start=(0, 0, -145) mm")
    assert start.name == "start"
    assert start.value.kind == "vector"
    assert start.value.value.tolist() == [0.0, 0.0, -0.145]
    assert parse_fixed("mu = 0.5").value.value == 0.5
    with pytest.raises(UsageError) as err:
        parse_fixed("mu")
    assert str(err.value) == "--set mu: expected NAME=VALUE, e.g. mu=0.5"


def test_grid_varies_the_first_range_slowest() -> None:
    a, b = parse_range("a=0..1:2"), parse_range("b=10mm..30mm:3")
    assert grid([a, b]) == [
        (0.0, 0.01),
        (0.0, 0.02),
        (0.0, 0.03),
        (1.0, 0.01),
        (1.0, 0.02),
        (1.0, 0.03),
    ]


def test_sobol_is_scipys_scrambled_sequence_in_the_box() -> None:
    ranges = [parse_range("x=-5mm..5mm", need_count=False), parse_range("mu=0.2..0.6", need_count=False)]
    points = np.array(sobol(ranges, 32, seed=7))
    want = qmc.scale(qmc.Sobol(d=2, scramble=True, rng=7).random(32), [-0.005, 0.2], [0.005, 0.6])
    assert points == pytest.approx(want, abs=1e-15)
    assert points.min(axis=0).tolist() >= [-0.005, 0.2]
    assert points.max(axis=0).tolist() <= [0.005, 0.6]
    assert sobol(ranges, 32, seed=7) == sobol(ranges, 32, seed=7)
    assert sobol(ranges, 32, seed=8) != sobol(ranges, 32, seed=7)
    # a count that is not a power of two takes the first points of the same sequence
    assert sobol(ranges, 20, seed=7) == sobol(ranges, 32, seed=7)[:20]
    # space-filling: every one of the 4 x 4 cells of the box holds 32 / 16 points
    cells = np.floor((want - [-0.005, 0.2]) / [0.0025, 0.1]).astype(int)
    assert np.bincount(cells[:, 0] * 4 + cells[:, 1], minlength=16).tolist() == [2] * 16

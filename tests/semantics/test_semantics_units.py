"""Units, dimensions and expression evaluation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexlang.dimensions import (
    ANGLE,
    ANGULAR_SPEED,
    ANGULAR_STIFFNESS,
    DIMENSIONLESS,
    FORCE,
    LENGTH,
    LINEAR_SPEED,
    LINEAR_STIFFNESS,
    MASS,
    MOMENT,
    TIME,
    dim_name,
    unit_value,
)
from dexlang.errors import SourceError
from dexlang.semantics.evaluate import UNKNOWN, evaluate, unknown_of
from dexlang.semantics.units import Quantity
from dexlang.syntax import parse_expression


def ev(text: str, **scope: Quantity) -> Quantity:
    return evaluate(parse_expression(text), scope)


@pytest.mark.parametrize(
    "unit, factor, dim",
    [
        ("mm", 1e-3, LENGTH),
        ("cm", 1e-2, LENGTH),
        ("m", 1.0, LENGTH),
        ("deg", math.pi / 180, ANGLE),
        ("rad", 1.0, ANGLE),
        ("s", 1.0, TIME),
        ("ms", 1e-3, TIME),
        ("mN", 1e-3, FORCE),
        ("N", 1.0, FORCE),
        ("N*mm", 1e-3, MOMENT),
        ("N·m", 1.0, MOMENT),
        ("mN*mm", 1e-6, MOMENT),
        ("g", 1e-3, MASS),
        ("kg", 1.0, MASS),
        ("N/mm", 1e3, LINEAR_STIFFNESS),
        ("N/m", 1.0, LINEAR_STIFFNESS),
        ("N*mm/rad", 1e-3, ANGULAR_STIFFNESS),
        ("mm/s", 1e-3, LINEAR_SPEED),
        ("deg/s", math.pi / 180, ANGULAR_SPEED),
    ],
)
def test_units(unit: str, factor: float, dim) -> None:
    f, d = unit_value(unit.replace("·", "*"))
    assert d == dim
    assert f == pytest.approx(factor)


def test_unknown_unit_part() -> None:
    with pytest.raises(KeyError):
        unit_value("N*furlong")


def test_numbers_with_units_are_si() -> None:
    assert ev("20 mm").value == pytest.approx(0.02)
    q = ev("(0, 50, -80) mm")
    assert q.kind == "vector" and q.dim == LENGTH
    np.testing.assert_allclose(q.value, [0, 0.05, -0.08])
    iv = ev("[-33000, 0] mN*mm")
    assert iv.kind == "list" and iv.dim == MOMENT
    np.testing.assert_allclose(iv.value, [-0.033, 0.0])


def test_arithmetic_is_dimension_checked() -> None:
    assert ev("5 mm + 2 cm").value == pytest.approx(0.025)
    assert ev("2 N * 3 mm").dim == MOMENT
    assert ev("10 mm / 2 s").dim == LINEAR_SPEED
    assert ev("-(3 mm)").value == pytest.approx(-0.003)
    assert ev("cos(60 deg)").value == pytest.approx(0.5)
    assert ev("sqrt(4 mm * 4 mm)").value == pytest.approx(0.004)
    assert ev("atan2(1 mm, 1 mm)").value == pytest.approx(math.pi / 4)
    with pytest.raises(SourceError, match="cannot add a length"):
        ev("5 mm + 3 s")
    with pytest.raises(SourceError, match="sin\\(\\) needs an angle"):
        ev("sin(3 mm)")
    with pytest.raises(SourceError, match="division by zero"):
        ev("1 mm / 0")


def test_vectors_and_matrices() -> None:
    m = ev("[[0, -1, 0], [1, 0, 0], [0, 0, 1]]")
    assert m.kind == "matrix" and m.value.shape == (3, 3)
    v = ev("[[0, -1, 0], [1, 0, 0], [0, 0, 1]] * (1, 0, 0) mm")
    np.testing.assert_allclose(v.value, [0, 0.001, 0])
    assert ev("2 * (1, 2, 3) mm").dim == LENGTH
    with pytest.raises(SourceError, match="mixes"):
        ev("(1 mm, 2 deg, 0)")


def test_plain_zero_fits_any_dimension() -> None:
    h = Quantity(0.04, LENGTH)
    q = ev("(0, 0, -h)", h=h)
    assert q.dim == LENGTH
    np.testing.assert_allclose(q.value, [0, 0, -0.04])


def test_unknown_values_propagate_without_errors() -> None:
    q = ev("(0, 0, -h) + (1, 2, 3) mm", h=UNKNOWN)
    assert q.dim is None
    typed = ev("2 * t", t=unknown_of(TIME))
    assert typed.dim == TIME and math.isnan(typed.value)


def test_names_and_did_you_mean() -> None:
    with pytest.raises(SourceError) as info:
        ev("lenght + 1", length=Quantity(1.0, DIMENSIONLESS))
    assert info.value.hint == "did you mean 'length'?"


def test_unit_on_dimensioned_value_is_an_error() -> None:
    with pytest.raises(SourceError, match="unit 'mm' applied to a length"):
        ev("(a) mm", a=Quantity(1.0, LENGTH))


def test_dimension_names() -> None:
    assert dim_name(FORCE) == "a force (N)"
    assert dim_name(ANGLE) == "an angle (deg)"
    assert dim_name(LENGTH, plural=True) == "lengths (mm)"
    assert dim_name(LENGTH * LENGTH) == "a value (m^2)"

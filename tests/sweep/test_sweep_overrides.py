"""Overrides: the names a sweep may set, exact literals, and what follows a set value."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from sweep_testlib import QUICK

from dexlang.compiler import compile_file
from dexlang.dimensions import ANGLE, ANGULAR_STIFFNESS, DIMENSIONLESS, FORCE, LENGTH, TIME, Dim
from dexlang.errors import SourceErrors, SourceSpan, UsageError
from dexlang.semantics.evaluate import evaluate
from dexlang.semantics.units import Quantity
from dexlang.sweep.bundle import Prepared
from dexlang.sweep.overrides import check_override, literal

SPAN = SourceSpan("x.dex", 3, 7)


@pytest.fixture(scope="module")
def quick() -> Prepared:
    return Prepared(QUICK)


def test_the_names_a_sweep_may_set(quick: Prepared) -> None:
    table = quick.table
    assert {n: (s.kind, s.dim, s.index) for n, s in table.items()} == {
        "mu": ("constant", DIMENSIONLESS, -1),
        "hole_mu": ("constant", DIMENSIONLESS, -1),
        "err_x": ("constant", LENGTH, -1),
        "err_phi": ("constant", ANGLE, -1),
        "depth": ("parameter", LENGTH, 0),
    }
    assert table["err_x"].value.value == pytest.approx(-0.002)
    assert table["depth"].value.value == pytest.approx(0.03)  # the run call's argument
    assert (Path(table["err_x"].span.file).resolve(), table["err_x"].span.line) == (QUICK, 7)


@given(
    value=st.floats(min_value=-1e9, max_value=1e9, allow_nan=False),
    dim=st.sampled_from(
        [DIMENSIONLESS, LENGTH, ANGLE, FORCE, ANGULAR_STIFFNESS, Dim(time=-1), TIME / LENGTH]
    ),
)
def test_a_literal_is_exactly_its_value(value: float, dim: Dim) -> None:
    q = evaluate(literal(Quantity(value, dim), SPAN), {})
    assert (q.value, q.dim, q.kind) == (value, dim, "scalar")
    assert math.copysign(1.0, q.value) == math.copysign(1.0, value)


def test_literals_of_vectors_intervals_and_matrices() -> None:
    for kind, value, dim in [
        ("vector", np.array([0.0, -0.145, 1e-3]), LENGTH),
        ("list", np.array([0.0, 0.55]), FORCE),
        ("vector", np.array([1.0, 2.0, 3.0]), Dim(time=-1)),
        ("matrix", np.eye(3) * 0.1, DIMENSIONLESS),
    ]:
        q = evaluate(literal(Quantity(value, dim, kind), SPAN), {})
        assert (q.kind, q.dim) == (kind, dim)
        assert np.array_equal(q.value, value)


def test_a_set_constant_reaches_everything_that_uses_it(quick: Prepared) -> None:
    base = compile_file(QUICK)
    program = quick.compile(
        {
            "err_x": Quantity(0.0031, LENGTH),
            "err_phi": Quantity(-0.05, ANGLE),
            "mu": Quantity(0.55, DIMENSIONLESS),
            "hole_mu": Quantity(0.2, DIMENSIONLESS),
        }
    )
    assert {c.mu for c in program.grasps["tripod"].contacts} == {0.55}
    (hole,) = program.environment
    assert (hole.mu, hole.error) == (0.2, {"x": 0.0031, "phi_y": -0.05})
    (own,) = base.environment  # the program's own values are untouched
    assert (own.mu, own.error) == (0.3, {"x": -0.002, "phi_y": pytest.approx(-math.radians(1))})
    assert {c.mu for c in base.grasps["tripod"].contacts} == {0.4}


def test_a_set_run_parameter_is_the_runs_argument(quick: Prepared) -> None:
    base = compile_file(QUICK)
    assert quick.compile({}).moves[0].motion.distance == base.moves[0].motion.distance == pytest.approx(0.03)
    (move,) = quick.compile({"depth": Quantity(0.021, LENGTH)}).moves
    assert move.motion.distance == 0.021
    assert np.allclose(move.trajectory.positions[-1] - move.trajectory.positions[0], [0.0, 0.0, -0.021])


def test_a_value_the_language_rejects_is_reported_where_the_name_is_used(quick: Prepared) -> None:
    with pytest.raises(SourceErrors) as err:
        quick.compile({"mu": Quantity(-0.5, DIMENSIONLESS)})
    first = err.value.errors[0]
    assert first.message == "the friction coefficient mu must be positive, got -0.5"
    assert (first.span.line, first.span.column) == (24, 49)


NAMES = (
    "parameter 'depth' (a length (mm)), constant 'err_phi' (an angle (deg)), constant 'err_x' (a length (mm)), "
    "constant 'hole_mu' (a plain number), constant 'mu' (a plain number)"
)


@pytest.mark.parametrize(
    ("name", "value", "scalar", "message"),
    [
        (
            "err_y",
            Quantity(0.001, LENGTH),
            True,
            "--opt: the program has no constant or run-task parameter 'err_y'\n"
            f"hint: did you mean 'err_x'? it has: {NAMES}",
        ),
        (
            "err_x",
            Quantity(0.1, ANGLE),
            True,
            "--opt: constant 'err_x' (a length (mm)) cannot take an angle (deg)",
        ),
        (
            "depth",
            Quantity(3.0, DIMENSIONLESS),
            False,
            "--opt: parameter 'depth' (a length (mm)) cannot take a plain number\nhint: add a unit, e.g. 5 mm",
        ),
        (
            "depth",
            Quantity(np.array([1.0, 2.0, 3.0]), LENGTH, "vector"),
            False,
            "--opt: parameter 'depth' (a length (mm)) is a single value, not a vector of lengths (mm)",
        ),
    ],
)
def test_bad_overrides_are_usage_errors(
    quick: Prepared, name: str, value: Quantity, scalar: bool, message: str
) -> None:
    with pytest.raises(UsageError) as err:
        check_override(quick.table, name, value, "--opt", scalar=scalar)
    assert str(err.value) == message


def test_vector_constants_take_vectors_of_their_shape(tmp_path: Path) -> None:
    (tmp_path / "v.dex").write_text(
        QUICK.read_text()
        .replace("  at (0, 0, -155) mm", "  at start")
        .replace("const mu = 0.4", "const start = (0, 0, -155) mm\nconst mu = 0.4")
    )
    program = Prepared(tmp_path / "v.dex")
    target = check_override(
        program.table,
        "start",
        Quantity(np.array([0.0, 0.001, -0.156]), LENGTH, "vector"),
        "--set",
        scalar=False,
    )
    assert target.kind == "constant"
    with pytest.raises(UsageError) as err:
        check_override(program.table, "start", Quantity(0.1, LENGTH), "--param start=...", scalar=True)
    assert str(err.value) == (
        "--param start=...: constant 'start' (a length (mm)) is a vector of lengths (mm); --param sweeps one number"
    )
    moved = program.compile({"start": Quantity(np.array([0.0, 0.001, -0.156]), LENGTH, "vector")})
    assert moved.object.pose.position.tolist() == [0.0, 0.001, -0.156]


def test_a_parameter_without_unit_takes_the_dimension_of_the_runs_argument(tmp_path: Path) -> None:
    text = QUICK.read_text().replace("task main(depth: mm)", "task main(depth)")
    (tmp_path / "p.dex").write_text(text)
    table = Prepared(tmp_path / "p.dex").table
    assert table["depth"].dim == LENGTH


def test_a_parameter_named_like_a_constant_is_ambiguous(tmp_path: Path) -> None:
    text = QUICK.read_text().replace("task main(depth: mm)", "task main(mu: mm)").replace("-depth", "-mu")
    (tmp_path / "a.dex").write_text(text)
    with pytest.raises(UsageError) as err:
        Prepared(tmp_path / "a.dex")
    assert str(err.value).startswith("'mu' is both a constant (")
    assert str(err.value).endswith("): a sweep cannot tell which to set; rename one")

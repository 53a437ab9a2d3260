"""The force-method seam: a method added in one file (tests/forces/method_highs.py) is selectable
by name everywhere a method is (the force core, the runtime), and agrees with the default LP."""

import ast
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from dexlang.boxes import box_corners
from dexlang.compiler import compile_file
from dexlang.forces import methods, solve_step
from dexlang.forces.examples import peg_force_area, peg_grasp, random_grasp
from dexlang.forces.methods import (
    get_method,
    method_names,
    method_summary,
    register_method,
    unregister_method,
)
from dexlang.runtime import plan_program

from .method_highs import METHOD

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True, scope="module")
def _highs_registered() -> Iterator[None]:
    """'highs' is known while this module's tests run, and only then."""
    register_method(METHOD)
    yield
    unregister_method(METHOD.name)


def test_a_registered_method_is_listed_and_found():
    assert "highs" in method_names() and get_method("highs") is METHOD
    assert method_summary("highs").startswith("the sec. 6.3 max-min LP by scipy")

    class Shadow(type(METHOD)):
        name = "lp"

    with pytest.raises(ValueError, match="built-in"):
        register_method(Shadow())  # a plug-in cannot replace a built-in method


def test_the_default_dual_simplex_finds_the_same_optimum_as_highs():
    rng = np.random.default_rng(4)
    for _ in range(8):
        geom, specs = random_grasp(rng, 3, mu=0.6, f_max=10.0, torque_limit=1.0)
        verts = box_corners([-0.3, -0.3, -0.3, -0.01, -0.01, -0.01], [0.3, 0.3, 0.3, 0.01, 0.01, 0.01])
        lp = solve_step(geom, specs, verts, verts[3])
        highs = solve_step(geom, specs, verts, verts[3], method="highs")
        assert highs.margin == pytest.approx(lp.margin, rel=1e-7, abs=1e-9)
    geom, specs = peg_grasp(mu=0.4)
    verts = peg_force_area(8)
    assert solve_step(geom, specs, verts, verts[0], method="highs").margin == pytest.approx(
        solve_step(geom, specs, verts, verts[0]).margin, rel=1e-7
    )


def test_the_runtime_plans_with_a_registered_method():
    program = compile_file(ROOT / "programs" / "peg_in_hole.dex")
    plan = plan_program(program, "highs", max_steps=60)
    assert plan.method == "highs" and plan.step_count == 60
    reference = plan_program(program, "lp", max_steps=60)
    np.testing.assert_allclose(plan.margins(), reference.margins(), rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize(
    "text",
    [
        '"""One line."""\nx = 1\n',
        '# -*- coding: utf-8 -*-\n# a comment\n\n"""\n    Indented first line.\n\n    More.\n"""\n',
        "r'''Raw \\n text.'''\n",
        "from os import path\n",
        "",
        '"""Implicit """ "concatenation."\n',
        '("""In """\n "brackets.")\nx = 1\n',
        "@decorator\ndef f():\n    '''Not the module's.'''\n",
    ],
)
def test_a_summary_is_read_from_the_first_token_as_ast_reads_the_docstring(text: str, tmp_path: Path) -> None:
    source = tmp_path / "module.py"
    source.write_text(text, encoding="utf-8")
    assert methods._docstring(source) == ast.get_docstring(ast.parse(text))


def test_every_builtin_method_summary_is_its_docstrings_first_line() -> None:
    for name, module in methods._builtin_modules().items():
        text = (Path(methods.__file__).parent / f"{module}.py").read_text(encoding="utf-8")
        expected = ast.get_docstring(ast.parse(text)).splitlines()[0].rstrip(".")
        assert method_summary(name) == expected

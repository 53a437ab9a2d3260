"""A plan does not depend on the units its program is written in (issue 9).

The shipped programs are rewritten with every quantity in SI units (``5 mm`` -> ``0.005 m``,
``20 N/mm`` -> ``20000 N/m``, ``(0, 0, -145) mm`` -> ``(0, 0, -0.145) m``, ``30 deg`` -> rad,
``50 g`` -> ``0.05 kg``, task parameters ``height: mm`` -> ``height: m``), the Karlsruhe hand
too; the rewrite goes through the parser's AST, so only literals change.  Both versions are
planned with every internal-force method (the report's slow planners for their first 30 steps):
steps, margins, internal forces and contact forces
agree to 1e-9 relative.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from msgspec import Struct

from dexlang.compiler import compile_file
from dexlang.dimensions import unit_value
from dexlang.forces.methods import method_names
from dexlang.plan import plan_to_json
from dexlang.resources import stdlib_dir
from dexlang.runtime import plan_program
from dexlang.syntax import ast, parse

ROOT = Path(__file__).resolve().parents[2]
SI_NAMES = {"um": "m", "mm": "m", "cm": "m", "deg": "rad", "ms": "s", "min": "s", "mN": "N", "kN": "N"}
SI_NAMES |= {"mg": "kg", "g": "kg"}


def si_unit(unit: str) -> str:
    """``N*mm/rad`` -> ``N*m/rad``: each part of a compound unit by its SI unit."""
    out, part = [], ""
    for ch in unit + "*":
        if ch in "*/·":
            out.append(SI_NAMES.get(part, part) + (ch if ch != "·" else "*"))
            part = ""
        else:
            part += ch
    return "".join(out)[:-1]


def _nodes(node: Any):
    """Every AST node under ``node`` (structs), depth first."""
    stack = [node]
    while stack:
        item = stack.pop()
        if isinstance(item, tuple):
            stack.extend(item)
        elif isinstance(item, Struct):
            yield item
            stack.extend(getattr(item, name) for name in item.__struct_fields__)


def _scaled_literals(expr: Any) -> list[Any]:
    """The literals a unit outside ``expr`` scales: every term of a sum, the leading factor of a
    product, never a function's argument or a literal with a unit of its own."""
    if isinstance(expr, ast.Number):
        return [expr] if expr.unit is None else []
    if isinstance(expr, (ast.Neg, ast.Paren)):
        return _scaled_literals(expr.operand if isinstance(expr, ast.Neg) else expr.expr)
    if isinstance(expr, (ast.VectorLit, ast.ListLit)):
        return [n for item in expr.items for n in _scaled_literals(item)]
    if isinstance(expr, ast.Chain):
        if set(expr.ops) <= {"+", "-"}:
            return [n for operand in expr.operands for n in _scaled_literals(operand)]
        leading = _scaled_literals(expr.operands[0])
        assert leading, f"a product whose first factor is not a literal: {expr}"
        return leading
    return []  # a name or a call: its value carries its own dimension


def _offset(text: str, line: int, column: int) -> int:
    starts = [0]
    for k, ch in enumerate(text):
        if ch == "\n":
            starts.append(k + 1)
    return starts[line - 1] + column - 1


def in_si_units(text: str, name: str) -> str:
    """``text`` with every literal quantity written in SI units (see the module docstring)."""
    edits: list[tuple[int, int, str]] = []

    def replace(span: Any, new: str) -> None:
        edits.append(
            (_offset(text, span.line, span.column), _offset(text, span.end_line, span.end_column), new)
        )

    for node in _nodes(parse(text, name)):
        unit = getattr(node, "unit", None)
        if not unit or isinstance(node, ast.Param):
            if isinstance(node, ast.Param) and unit:
                start = _offset(text, node.span.end_line, node.span.end_column) - len(unit)
                edits.append((start, start + len(unit), si_unit(unit)))
            continue
        factor = unit_value(unit)[0] / unit_value(si_unit(unit))[0]
        if isinstance(node, ast.Number):
            replace(node.span, f"{node.value * factor!r} {si_unit(unit)}")
            continue
        assert isinstance(node, (ast.VectorLit, ast.ListLit)), f"a unit on {type(node).__name__}"
        for item in node.items:
            for number in _scaled_literals(item):
                replace(number.span, repr(number.value * factor))
        end = _offset(text, node.span.end_line, node.span.end_column)
        edits.append((end - len(unit), end, si_unit(unit)))
    for start, end, new in sorted(edits, reverse=True):
        text = text[:start] + new + text[end:]
    return text


def test_the_rewrite_writes_si_units() -> None:
    text = "const a = (0, 0, -145) mm\nconst k = 20 N/mm\ntask t(h: mm) { }\nconst b = [550, 0] N*mm\n"
    assert in_si_units(text, "t.dex") == (
        "const a = (0.0, 0.0, -0.145) m\nconst k = 20000.0 N/m\ntask t(h: m) { }\nconst b = [0.55, 0.0] N*m\n"
    )


@pytest.fixture(scope="module")
def si_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("si")
    hand = (stdlib_dir() / "hands" / "karlsruhe.dex").read_text(encoding="utf-8")
    (folder / "karlsruhe_si.dex").write_text(in_si_units(hand, "karlsruhe.dex"), encoding="utf-8")
    for program in ("peg_in_hole.dex", "light_bulb.dex"):
        text = (ROOT / "programs" / program).read_text(encoding="utf-8")
        text = in_si_units(text, program).replace("use hands.karlsruhe", 'use "karlsruhe_si.dex"')
        (folder / program).write_text(text, encoding="utf-8")
    return folder


def _arrays(plan: Any) -> dict[str, np.ndarray]:
    data = plan_to_json(plan)
    steps = data["steps"]
    return {
        "t": np.array([s["t"] for s in steps]),
        "margin": np.array([s["margin"] for s in steps]),
        "lambda": np.concatenate([np.ravel(s["lambda"]) for s in steps]),
        "forces": np.concatenate([np.ravel([c["force"] for c in s["contacts"]]) for s in steps]),
        "object": np.concatenate([np.ravel(s["object_pose"]["position"]) for s in steps]),
        "joints": np.concatenate([np.concatenate(s["joints"]) for s in steps]),
        "torques": np.concatenate([np.concatenate(s["joint_torques"]) for s in steps]),
    }


@pytest.mark.slow
@pytest.mark.parametrize("program", ["light_bulb.dex", "peg_in_hole.dex"])
@pytest.mark.parametrize("method", method_names())
def test_a_program_in_si_units_plans_the_same(si_folder: Path, program: str, method: str) -> None:
    # the report's planners take ~1 s a step (sec. 5's bisections, sec. 6.3's pattern search):
    # their first 30 steps, the others the whole plan
    max_steps = 30 if method in ("planning", "hooke-jeeves") else None
    written = compile_file(ROOT / "programs" / program)
    in_si = compile_file(si_folder / program)
    assert "mm" not in (si_folder / program).read_text(encoding="utf-8").split("run ")[-1]
    a, b = (_arrays(plan_program(p, method, max_steps=max_steps)) for p in (written, in_si))
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].shape == b[key].shape, key
        scale = max(1.0, float(np.max(np.abs(a[key]))))
        np.testing.assert_allclose(b[key], a[key], rtol=1e-9, atol=1e-9 * scale, err_msg=key)

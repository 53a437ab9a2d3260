"""Bounded parsing: deep nesting is refused at the bracket that goes too deep, long flat
expressions just work, sources beyond MAX_SOURCE_SIZE are refused (issue 10)."""

from __future__ import annotations

import pytest

from dexlang.compiler import compile_source
from dexlang.errors import SourceErrors
from dexlang.limits import MAX_NESTING, MAX_SOURCE_SIZE
from dexlang.semantics import check_source
from dexlang.semantics.evaluate import evaluate
from dexlang.syntax import parse, parse_expression, parse_statements

BASE = (
    "use hands.karlsruhe\nobject peg { cylinder radius 9 mm length 120 mm mass 50 g at (0, 0, -160) mm }\n"
    "grasp g {\n  contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N\n"
    "  contact f2 on side(210 deg, 0 mm) model PF mu 0.4 fmax 5 N\n}\n"
)


def nesting_error(text: str) -> tuple[int, int, str]:
    with pytest.raises(SourceErrors) as info:
        check_source(text, "deep.dex")
    (err,) = info.value.errors
    return err.span.line, err.span.column, err.message


TOO_DEEP = f"brackets and blocks nest more than {MAX_NESTING} deep here"


@pytest.mark.parametrize(
    ("opening", "closing", "name"),
    [("(", ")", "parentheses"), ("[", "]", "lists"), ("abs(", ")", "calls")],
)
@pytest.mark.parametrize("depth", [MAX_NESTING + 1, 490, 5000])
def test_deep_brackets_are_refused_at_the_bracket_too_deep(
    opening: str, closing: str, name: str, depth: int
) -> None:
    text = "const x = " + opening * depth + "1" + closing * depth + "\n"
    column = len("const x = ") + len(opening) * MAX_NESTING + len(opening)
    assert nesting_error(text) == (1, column, TOO_DEEP)


def test_nesting_up_to_the_limit_is_fine() -> None:
    expr = "(" * MAX_NESTING + "2 mm" + ")" * MAX_NESTING
    assert evaluate(parse_expression(expr), {}).value == pytest.approx(0.002)
    lists = "const m = " + "[" * (MAX_NESTING - 1) + "1" + "]" * (MAX_NESTING - 1) + "\n"
    with pytest.raises(SourceErrors, match="a list holds numbers"):  # an ordinary error, no crash
        check_source(lists, "l.dex")


def test_deep_repeat_blocks_are_refused() -> None:
    depth = 243
    text = BASE + "task main() { grasp g\n" + "repeat 1 {" * depth + "}" * depth + "}\nrun main()\n"
    line, column, message = nesting_error(text)
    assert (line, message) == (8, TOO_DEEP)
    assert column == len("repeat 1 {") * MAX_NESTING  # the task body's '{' is the first level


def test_the_statements_and_expression_entries_are_bounded_too() -> None:
    with pytest.raises(SourceErrors, match="nest more than"):
        parse_statements("repeat 1 {" * 100 + "}" * 100)
    with pytest.raises(SourceErrors, match="nest more than"):
        parse_expression("(" * 600 + "1" + ")" * 600)


@pytest.mark.slow
def test_a_long_flat_sum_just_works() -> None:
    text = BASE + "const d = " + " + ".join(["1 mm"] * 5000) + " - 4990 mm\n"
    text += "task main() { grasp g\n FREE_MOVE translate (0, 0, -d) over 1 s force weight }\nrun main()\n"
    (move,) = compile_source(text, "sum.dex").moves
    assert move.motion.distance == pytest.approx(0.010)


@pytest.mark.parametrize(("signs", "value"), [(491, -2.0), (492, 2.0), (5001, -2.0)])
def test_chains_of_unary_signs_just_work(signs: int, value: float) -> None:
    assert evaluate(parse_expression("-" * signs + "2"), {}).value == value
    assert evaluate(parse_expression("+-" * signs + "2"), {}).value == value


def test_an_error_in_a_long_sum_points_at_the_chain_up_to_the_bad_term() -> None:
    text = "const d = " + " + ".join(["1 mm"] * 3000) + " + 2 s + 1 mm\n"
    with pytest.raises(SourceErrors) as info:
        check_source(text, "s.dex")
    (err,) = info.value.errors
    assert err.message == "cannot add a length (mm) and a time (s)"
    assert (err.span.column, err.span.end_column) == (11, len(text) - len(" + 1 mm\n") + 1)
    assert len(err.render().splitlines()[1]) < 200  # the line is cut around the caret


def test_sources_beyond_the_size_limit_are_refused_before_parsing() -> None:
    text = "const a = 1\n" + "// padding\n" * (MAX_SOURCE_SIZE // 11)
    assert len(text) > MAX_SOURCE_SIZE
    with pytest.raises(SourceErrors) as info:
        parse(text, "big.dex")
    assert info.value.render() == (
        f"big.dex:1:1: error: this source is too large ({len(text):,} characters; "
        f"at most {MAX_SOURCE_SIZE:,} are read)\n"
        "hint: split it into modules joined with 'use \"file.dex\"'"
    )

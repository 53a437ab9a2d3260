"""Contacts given as ranges and ``grasp best of``: the language part of the grasp planner.

Ranges are checked like every value (units, order, inside the surface's parameter domain) with
carets; golden messages.  The compiled form carries the ranges and the choice, with the
nominal contact (the ranges' middle, the first grasp of a choice) in place.
"""

from __future__ import annotations

import math

import pytest

from dexlang.compiler import compile_source
from dexlang.errors import SourceErrors
from dexlang.semantics import check_source
from dexlang.syntax.parser import parse_statements

BASE = (
    "use hands.karlsruhe\n"
    "object peg { cylinder radius 10 mm length 120 mm mass 50 g at (0, 0, -145) mm }\n"
    "grasp pinch {\n"
    "  contact f1 on side(90 deg, 5 mm) model PF mu 0.4 fmax 10 N\n"
    "  contact f2 on side(270 deg, 5 mm) model PF mu 0.4 fmax 10 N\n"
    "}\n"
)
MAIN = (
    "task main() {\n  grasp best of tripod, pinch\n"
    "  FREE_MOVE translate (0, 0, -5) mm in hand over 1 s force weight\n}\nrun main()\n"
)


def tripod(f1: str = "side([60, 120] deg, [0, 10] mm)") -> str:
    return (
        f"grasp tripod {{\n  contact f1 on {f1} model PF mu 0.4 fmax 10 N\n"
        "  contact f2 on side(210 deg, 5 mm) model PF mu 0.4 fmax 10 N\n"
        "  contact f3 on side([300, 360] deg, 5 mm) model PF mu 0.4 fmax 10 N\n}\n"
    )


def test_ranges_compile_to_the_nominal_contact_with_its_ranges(tmp_path) -> None:
    program = compile_source(BASE + tripod() + MAIN, "case.dex", tmp_path)
    f1, f2, f3 = program.grasps["tripod"].contacts
    assert f1.ranges is not None
    assert f1.ranges[0] == pytest.approx((math.radians(60), math.radians(120)))
    assert f1.ranges[1] == pytest.approx((0.0, 0.01))
    assert f1.params == pytest.approx((math.radians(90), 0.005))  # the middle of the ranges
    assert f2.ranges is None and f2.params == pytest.approx((math.radians(210), 0.005))
    assert f3.ranges is not None and f3.ranges[0] == pytest.approx((math.radians(300), 2 * math.pi))
    assert program.grasps["tripod"].ranged and not program.grasps["pinch"].ranged
    (move,) = program.moves
    assert move.grasp == "tripod" and move.grasp_choice == ("tripod", "pinch")
    assert program.grasp_open
    data = program.to_json()
    assert data["moves"][0]["grasp_choice"] == ["tripod", "pinch"]
    assert data["grasps"]["tripod"]["contacts"][0]["ranges"] == [list(r) for r in f1.ranges]


def test_a_program_without_ranges_or_choices_is_not_open(tmp_path) -> None:
    text = BASE + MAIN.replace("best of tripod, pinch", "pinch")
    program = compile_source(text, "case.dex", tmp_path)
    assert not program.grasp_open
    assert program.moves[0].grasp_choice == () and program.grasps["pinch"].contacts[0].ranges is None


def test_a_single_ranged_grasp_is_open_and_a_degenerate_range_is_a_value(tmp_path) -> None:
    text = BASE + tripod("side([90, 90] deg, [5, 5] mm)").replace("[300, 360] deg", "330 deg")
    text += "task main() {\n  grasp tripod\n  FREE_MOVE translate (0, 0, -5) mm over 1 s force weight\n}\nrun main()\n"
    program = compile_source(text, "case.dex", tmp_path)
    assert not program.grasp_open  # [90, 90] deg leaves nothing to choose
    assert program.grasps["tripod"].contacts[0].ranges is None


def test_grasp_best_of_parses_into_a_grasp_statement_with_its_options() -> None:
    (stmt,) = parse_statements("grasp best of tripod, pinch\n")
    assert stmt.grasp.name == "tripod"
    assert [o.name for o in stmt.choice] == ["tripod", "pinch"]
    (plain,) = parse_statements("grasp tripod\n")
    assert plain.choice == ()


GOLDEN: dict[str, tuple[str, str]] = {
    "range_unit": (
        tripod("side([60, 120] mm, [0, 10] mm)") + MAIN,
        "case.dex:8:22: error: the range of the first parameter of side() must be an interval of angles (deg), "
        "not a list of lengths (mm)\n"
        "      contact f1 on side([60, 120] mm, [0, 10] mm) model PF mu 0.4 fmax 10 N\n"
        "                         ^^^^^^^^^^^^",
    ),
    "range_order": (
        tripod("side([120, 60] deg, [0, 10] mm)") + MAIN,
        "case.dex:8:22: error: the range of the first parameter of side(): the interval [120 deg, 60 deg] "
        "is not ordered\n"
        "      contact f1 on side([120, 60] deg, [0, 10] mm) model PF mu 0.4 fmax 10 N\n"
        "                         ^^^^^^^^^^^^^\n"
        "hint: write [60 deg, 120 deg]",
    ),
    "range_off_the_side": (
        tripod("side([60, 120] deg, [0, 70] mm)") + MAIN,
        "case.dex:8:37: error: the height range [0 mm, 70 mm] goes off the cylinder, whose side spans "
        "[-60 mm, 60 mm]\n"
        "      contact f1 on side([60, 120] deg, [0, 70] mm) model PF mu 0.4 fmax 10 N\n"
        "                                        ^^^^^^^^^^",
    ),
    "range_more_than_a_turn": (
        tripod("side([0, 400] deg, [0, 10] mm)") + MAIN,
        "case.dex:8:22: error: an angle range spans at most 360 deg, this one 400 deg\n"
        "      contact f1 on side([0, 400] deg, [0, 10] mm) model PF mu 0.4 fmax 10 N\n"
        "                         ^^^^^^^^^^^^",
    ),
    "range_off_the_cap": (
        tripod("top([0, 8] mm, [0, 8] mm)") + MAIN,
        "case.dex:8:17: error: the ranges span points outside the cap of radius 10 mm: every corner of the "
        "ranges must lie on it\n"
        "      contact f1 on top([0, 8] mm, [0, 8] mm) model PF mu 0.4 fmax 10 N\n"
        "                    ^^^^^^^^^^^^^^^^^^^^^^^^^",
    ),
    "range_three_values": (
        tripod("side([60, 90, 120] deg, 5 mm)") + MAIN,
        "case.dex:8:22: error: the range of the first parameter of side() must be an interval [lo, hi], "
        "not a list of angles (deg)\n"
        "      contact f1 on side([60, 90, 120] deg, 5 mm) model PF mu 0.4 fmax 10 N\n"
        "                         ^^^^^^^^^^^^^^^^^",
    ),
    "choice_twice": (
        tripod() + MAIN.replace("tripod, pinch", "tripod, pinch, tripod"),
        "case.dex:13:32: error: grasp 'tripod' is offered twice\n"
        "      grasp best of tripod, pinch, tripod\n"
        "                                   ^^^^^^\n"
        "hint: list each grasp once",
    ),
    "choice_unknown": (
        tripod() + MAIN.replace("tripod, pinch", "tripod, pinchy"),
        "case.dex:13:25: error: unknown grasp 'pinchy'\n"
        "      grasp best of tripod, pinchy\n"
        "                            ^^^^^^\n"
        "hint: did you mean 'pinch'?",
    ),
    "grasp_named_best": (
        "grasp best {\n  contact f1 on side(90 deg, 5 mm) model PF mu 0.4 fmax 10 N\n}\n",
        "case.dex:7:7: error: 'best' cannot name a grasp\n"
        "    grasp best {\n"
        "          ^^^^\n"
        "hint: in a task, 'grasp best of A, B' lets the grasp planner choose; call this grasp otherwise",
    ),
}


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_golden_diagnostic(name: str, tmp_path) -> None:
    snippet, expected = GOLDEN[name]
    with pytest.raises(SourceErrors) as info:
        check_source(BASE + snippet, "case.dex", tmp_path)
    assert info.value.render() == expected

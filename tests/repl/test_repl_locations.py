"""Places in typed entries read ``<repl>:LINE:COLUMN``, LINE counting every line entered in the
session (commands and blank lines too), on every error path: syntax, checking, the limits,
physics at a move typed or inside a task typed earlier, a ``:plan`` call.  No internal name
(the statements' task, ``<run>``) ever shows."""

from __future__ import annotations

from pathlib import Path

import pytest

from dexlang.repl.core import ReplCore

from .repl_testlib import table_rows

ROOT = Path(__file__).resolve().parents[2]
INTERNAL = ("__repl__", "<run>", "\0", "repl_session")


@pytest.fixture()
def core() -> ReplCore:
    repl = ReplCore(ROOT)
    assert repl.feed_line(":load programs/peg_in_hole.dex").startswith("loaded")  # line 1
    return repl


def feed(core: ReplCore, *lines: str) -> str:
    """Feed lines, return what the last one printed."""
    out = ""
    for line in lines:
        out = core.feed_line(line)
    assert not any(name in out for name in INTERNAL), out
    return out


def test_a_syntax_error_in_a_statement_entry(core: ReplCore) -> None:
    assert feed(
        core, "grasp tripod", "", "FREE_MOVE translate (0, 0, 1) mm in hand over 1 s force weight +", ""
    ) == (
        "<repl>:4:65: error: unexpected end of file; expected 'box', 'none', 'spectrum', 'weight' or 'wrench'\n"
        "    FREE_MOVE translate (0, 0, 1) mm in hand over 1 s force weight +\n"
        "                                                                    ^"
    )


def test_a_checking_error_in_a_definition_and_its_hint(core: ReplCore) -> None:
    assert feed(core, "const k = 2 mm", ":list", "const k = 3 mm") == (
        "<repl>:4:7: error: 'k' is already defined\n"
        "    const k = 3 mm\n"
        "          ^\n"
        "hint: the constant 'k' is defined at <repl>:2:1"
    )


def test_a_checking_error_inside_a_multi_line_entry(core: ReplCore) -> None:
    assert feed(
        core, ":help", "grasp pinch {", "  contact f4 on side(0 deg, 0 mm) model PF mu 0.4 fmax 5 N", "}"
    ) == (
        "<repl>:4:11: error: hand 'karlsruhe' has no finger 'f4'\n"
        "      contact f4 on side(0 deg, 0 mm) model PF mu 0.4 fmax 5 N\n"
        "              ^^\n"
        "hint: hand 'karlsruhe' has fingers f1, f2, f3"
    )


def test_an_argument_of_the_wrong_dimension_in_a_call(core: ReplCore) -> None:
    assert feed(core, "grasp tripod", "approach(3 s)") == (
        "<repl>:3:10: error: argument 'height' of 'approach' must be a length (mm), not a time (s)\n"
        "    approach(3 s)\n"
        "             ^^^"
    )


def test_a_limit_at_its_repeat(core: ReplCore) -> None:
    assert feed(core, "grasp tripod", "repeat 300000 { repeat 10 { approach(1 mm) } }") == (
        "<repl>:3:8: error: this repeat expands to 3,000,000 moves (a program may have 200,000)\n"
        "    repeat 300000 { repeat 10 { approach(1 mm) } }\n"
        "           ^^^^^^\n"
        "hint: lower the repeat counts"
    )


def test_the_holes_error_written_on_the_move_points_at_the_move(core: ReplCore) -> None:
    move = (
        "COMPLIANT_MOVE translate (0, 0, -15) mm in hand over 3 s force weight "
        "stiffness lateral 0.1 N/mm angular 50 N*mm/rad center (0, 0, -60) mm into hole1 error x 2 mm"
    )
    assert feed(core, "grasp tripod", move) == (
        "<repl>:3:157: error: the hole's error belongs to the hole, not to the move\n"
        "    ... angular 50 N*mm/rad center (0, 0, -60) mm into hole1 error x 2 mm\n"
        "                                                                   ^^^^^^\n"
        "hint: write it on the hole: 'hole hole1 ... error x 2 mm' (every move then sees the same real hole, "
        "the guarded approach too)"
    )


def test_physics_at_a_move_of_a_task_typed_earlier(core: ReplCore) -> None:
    feed(
        core,
        "task far() {",
        "  grasp tripod",
        "",
        "  FREE_MOVE translate (0, 0, -300) mm in hand over 1 s force weight",
        "}",
    )
    out = feed(core, "const unrelated = 1 mm", "far()")
    lines = out.splitlines()
    head = next(k for k, line in enumerate(lines) if "error:" in line and "hits" in line)
    assert lines[head].startswith("<repl>:5:3: error: the object hits 'hole1' during a FREE_MOVE (step=23, ")
    assert lines[head + 1] == "      FREE_MOVE translate (0, 0, -300) mm in hand over 1 s force weight"
    assert lines[head + 2] == "      " + "^" * 65
    assert table_rows(out)[0][:3] == ["0", "FREE_MOVE", "5"]


def test_a_plan_calls_errors_are_under_the_command_line(core: ReplCore) -> None:
    assert feed(core, ":plan nothing(2 mm)") == (
        "<repl>:2:7: error: unknown task 'nothing'\n    :plan nothing(2 mm)\n          ^^^^^^^"
    )
    assert feed(core, "", ":plan   approach(2 s)") == (
        "<repl>:4:18: error: argument 'height' of 'approach' must be a length (mm), not a time (s)\n"
        "    :plan   approach(2 s)\n"
        "                     ^^^"
    )


def test_a_typed_run_that_fails_names_the_loaded_files_move(core: ReplCore) -> None:
    """A typed ``run`` plans from the program's start (as ``dex run``): no grasp yet."""
    text = (ROOT / "programs" / "peg_in_hole.dex").read_text(encoding="utf-8").split("\n")
    guarded_line = next(i for i, line in enumerate(text, start=1) if "GUARDED_MOVE" in line)
    assert feed(core, "run touch()") == (
        f"programs/peg_in_hole.dex:{guarded_line}:3: error: GUARDED_MOVE before any grasp\n"
        "      GUARDED_MOVE translate (0, 0, -20) mm in hand at 10 mm/s linear step 5 ms\n"
        "      ^^^^^^^^^^^^\n"
        "hint: add 'grasp NAME' before the first move (reached through touch)"
    )

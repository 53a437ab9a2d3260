"""The incremental session used by the REPL."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexlang.compiled.ir import GraspDef, HandDef, Program
from dexlang.compiler import compile_checked
from dexlang.errors import SourceErrors, UsageError
from dexlang.semantics import Session
from dexlang.semantics.session import CheckedRun

OBJECT = "object peg { cylinder radius 9 mm length 120 mm mass 50 g at (0, 0, -160) mm }"
GRASP = """grasp g {
  contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N
  contact f2 on side(210 deg, 0 mm) model PF mu 0.4 fmax 5 N
}"""
TASK = "task down(d: mm) { grasp g; FREE_MOVE translate (0, 0, -d) over 1 s force weight }"


def compiled(run: CheckedRun) -> Program:
    """The program of a run the session checked."""
    return compile_checked(run.program, run.sources)


@pytest.fixture()
def session(tmp_path: Path) -> Session:
    s = Session(tmp_path)
    assert s.feed("use hands.karlsruhe") == [("karlsruhe", "hand")]
    assert s.feed(OBJECT) == [("peg", "object")]
    assert s.feed(GRASP) == [("g", "grasp")]
    return s


def test_feed_accumulates(session: Session) -> None:
    assert session.feed(TASK + "\nconst depth = 3 mm") == [("down", "task"), ("depth", "constant")]
    assert {"karlsruhe", "peg", "g", "down", "depth", "f1", "f2", "f3", "cos"} <= set(session.names())
    assert session.kinds()["down"] == "task"
    assert isinstance(session.resolved("karlsruhe"), HandDef)
    assert isinstance(session.resolved("g"), GraspDef)


def test_errors_leave_the_session_unchanged(session: Session) -> None:
    before = session.names()
    with pytest.raises(SourceErrors) as info:
        session.feed("const a = 1 mm\ngrasp h { contact f7 on side(0 deg, 0 mm) fmax 5 N }")
    assert info.value.errors[0].render().startswith("<repl>:2:19: error: hand 'karlsruhe' has no finger 'f7'")
    assert session.names() == before
    with pytest.raises(SourceErrors):
        session.feed("object peg2 {")
    with pytest.raises(SourceErrors, match="already defined"):
        session.feed("const peg = 1")
    assert session.names() == before


def test_compile_a_call(session: Session) -> None:
    session.feed(TASK)
    program = compiled(session.check_run("down(10 mm)"))
    (move,) = program.moves
    np.testing.assert_allclose(move.trajectory.positions[-1], [0, 0, -0.17])
    assert compiled(session.check_run("run down(2 mm)")).moves[0].call_stack == ("down",)
    with pytest.raises(SourceErrors, match="takes 1 argument"):
        compiled(session.check_run("down()"))
    with pytest.raises(UsageError):
        session.check_run(None)


def test_run_statement_is_remembered(session: Session) -> None:
    defined = session.feed(TASK + "\nrun down(4 mm)")
    assert ("down", "run") in defined
    assert session.run_call == "down(4 mm)"
    assert len(compiled(session.check_run()).moves) == 1


def test_compile_statements(session: Session) -> None:
    session.feed(TASK)
    program = compiled(
        session.check_statements(
            "grasp g\nFREE_MOVE rotate 10 deg about (0, 0, 1) over 1 s force weight\ndown(3 mm)"
        )
    )
    assert [m.motion.kind for m in program.moves] == ["rotate", "translate"]
    with pytest.raises(SourceErrors) as info:
        session.check_statements("FREE_MOVE translate (0, 0, 1) mm over 1 s force weight")
    assert info.value.errors[0].hint == "add 'grasp NAME' before the first move"
    assert "__repl__" not in session.names()


def test_definition_text(session: Session) -> None:
    session.feed(TASK)
    assert session.definition("down") == TASK
    assert session.definition("g") == GRASP
    with pytest.raises(UsageError, match="did you mean 'down'"):
        session.definition("dwn")


def test_is_complete() -> None:
    s = Session()
    assert not s.is_complete("object peg {")
    assert not s.is_complete("const v = (1, 2,")
    # strings cannot span lines: an unclosed one ends the entry and the parser reports it
    assert s.is_complete('use "lib')
    assert s.is_complete('const a = 5 mm  # the 5" spacer')
    assert s.is_complete("object peg { sphere radius 1 mm }")
    assert s.is_complete("const a = 1 // a { in a comment")


def test_imports_relative_to_base_dir(tmp_path: Path) -> None:
    (tmp_path / "lib.dex").write_text("const lib_value = 2 mm\n")
    s = Session(tmp_path)
    assert s.feed('use "lib.dex"') == [("lib_value", "constant")]
    assert s.feed('use "lib.dex"\nconst twice = 2 * lib_value') == [("twice", "constant")]


def test_a_hand_fed_after_a_grasp_checks_that_grasp_as_a_whole_program_would(tmp_path: Path) -> None:
    """Incremental checking gives what checking every feed at once gives."""
    s = Session(tmp_path)
    s.feed(OBJECT)
    s.feed("grasp h { contact f7 on side(0 deg, 0 mm) model PF mu 0.4 fmax 5 N }")  # no hand yet
    with pytest.raises(SourceErrors) as info:
        s.feed("use hands.karlsruhe")
    assert [e.message for e in info.value.errors] == ["hand 'karlsruhe' has no finger 'f7'"]
    assert "karlsruhe" not in s.kinds()


def test_an_error_inside_an_earlier_input_shows_that_input_s_line(session: Session) -> None:
    """Every REPL input is file <repl>: each error's line comes from the input it is in."""
    session.feed("task down2(d) {\n  grasp g\n  FREE_MOVE translate (0, 0, -d) over 1 s force weight\n}")
    session.feed("const unrelated = 1 mm")
    with pytest.raises(SourceErrors) as info:
        session.check_statements("down2(3 N)")
    (err,) = info.value.errors
    assert (err.span.line, err.source_line) == (3, "  FREE_MOVE translate (0, 0, -d) over 1 s force weight")
    assert err.notes == ("in down2(3 N) called at <repl>:1:1",)


def test_a_rejected_feed_leaves_nothing_behind(session: Session) -> None:
    with pytest.raises(SourceErrors):
        session.feed("task a() { b() }\ntask b() { a() }\nconst c = 1 mm")  # recursion
    assert not {"a", "b", "c"} & set(session.kinds())
    session.feed("task a() { grasp g }\ntask b() { a() }\nconst c = 1 mm")  # the names are free again
    assert {"a", "b", "c"} <= set(session.kinds())


@pytest.mark.slow
def test_feeding_costs_the_same_however_long_the_session(tmp_path: Path) -> None:
    """Pasting 4,000 definitions slowed from 4 ms to 23 ms a line: every feed re-checked the
    whole session.  Now the 2,000th feed costs what the 20th did (medians, generous bound)."""
    import statistics
    import time

    s = Session(tmp_path)
    s.feed("use hands.karlsruhe")
    s.feed(OBJECT)
    s.feed(GRASP)
    costs = []
    for i in range(2000):
        text = f"const c{i} = {i} mm" if i % 2 else f"task t{i}(d: mm) {{ grasp g; t{i - 2}(d) }}"
        if i % 100 == 0:  # chains of 50 calls
            text = f"task t{i}(d: mm) {{ grasp g; FREE_MOVE translate (0, 0, -d) over 1 s force weight }}"
        start = time.perf_counter()
        s.feed(text)
        costs.append(time.perf_counter() - start)
    early, late = statistics.median(costs[20:220]), statistics.median(costs[-200:])
    assert late < 2.5 * early, (early, late)
    assert len(s.check_run("t1998(1 mm)").program.moves) == 1  # a chain of 50 calls

"""Statements compiled one entry after the other (dexlang.repl.moves.continue_statements) compile as the
same statements in one task: the grasp held, the nominal pose, the move numbering and the
sample count go on."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexlang.compiler import compile_checked, sample_count
from dexlang.errors import SourceErrors
from dexlang.repl.moves import Continuation, continue_statements
from dexlang.semantics import Session

OBJECT = "object peg { cylinder radius 9 mm length 120 mm mass 50 g at (0, 0, -160) mm }"
GRASPS = """grasp g { contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N }
grasp h { contact f2 on side(210 deg, 0 mm) model PF mu 0.4 fmax 5 N }
task switch() { FREE_MOVE translate (0, 0, -1) mm over 1 s force weight
  grasp h }"""
ENTRIES = [
    "grasp g",
    "FREE_MOVE translate (0, 0, -2) mm over 1 s force weight",
    "switch()",
    "repeat 2 {"
    " FREE_MOVE rotate 5 deg about (0, 0, 1) through (0, 0, 0) mm in object over 0.5 s force weight }",
]


@pytest.fixture()
def session(tmp_path: Path) -> Session:
    s = Session(tmp_path)
    s.feed("use hands.karlsruhe")
    s.feed(OBJECT)
    s.feed(GRASPS)
    return s


def test_entries_compile_as_one_task(session: Session) -> None:
    run = session.check_statements("\n".join(ENTRIES))
    whole = compile_checked(run.program, run.sources)
    after, moves = Continuation(), []
    for entry in ENTRIES:
        program, after = continue_statements(session, entry, after)
        moves.extend(program.moves)
    assert [m.index for m in moves] == [m.index for m in whole.moves] == [0, 1, 2, 3]
    assert [m.grasp for m in moves] == [m.grasp for m in whole.moves] == ["g", "g", "h", "h"]
    for mine, theirs in zip(moves, whole.moves, strict=True):
        np.testing.assert_allclose(mine.trajectory.positions, theirs.trajectory.positions, atol=1e-15)
        np.testing.assert_allclose(mine.trajectory.rotations, theirs.trajectory.rotations, atol=1e-15)
    assert after.grasp == "h" and after.moves == 4  # switch() ended holding h
    assert after.samples == sum(sample_count(m.motion.time_law) for m in whole.moves)
    np.testing.assert_allclose(after.pose.position, whole.moves[-1].trajectory.positions[-1])


def test_the_grasp_an_entry_ends_with_goes_on_even_without_moves(session: Session) -> None:
    program, after = continue_statements(session, "grasp h", Continuation())
    assert program.moves == () and after == Continuation(grasp="h")
    program, _ = continue_statements(session, "FREE_MOVE translate (0, 0, 1) mm over 1 s force weight", after)
    assert program.moves[0].grasp == "h"
    with pytest.raises(SourceErrors, match="FREE_MOVE before any grasp"):
        continue_statements(session, "FREE_MOVE translate (0, 0, 1) mm over 1 s force weight", Continuation())

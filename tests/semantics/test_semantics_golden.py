"""Diagnostics beyond one error per file: a failed constant reported once, notes naming the call.

The golden messages of single errors are native tests: ``tests/native/check/*.dex``, each file
with its expected diagnostics written beside the line they are about."""

from __future__ import annotations

import pytest

from dexlang.errors import SourceErrors
from dexlang.semantics import check_source

BASE = "use hands.karlsruhe\nobject peg { cylinder radius 9 mm length 120 mm mass 50 g at (0, 0, -160) mm }\ngrasp g {\n  contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N\n  contact f2 on side(210 deg, 0 mm) model PF mu 0.4 fmax 5 N\n}\n"


def test_a_failed_constant_is_reported_once_not_at_every_use(tmp_path) -> None:
    text = (
        "use hands.karlsruhe\nconst j = 1 mm / 0 mm\nconst k = j * 2\n"
        "object ball { sphere radius 30 mm mass 80 g at (0, 0, -160 - j) mm }\n"
    )
    with pytest.raises(SourceErrors) as info:
        check_source(text, "c.dex", tmp_path)
    assert [e.message for e in info.value.errors] == ["division by zero"]


def test_an_error_caused_by_an_argument_names_the_call(tmp_path) -> None:
    text = (
        BASE + "task mv(x) {\n  FREE_MOVE translate (0, 0, -x) over 1 s force weight\n}\n"
        "task main() {\n  grasp g\n  mv(3 N)\n  repeat 2 { mv(2 s) }\n}\nrun main()\n"
    )
    with pytest.raises(SourceErrors) as info:
        check_source(text, "case.dex", tmp_path)
    notes = [e.notes for e in info.value.errors]
    assert len(notes) == 2 and all(len(n) == 1 for n in notes)
    assert notes[0][0].startswith("in mv(3 N) called at case.dex:")
    assert notes[1][0].startswith("in mv(2 s) called at case.dex:")
    assert "note: in mv(3 N) called at" in info.value.render()

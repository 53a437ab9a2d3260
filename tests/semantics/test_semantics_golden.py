"""Golden diagnostics: the exact rendered text (place, message, source line, carets, hint)
of distinct errors, syntax and semantic.  Each case is the small base program plus a snippet."""

from __future__ import annotations

import pytest

from dexlang.errors import SourceErrors
from dexlang.semantics import check_source

BASE = "use hands.karlsruhe\nobject peg { cylinder radius 9 mm length 120 mm mass 50 g at (0, 0, -160) mm }\ngrasp g {\n  contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N\n  contact f2 on side(210 deg, 0 mm) model PF mu 0.4 fmax 5 N\n}\n"

CASES: dict[str, tuple[str, str]] = {
    "syntax_expected": (
        "task main() { grasp g FREE_MOVE translate (0, 0, 1) mm force weight }\n",
        "case.dex:7:56: error: unexpected 'force'; expected 'at', 'in' or 'over'\n    task main() { grasp g FREE_MOVE translate (0, 0, 1) mm force weight }\n                                                           ^^^^^\nhint: a motion needs a duration ('over 2 s') or a speed ('at 10 mm/s')",
    ),
    "syntax_eof": (
        "task main() {\n  grasp g\n",
        "case.dex:8:10: error: unexpected end of file; expected ';', 'COMPLIANT_MOVE', 'FREE_MOVE', 'GUARDED_MOVE', 'grasp', 'repeat', '}' or a name\n      grasp g\n             ^\nhint: the '{' opened at line 7, column 13 is never closed",
    ),
    "syntax_lowercase": (
        "task main() { grasp g\n  free_move translate (0, 0, 1) mm over 1 s force weight }\n",
        "case.dex:8:13: error: unexpected 'translate'; expected '('\n      free_move translate (0, 0, 1) mm over 1 s force weight }\n                ^^^^^^^^^\nhint: move keywords are written in capitals: FREE_MOVE",
    ),
    "syntax_unit": (
        "const d = 5 inch\n",
        "case.dex:7:13: error: unexpected 'inch'; expected ';', 'const', 'environment', 'grasp', 'hand', 'object', 'run', 'task' or ...\n    const d = 5 inch\n                ^^^^\nhint: 'inch' is not a unit; units are: um mm cm m deg rad ms s min mN N kN mg g kg",
    ),
    "syntax_degree": (
        "const a = 30°\n",
        "case.dex:7:13: error: unexpected character '°'; expected ')', '*', '+', ',', '-', '/', ';', ']' or ...\n    const a = 30°\n                ^\nhint: write degrees as 'deg', e.g. 30 deg",
    ),
    "unknown_name": (
        "const lenght = 5 mm\ntask main() { grasp g\n  FREE_MOVE translate (0, 0, -length) in hand over 1 s force weight }\n",
        "case.dex:9:31: error: unknown name 'length'\n      FREE_MOVE translate (0, 0, -length) in hand over 1 s force weight }\n                                  ^^^^^^\nhint: did you mean 'lenght'?",
    ),
    "add_dims": (
        "const x = 5 mm + 3 deg\n",
        "case.dex:7:11: error: cannot add a length (mm) and an angle (deg)\n    const x = 5 mm + 3 deg\n              ^^^^^^^^^^^^",
    ),
    "mass_dim": (
        "object box1 { sphere radius 5 mm mass 5 mm at (0,0,0) mm }\n",
        "case.dex:7:39: error: the mass must be a mass (g), not a length (mm)\n    object box1 { sphere radius 5 mm mass 5 mm at (0,0,0) mm }\n                                          ^^^^",
    ),
    "mu_positive": (
        "grasp h { contact f1 on side(0 deg, 0 mm) model PF mu -0.2 fmax 5 N }\n",
        "case.dex:7:55: error: the friction coefficient mu must be positive, got -0.2\n    grasp h { contact f1 on side(0 deg, 0 mm) model PF mu -0.2 fmax 5 N }\n                                                          ^^^^",
    ),
    "interval_order": (
        "task main() { grasp g\n  FREE_MOVE translate (0, 0, -1) mm over 1 s force box { fx [550, 0] mN } }\n",
        "case.dex:8:61: error: fx: the interval [0.55 N, 0 N] is not ordered\n      FREE_MOVE translate (0, 0, -1) mm over 1 s force box { fx [550, 0] mN } }\n                                                                ^^^^^^^^^^^\nhint: write [0 N, 0.55 N]",
    ),
    "zero_axis": (
        "task main() { grasp g\n  FREE_MOVE rotate 10 deg about (0, 0, 0) over 1 s force weight }\n",
        "case.dex:8:33: error: the axis must not be zero\n      FREE_MOVE rotate 10 deg about (0, 0, 0) over 1 s force weight }\n                                    ^^^^^^^^^",
    ),
    "finger_twice": (
        "grasp h {\n  contact f1 on side(0 deg, 0 mm) model PF mu 0.4 fmax 5 N\n  contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N\n}\n",
        "case.dex:9:11: error: finger 'f1' is used twice in grasp 'h'\n      contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N\n              ^^\nhint: first used at line 8",
    ),
    "no_finger": (
        "grasp h { contact f4 on side(0 deg, 0 mm) model PF mu 0.4 fmax 5 N }\n",
        "case.dex:7:19: error: hand 'karlsruhe' has no finger 'f4'\n    grasp h { contact f4 on side(0 deg, 0 mm) model PF mu 0.4 fmax 5 N }\n                      ^^\nhint: hand 'karlsruhe' has fingers f1, f2, f3",
    ),
    "before_grasp": (
        "task main() {\n  FREE_MOVE translate (0, 0, -1) mm over 1 s force weight\n}\nrun main()\n",
        "case.dex:8:3: error: FREE_MOVE before any grasp\n      FREE_MOVE translate (0, 0, -1) mm over 1 s force weight\n      ^^^^^^^^^\nhint: add 'grasp NAME' before the first move (reached through main)",
    ),
    "recursion": (
        "task a() { grasp g; b() }\ntask b() { a() }\n",
        "case.dex:8:12: error: recursive task call: a -> b -> a\n    task b() { a() }\n               ^\nhint: tasks cannot call themselves, directly or through others; use 'repeat N { ... }' to do something several times",
    ),
    "arity": (
        "task lift(h: mm) { grasp g; FREE_MOVE translate (0, 0, h) over 1 s force weight }\ntask main() { lift(1 mm, 2 s) }\n",
        "case.dex:8:15: error: task 'lift' takes 1 argument, got 2\n    task main() { lift(1 mm, 2 s) }\n                  ^^^^^^^^^^^^^^^\nhint: call it as lift(h)",
    ),
    "unknown_module": (
        "use hands.karlsruh\n",
        "case.dex:7:1: error: no stdlib module 'hands.karlsruh'\n    use hands.karlsruh\n    ^^^^^^^^^^^^^^^^^^\nhint: did you mean 'hands.karlsruhe'?",
    ),
    "duration": (
        "task main() { grasp g\n  FREE_MOVE translate (0, 0, -1) mm over -2 s force weight }\n",
        "case.dex:8:42: error: the duration must be positive, got -2 s\n      FREE_MOVE translate (0, 0, -1) mm over -2 s force weight }\n                                             ^^^^",
    ),
    "guarded_sensor": (
        "task main() { grasp g\n  GUARDED_MOVE translate (0, 0, -1) mm over 1 s force weight }\n",
        "case.dex:8:3: error: a GUARDED_MOVE needs a sensor spec\n      GUARDED_MOVE translate (0, 0, -1) mm over 1 s force weight }\n      ^^^^^^^^^^^^\nhint: end it with e.g. 'until object.fz > 200 mN timeout 3 s'",
    ),
    "surface": (
        "grasp h { contact f1 on sphere(0 deg, 0 deg) model PF mu 0.4 fmax 5 N }\n",
        "case.dex:7:25: error: a cylinder has no surface 'sphere'\n    grasp h { contact f1 on sphere(0 deg, 0 deg) model PF mu 0.4 fmax 5 N }\n                            ^^^^^^\nhint: a cylinder has surfaces side, top, bottom",
    ),
    "height": (
        "grasp h { contact f1 on side(0 deg, 70 mm) model PF mu 0.4 fmax 5 N }\n",
        "case.dex:7:25: error: the height 70 mm is off the cylinder, whose side spans [-60 mm, 60 mm]\n    grasp h { contact f1 on side(0 deg, 70 mm) model PF mu 0.4 fmax 5 N }\n                            ^^^^^^^^^^^^^^^^^^",
    ),
    "unknown_task": (
        "task lift() { grasp g }\ntask main() { lfit() }\n",
        "case.dex:8:15: error: unknown task 'lfit'\n    task main() { lfit() }\n                  ^^^^\nhint: did you mean 'lift'?",
    ),
    "unit_on_length": (
        "const a = 5 mm\nconst b = (a) mm\n",
        "case.dex:8:11: error: unit 'mm' applied to a length (mm)\n    const b = (a) mm\n              ^^^^^^\nhint: units go on plain numbers: write (1, 2, 3) mm or 2 * x",
    ),
    "sensor": (
        "hand h2 { sensors contact_force\n  finger f1 { base at (0,0,0) mm joint j { axis (0,0,1) limits [-1, 1] rad torque [-1, 1] N*m } link 20 mm tip hemisphere radius 5 mm } }\ntask t() { GUARDED_MOVE translate (0,0,-1) mm over 1 s force weight until object.fz > 1 N }\n",
        "case.dex:3:75: error: hand 'h2' cannot measure object wrench\n    task t() { GUARDED_MOVE translate (0,0,-1) mm over 1 s force weight until object.fz > 1 N }\n                                                                              ^^^^^^^^^\nhint: it has sensors: contact_force",
    ),
    "threshold": (
        "task main() { grasp g\n  GUARDED_MOVE translate (0, 0, -1) mm over 1 s force weight until object.fz > 2 mm }\n",
        "case.dex:8:80: error: the threshold of fz must be a force (N), not a length (mm)\n      GUARDED_MOVE translate (0, 0, -1) mm over 1 s force weight until object.fz > 2 mm }\n                                                                                   ^^^^",
    ),
    "duplicate": (
        "const peg = 3\n",
        "case.dex:7:7: error: 'peg' is already defined\n    const peg = 3\n          ^^^\nhint: the object 'peg' is defined at case.dex:2:1",
    ),
    "sf_mu_n": (
        "grasp h { contact f1 on side(0 deg, 0 mm) model SF mu 0.4 fmax 5 N }\n",
        "case.dex:7:19: error: an SF contact needs the torsional friction 'mu_n'\n    grasp h { contact f1 on side(0 deg, 0 mm) model SF mu 0.4 fmax 5 N }\n                      ^^\nhint: add e.g. 'mu_n 2 mm' (|m_n| <= mu_n f_n)",
    ),
}

_STANDALONE = {"sensor"}


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_diagnostic(name: str, tmp_path) -> None:
    snippet, expected = CASES[name]
    text = snippet if name in _STANDALONE else BASE + snippet
    with pytest.raises(SourceErrors) as info:
        check_source(text, "case.dex", tmp_path)
    assert info.value.render() == expected


def test_at_least_fifteen_distinct_messages() -> None:
    heads = {expected.splitlines()[0].split(": error: ")[1] for _, expected in CASES.values()}
    assert len(heads) >= 15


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

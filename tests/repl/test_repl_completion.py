"""Completion: the shared engine (dexlang.completion) and the REPL's prompt_toolkit adapter.

The scope is a real session fed the peg-in-hole program (karlsruhe hand, fingers f1-f3, a
cylinder, hole1, grasp tripod, tasks with unit-annotated parameters).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from prompt_toolkit.completion import CompleteEvent
from prompt_toolkit.document import Document

from dexlang.completion import Scope, complete, describe_unit, expected_dims, keywords, units_of
from dexlang.dimensions import ANGLE, FORCE, LENGTH, LINEAR_SPEED, MASS, MOMENT, TIME
from dexlang.repl.completion import COMMANDS, DexCompleter, commands, session_scope
from dexlang.repl.core import ReplCore
from dexlang.syntax.lexicon import UNIT_NAMES

PROGRAMS = Path(__file__).resolve().parents[2] / "programs"
MOVE = "GUARDED_MOVE translate (0, 0, -20) mm in hand at 10 mm/s linear step 5 ms force weight"
REPL = ("statements", "start")


@pytest.fixture(scope="module")
def core() -> ReplCore:
    repl = ReplCore(PROGRAMS)
    repl.session.feed((PROGRAMS / "peg_in_hole.dex").read_text(), "peg_in_hole.dex")
    return repl


@pytest.fixture(scope="module")
def scope(core: ReplCore) -> Scope:
    return session_scope(core.session, core.base_dir)


def labels(text: str, scope: Scope, starts: tuple[str, ...] = ("start",)) -> list[str]:
    return complete(text, len(text), scope, starts=starts).labels


def test_the_session_scope_holds_fingers_shape_and_parameter_units(scope: Scope) -> None:
    assert scope.fingers == ("f1", "f2", "f3")
    assert scope.shape == "cylinder"
    assert scope.params["approach"] == (("height", "mm"),)
    assert scope.kinds["hole1"] == "hole" and scope.kinds["tripod"] == "grasp"


def test_keywords_come_from_the_grammar() -> None:
    words = keywords()
    for word in ("FREE_MOVE", "GUARDED_MOVE", "translate", "until", "stiffness", "hemisphere", "spectrum"):
        assert word in words
    assert "NAME" not in words and "(" not in words


def test_keywords_are_the_ones_the_grammar_accepts_at_the_cursor(scope: Scope) -> None:
    assert labels("GU", scope, REPL) == ["GUARDED_MOVE"]
    assert labels("", scope) == ["const", "environment", "grasp", "hand", "object", "run", "task", "use"]
    after_force = labels(f"task t() {{ {MOVE} ", scope)
    assert {"until", "stiffness", "FREE_MOVE", "repeat"} <= set(after_force)
    assert "mass" not in after_force and "over" not in after_force
    assert labels(f"{MOVE[: -len(' force weight')]} i", scope, REPL) == []  # `in hand` was given
    assert labels("task t() { GUARDED_MOVE translate (0, 0, -20) mm i", scope) == ["in"]
    assert labels("grasp g { contact f1 on side(90 deg, 5 mm) model ", scope) == ["P", "PF", "SF"]


def test_a_finger_completes_after_finger_and_contact(scope: Scope) -> None:
    assert labels(f"task t() {{ {MOVE} until finger(", scope) == ["f1", "f2", "f3"]
    assert labels("grasp g { contact ", scope) == ["f1", "f2", "f3"]
    assert labels("grasp g { contact f", scope) == ["f1", "f2", "f3"]
    assert labels("grasp g { contact f1", scope) == []  # the word typed is not offered again
    assert labels(f"task t() {{ {MOVE} until joint(f", scope) == ["f1", "f2", "f3"]


def test_sensor_fields_complete_after_the_dot(scope: Scope) -> None:
    assert labels(f"task t() {{ {MOVE} until finger(f1).", scope) == [
        "x",
        "y",
        "z",
        "normal",
        "magnitude",
        "force",
    ]
    assert labels(f"task t() {{ {MOVE} until object.f", scope) == ["fx", "fy", "fz"]
    assert labels(f"task t() {{ {MOVE} until joint(f1, 2).", scope) == ["torque"]


def test_box_components_that_are_not_given_yet(scope: Scope) -> None:
    box = "task t() { FREE_MOVE translate (0, 0, 1) mm over 1 s force weight + box { "
    assert labels(box, scope) == ["fx", "fy", "fz", "mx", "my", "mz"]
    assert labels(box + "fx [0, 550] mN  m", scope) == ["mx", "my", "mz"]
    assert labels(box + "fx [0, 550] mN, fz 2 N ", scope) == ["fy", "mx", "my", "mz"]
    # after a component's name its value is due: constants and functions, not components
    value = labels(box + "fx ", scope)
    assert "peg_radius" in value and "sin" in value and "fy" not in value


def test_pose_components_in_spectra_and_insertion_errors(scope: Scope) -> None:
    move = "task t() { COMPLIANT_MOVE translate (0, 0, -1) mm over 1 s force weight "
    assert labels(move + "+ spectrum(", scope) == ["hole1"]
    assert labels(move + "+ spectrum(hole1, x [0, 1] mm, ", scope) == [
        "y",
        "z",
        "phi_x",
        "phi_y",
        "phi_z",
        "runs",
    ]
    stiff = move + "stiffness lateral 1 N/mm angular 2 N*mm/rad into "
    assert labels(stiff, scope) == ["hole1"]
    hole = "environment { hole h at (0, 0, 0) mm diameter 20 mm depth 5 mm "
    assert labels(hole + "error ", scope) == ["x", "z", "phi_y"]  # the simulator's plane
    assert labels(hole + "error x 2 mm, ", scope) == ["z", "phi_y"]


def test_names_fit_their_place(scope: Scope) -> None:
    assert labels("task t() { grasp ", scope) == ["tripod", "best"]  # `grasp best of A, B` (dex grasps)
    assert labels("task t() { grasp best of ", scope) == ["tripod"]
    assert labels("task t() { grasp best of tripod, ", scope) == ["tripod"]
    assert labels("grasp ", scope) == []  # a new grasp's name
    assert labels("task t() { ins", scope) == ["insert", "insert_box"]
    assert labels("run ma", scope) == ["main"]
    assert labels("grasp g { contact f1 on ", scope) == ["side", "top", "bottom"]
    assert labels("task t(h: mm, w) { FREE_MOVE translate (0, 0, ", scope)[:4] == [
        "h",
        "w",
        "err_x",
        "err_phi",
    ]
    assert labels("task t(h", scope) == []  # a new parameter
    assert labels("hand h { sensors object_wrench, ", scope)[0] == "object_wrench"


def test_units_of_the_dimension_expected_after_a_number(scope: Scope) -> None:
    assert labels("object o { mass 5 ", scope) == ["g", "mg", "kg"]
    assert labels("object o { at (0, 0, -145", scope) == ["mm", "um", "cm", "m"]
    assert labels(f"task t() {{ {MOVE} until object.fz > 200 ", scope) == ["N", "mN", "kN"]
    assert labels("task t() { GUARDED_MOVE translate (0, 0, -20) mm in hand at 10 ", scope)[0] == "mm/s"
    assert labels("task t() { approach(-2 ", scope) == ["mm", "um", "cm", "m"]
    assert labels("environment { hole h chamfer 5.5 mm at 25 ", scope) == ["deg", "rad"]
    moment = labels("hand h { finger f { joint j { torque [-1.5, 1.5", scope)
    assert moment[0] == "N*mm" and "N*m" in moment and "mm" not in moment


def test_a_urdf_hands_placement_completes(scope: Scope) -> None:
    hand = 'hand h from urdf "h.urdf" {\n  '
    assert labels(hand, scope) == ["finger", "joint", "root", "sensors"]
    assert labels(hand + "root ", scope) == ["at", "rotation"]
    assert labels(hand + "root at (0, 0, -20", scope) == ["mm", "um", "cm", "m"]
    assert labels(hand + "root at (0, 0, -20) mm rotation 180 ", scope) == ["deg", "rad"]
    finger = hand + 'finger f tip_frame "f_tip" radius 8 mm '
    assert {"offset", "rotation", "finger", "joint"} <= set(labels(finger, scope))
    assert labels(finger + "of", scope) == ["offset"]
    assert labels(finger + "offset (0, 0, 40", scope) == ["mm", "um", "cm", "m"]
    moment = labels(hand + "joint f_j1 { torque [-0.2, 0.2", scope)
    assert moment[0] == "N*mm" and "N*m" in moment and "mm" not in moment


def test_a_plain_number_takes_no_unit_and_lets_the_next_keyword_come(scope: Scope) -> None:
    contact = "grasp g { contact f1 on side(90 deg, 5 mm) model PF mu 0.4 "
    assert "fmax" in labels(contact, scope) and "mm" not in labels(contact, scope)
    assert labels(contact + "f", scope) == ["fmax"]


def test_compound_units_complete_part_by_part(scope: Scope) -> None:
    stiff = "task t() { COMPLIANT_MOVE translate (0, 0, -1) mm over 1 s force weight stiffness "
    assert labels(stiff + "lateral 0.1 N/", scope) == ["um", "mm", "cm", "m"]
    assert labels(stiff + "angular 50 N*", scope) == ["um", "mm", "cm", "m"]
    assert labels(stiff + "angular 50 N*mm/", scope) == ["deg", "rad"]


def test_every_unit_where_the_dimension_is_not_known(scope: Scope) -> None:
    found = labels("const a = 5 ", scope)
    assert found[: len(UNIT_NAMES)] == list(UNIT_NAMES)
    assert {"N*mm", "N/mm", "N*mm/rad", "mm/s", "deg/s"} <= set(found)
    assert labels("const a = 5 m", scope) == ["mm", "ms", "min", "mN", "mg", "mm/s"]
    assert labels("task t(a: ", scope)[:3] == ["um", "mm", "cm"]


def test_expected_dims_reads_the_place_of_the_number() -> None:
    cases = {
        "object o { mass 5": {MASS},
        "task t() { FREE_MOVE translate (0, 0, 1) mm over 2": {TIME},
        "task t() { FREE_MOVE rotate 30": {ANGLE},
        "task t() { FREE_MOVE translate (0, 0, 1) mm at 5": {LINEAR_SPEED},
        "task t() { FREE_MOVE translate (0, 0, 1) mm over 1 s step 5": {TIME, LENGTH},
        "task t() { FREE_MOVE translate (0, 0, 1) mm over 1 s force wrench((0, 0, 1": {FORCE},
        "task t() { FREE_MOVE translate (0, 0, 1) mm over 1 s force wrench((0, 0, 1) N, (0, 0, 1": {MOMENT},
        "task t() { FREE_MOVE translate (0, 0, 2 * cos(30": {ANGLE},
    }
    for text, dims in cases.items():
        assert expected_dims(text, len(text)) == dims, text
    # a factor of a product has no dimension of its own to expect
    text = "object o { mass 2 * 5"
    assert expected_dims(text, len(text)) is None


def test_no_completion_in_a_comment(scope: Scope) -> None:
    assert labels("// grasp ", scope) == []
    assert labels("object o { mass 5 g # m", scope) == []


def test_stdlib_modules_and_files_complete_after_use(scope: Scope) -> None:
    assert complete("use hands.k", 11, scope).labels == ["hands.karlsruhe"]
    assert complete("use hands.k", 11, scope).prefix == "hands.k"
    assert "hands.urdf.four_finger" in labels("use ", scope)
    assert labels('use "lib/', scope) == ["moves.dex"]
    assert "lib/" in labels('use "', scope) and "README.md" not in labels('use "', scope)


def test_unit_descriptions_are_in_si() -> None:
    assert describe_unit("N*mm") == "N*mm: a moment, 1 N*mm = 0.001 N·m"
    assert describe_unit("deg") == "deg: an angle, 1 deg = 0.0174533 rad"
    assert describe_unit("parsec") is None
    assert units_of([LENGTH])[0] == "mm"


def test_commands_complete_at_the_line_start() -> None:
    assert [c.label for c in commands(":sh", PROGRAMS)[1]] == [":show"]
    assert [c.label for c in commands(":", PROGRAMS)[1]] == sorted(COMMANDS)
    assert commands("grasp tri", PROGRAMS) is None


def test_load_completes_dex_file_names(core: ReplCore) -> None:
    prefix, found = commands(":load peg", PROGRAMS)
    assert prefix == "peg" and [c.label for c in found] == ["peg_grasp_choice.dex", "peg_in_hole.dex"]
    assert [c.label for c in commands(":load lib/", PROGRAMS)[1]] == ["moves.dex"]


def _completions(core: ReplCore, text: str) -> list[tuple[str, int]]:
    document = Document(text, cursor_position=len(text))
    found = DexCompleter(core).get_completions(document, CompleteEvent(completion_requested=True))
    return [(c.text, c.start_position) for c in found]


def test_prompt_toolkit_completer_replaces_the_word(core: ReplCore) -> None:
    assert _completions(core, "grasp tri") == [("tripod", -3)]
    assert _completions(core, ":sh") == [(":show", -3)]


def test_the_completer_sees_the_whole_entry(core: ReplCore) -> None:
    entry = "GUARDED_MOVE translate (0, 0, -20) mm in hand at 10 mm/s\n  force weight\n  until finger("
    assert _completions(core, entry) == [("f1", 0), ("f2", 0), ("f3", 0)]
    assert _completions(core, "FREE_MOVE translate (0, 0, 1) mm over 2 s force weight + box {\n  f") == [
        ("fx", -1),
        ("fy", -1),
        ("fz", -1),
    ]

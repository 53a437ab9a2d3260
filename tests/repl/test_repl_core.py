"""The REPL core fed line by line: definitions, commands, continuation and golden error outputs."""

from __future__ import annotations

from pathlib import Path

import pytest

from dexlang.compiler import compile_file
from dexlang.repl.core import CONTINUATION_PROMPT, PROMPT, ReplCore, help_text

from .repl_testlib import table_rows

ROOT = Path(__file__).resolve().parents[2]


def feed(core: ReplCore, *lines: str) -> str:
    """Feed lines, return the output of the last one."""
    out = ""
    for line in lines:
        out = core.feed_line(line)
    return out


@pytest.fixture()
def core() -> ReplCore:
    return ReplCore(ROOT)


@pytest.fixture()
def loaded() -> ReplCore:
    repl = ReplCore(ROOT)
    assert repl.feed_line(":load programs/peg_in_hole.dex").startswith("loaded programs/peg_in_hole.dex")
    return repl


def test_definitions_accumulate_and_are_listed(core: ReplCore) -> None:
    assert feed(core, "use hands.karlsruhe") == "defined hand karlsruhe"
    assert feed(core, "const r = 9 mm") == "defined constant r"
    assert feed(core, "const d = 2 * r") == "defined constant d"
    assert core.feed_line(":list") == "  constant  d\n  constant  r\n  hand      karlsruhe"
    assert {"r", "d", "karlsruhe", "f1", "f2", "f3"} <= set(core.names())


def test_multi_line_entry_continues_while_a_block_is_open(core: ReplCore) -> None:
    feed(core, "use hands.karlsruhe")
    assert core.prompt == PROMPT
    assert core.feed_line("object peg {") == ""
    assert core.prompt == CONTINUATION_PROMPT and core.pending
    assert core.feed_line("  cylinder radius 9 mm length (120") == ""
    assert core.feed_line("  ) mm mass 50 g") == ""
    assert core.feed_line("  at (0, 0, -160) mm") == ""
    assert core.feed_line("}") == "defined object peg"
    assert core.prompt == PROMPT and not core.pending
    assert core.feed_line(":show peg") == (
        "object peg {\n  cylinder radius 9 mm length (120\n  ) mm mass 50 g\n  at (0, 0, -160) mm\n}"
    )


def test_an_entry_continues_while_the_parser_expects_more(core: ReplCore) -> None:
    assert core.feed_line("const a = 3 mm +") == ""
    assert core.prompt == CONTINUATION_PROMPT
    assert core.feed_line("  2 mm") == "defined constant a"
    assert core.feed_line("const b = 1 *") == ""
    assert core.feed_line("") == (
        "<repl>:3:14: error: unexpected end of file; expected '(', '+', '-', '[', a name or a number\n"
        "    const b = 1 *\n"
        "                 ^"
    )
    assert core.prompt == PROMPT
    assert core.entry_is_complete("const c = 1")
    assert not core.entry_is_complete("const c = 1 +")
    assert core.entry_is_complete("const c = 1 +\n")  # a blank line ends it
    assert not core.entry_is_complete("hand h {\n")  # but not inside a block


def test_blank_lines_are_ignored_outside_an_entry(core: ReplCore) -> None:
    assert core.feed_line("") == ""
    assert core.feed_line("   ") == ""
    assert core.prompt == PROMPT


def test_reset_entry_drops_an_open_block(core: ReplCore) -> None:
    core.feed_line("task t() {")
    assert core.pending
    core.reset_entry()
    assert core.prompt == PROMPT
    assert core.feed_line("const k = 1") == "defined constant k"


GOLDEN_ERRORS = [
    (
        ["const bad = 3 mm + 2 s"],
        "<repl>:1:13: error: cannot add a length (mm) and a time (s)\n"
        "    const bad = 3 mm + 2 s\n"
        "                ^^^^^^^^^^",
    ),
    (
        ["const y = q"],
        "<repl>:1:11: error: unknown name 'q'\n    const y = q\n              ^",
    ),
    (
        ["contact f1"],
        "<repl>:1:1: error: unexpected 'contact'; expected ';', 'const', 'environment', 'grasp', "
        "'hand', 'object', 'run', 'task' or ...\n    contact f1\n    ^^^^^^^",
    ),
    (
        ["FREE_MOVE translate (0, 0, 1) mm", ""],
        "<repl>:1:33: error: unexpected end of file; expected 'at', 'in' or 'over'\n"
        "    FREE_MOVE translate (0, 0, 1) mm\n"
        "                                    ^",
    ),
    (
        [":foo"],
        "error: unknown command ':foo' (:help lists the commands)",
    ),
    (
        [":method fastest"],
        "error: unknown method 'fastest' (choose lp, adaptive, hooke-jeeves, planning, socp)",
    ),
    (
        [":load"],
        "error: :load needs a file name, e.g. :load programs/peg_in_hole.dex",
    ),
    (
        [":load no/such.dex"],
        "error: no such file: no/such.dex",
    ),
    (
        [":show"],
        "error: :show needs a name, or 'plan' for the plan summary",
    ),
    (
        [":show ghost"],
        "error: nothing named 'ghost' is defined",
    ),
    (
        [":plan"],
        "error: :plan needs a task call, e.g. :plan main()",
    ),
    (
        [":preview now"],
        "nothing planned yet: type a move or :plan TASK, then :preview",
    ),
]


@pytest.mark.parametrize(("lines", "expected"), GOLDEN_ERRORS, ids=[g[0][-1] for g in GOLDEN_ERRORS])
def test_golden_error_outputs(core: ReplCore, lines: list[str], expected: str) -> None:
    assert feed(core, *lines) == expected


def test_golden_errors_in_a_loaded_session(loaded: ReplCore) -> None:
    assert loaded.feed_line("grasp nowhere") == (
        "<repl>:2:7: error: unknown grasp 'nowhere'\n    grasp nowhere\n          ^^^^^^^\n"
        "hint: grasps: tripod"
    )
    assert loaded.feed_line("approach(3 s)") == (
        "<repl>:3:10: error: argument 'height' of 'approach' must be a length (mm), not a time (s)\n"
        "    approach(3 s)\n"
        "             ^^^"
    )
    assert (
        loaded.feed_line("nothing(1)")
        == "<repl>:4:1: error: unknown task 'nothing'\n    nothing(1)\n    ^^^^^^^"
    )
    assert loaded.feed_line("object peg { sphere radius 1 mm mass 1 g at (0, 0, 0) mm }") == (
        "<repl>:5:8: error: 'peg' is already defined\n"
        "    object peg { sphere radius 1 mm mass 1 g at (0, 0, 0) mm }\n"
        "           ^^^\n"
        "hint: the object 'peg' is defined at programs/peg_in_hole.dex:27:1"
    )


def test_multi_line_error_reports_the_session_line_inside_the_entry(core: ReplCore) -> None:
    feed(core, "use hands.karlsruhe", "object peg {", "  cylinder radius 9 mm length 120 mm", "  mass 50 s")
    out = feed(core, "  at (0, 0, -160) mm", "}")
    assert out == (
        "<repl>:4:8: error: the mass must be a mass (g), not a time (s)\n      mass 50 s\n           ^^^^"
    )


def test_an_error_keeps_the_session_state(core: ReplCore) -> None:
    feed(core, "use hands.karlsruhe", "const r = 9 mm")
    before = core.session.kinds()
    assert "error" in core.feed_line("const s = r + 1 s")
    assert "error" in feed(
        core, "object o {", "  sphere radius r", "  mass 1 kg at (0, 0, 0) mm", "  bogus 3", "}"
    )
    assert core.session.kinds() == before
    assert core.feed_line("const s = r + 1 mm") == "defined constant s"


def test_load_lists_what_the_file_defines(core: ReplCore) -> None:
    out = core.feed_line(":load programs/peg_in_hole.dex")
    lines = out.splitlines()
    assert lines[0] == "loaded programs/peg_in_hole.dex"
    assert lines[1].startswith(
        "defined hand karlsruhe, constant err_x, constant err_phi, constant peg_radius"
    )
    assert "grasp tripod" in lines[1] and "task main" in lines[1]
    assert lines[2] == "(has run main(): :plan plans it)"


def test_show_a_task_definition(loaded: ReplCore) -> None:
    assert loaded.feed_line(":show touch") == (
        "task touch() {\n"
        "  GUARDED_MOVE translate (0, 0, -20) mm in hand at 10 mm/s linear step 5 ms\n"
        "               force weight\n"
        "               until object.fz > 200 mN timeout 2 s else continue\n"
        "}"
    )


def test_method_command(core: ReplCore) -> None:
    assert core.feed_line(":method") == "method lp (choose lp, adaptive, hooke-jeeves, planning, socp)"
    assert core.feed_line(":method hooke-jeeves") == "method hooke-jeeves"
    assert core.method == "hooke-jeeves"


def test_help_lists_every_command(core: ReplCore) -> None:
    out = core.feed_line(":help")
    assert out == help_text("lp")
    for name in (":help", ":load", ":list", ":show", ":plan", ":method", ":save", ":preview", ":quit"):
        assert f"  {name}" in out


def test_quit_finishes(core: ReplCore) -> None:
    assert not core.finished
    assert core.feed_line(":quit") == ""
    assert core.finished


def test_flush_entry_reports_an_unclosed_block(core: ReplCore) -> None:
    core.feed_line("task t() {")
    out = core.flush_entry()
    assert out.startswith("<repl>:")
    assert "error" in out
    assert not core.pending


def test_save_writes_a_program_that_compiles(loaded: ReplCore, tmp_path: Path) -> None:
    out = loaded.feed_line(f":save {tmp_path / 'session.dex'}")
    assert out == f"saved {tmp_path / 'session.dex'}"
    text = (tmp_path / "session.dex").read_text()
    assert text.startswith("// from programs/peg_in_hole.dex\n")
    assert text.count("run main()") == 1
    saved = tmp_path / "session.dex"
    program = compile_file(saved)
    assert [m.kind.value for m in program.moves] == ["FREE_MOVE", "GUARDED_MOVE", "COMPLIANT_MOVE"]


def test_commands_and_two_blank_lines_end_an_unfinished_entry() -> None:
    core = ReplCore(ROOT)
    assert core.feed_line("task t() {") == ""
    assert core.feed_line("  FREE_MOVE translate (0, 0, 1 mm over 1 s force weight") == ""
    assert core.feed_line("") == ""
    out = core.feed_line("")  # the second blank line enters it: the parser says what is wrong
    assert "error: unexpected 'over'" in out
    assert core.feed_line("task u() {") == ""
    assert core.feed_line(":list").startswith("(nothing defined yet)")  # the command still runs


def test_load_resolves_the_files_own_imports_and_save_keeps_them_valid(tmp_path) -> None:
    core = ReplCore(tmp_path)  # started elsewhere than the program's folder
    out = core.feed_line(f":load {ROOT / 'programs' / 'rolling_sphere.dex'}")
    assert out.startswith("loaded") and "task wiggle" in out
    saved = tmp_path / "elsewhere" / "s.dex"
    saved.parent.mkdir()
    core.feed_line(f":save {saved}")
    from dexlang.semantics import check_file

    check_file(saved)  # raises on any error


def test_load_resolves_a_urdf_hands_file_and_save_keeps_it_valid(tmp_path) -> None:
    core = ReplCore(ROOT / "programs")  # the file named relative to the REPL's folder
    out = core.feed_line(":load urdf_upright_hand.dex")
    assert out.splitlines()[:2] == [
        "loaded urdf_upright_hand.dex",
        "defined hand upright, object ball, grasp tripod, task main",
    ]
    assert table_rows(core.feed_line("main()"))[0][:2] == ["0", "FREE_MOVE"]  # the URDF is found, planned
    saved = tmp_path / "s.dex"
    core.feed_line(f":save {saved}")
    assert (
        f'hand upright from urdf "{ROOT / "programs" / "hands" / "upright_hand.urdf"}"' in saved.read_text()
    )
    compile_file(saved)  # raises on any error

"""The REPL's commands: :help (every command, every force method from the registry), :method,
:reset, the completion of their arguments and of :load paths, and dex run's verdicts."""

from __future__ import annotations

import importlib.util
from collections.abc import Iterator
from pathlib import Path

import pytest

from dexlang.compiler import compile_source
from dexlang.forces.methods import method_names, method_summary, register_method, unregister_method
from dexlang.repl.completion import COMMANDS, commands, session_scope
from dexlang.repl.core import ReplCore, help_text
from dexlang.runtime import plan_program
from dexlang.runtime.report import summary_table, verdict_text

from .repl_testlib import table_rows

ROOT = Path(__file__).resolve().parents[2]
PEG = ROOT / "programs" / "peg_in_hole.dex"


@pytest.fixture()
def core() -> ReplCore:
    repl = ReplCore(ROOT)
    assert repl.feed_line(":load programs/peg_in_hole.dex").startswith("loaded")
    return repl


@pytest.fixture()
def highs() -> Iterator[str]:
    """The test suite's plug-in method (tests/forces/method_highs.py, scipy's HiGHS), registered
    while the test runs."""
    spec = importlib.util.spec_from_file_location(
        "method_highs", ROOT / "tests" / "forces" / "method_highs.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    register_method(module.METHOD)
    yield module.METHOD.name
    unregister_method(module.METHOD.name)


def test_help_lists_every_command_and_every_method_of_the_registry(core: ReplCore, highs: str) -> None:
    out = core.feed_line(":help")
    assert out == help_text("lp")
    lines = out.splitlines()
    for name, hint in COMMANDS.items():
        assert f"  {name:<9} {hint}" in lines
    assert ":reset" in COMMANDS and "lp|" not in out  # no second list of the methods
    assert "Force methods (:method NAME; in use: lp):" in lines
    start = lines.index("Force methods (:method NAME; in use: lp):") + 1
    listed = [line.split()[0] for line in lines[start : start + len(method_names())]]
    assert listed == list(method_names()) and listed[-1] == highs  # the plug-in too
    width = max(map(len, method_names()))
    for name in method_names():
        assert f"  {name:<{width}}  {method_summary(name)}" in lines
    assert (
        lines[-1]
        == "Errors in typed entries read <repl>:LINE:COLUMN, LINE counting the lines entered so far."
    )


def test_method_takes_the_registrys_names_when_asked(core: ReplCore, highs: str) -> None:
    assert core.feed_line(":method") == f"method lp (choose {', '.join(method_names())})"
    assert core.feed_line(f":method {highs}") == f"method {highs}"
    assert core.feed_line(":method fastest") == (
        f"error: unknown method 'fastest' (choose {', '.join(method_names())})"
    )
    assert core.method == highs


def test_reset_forgets_the_moves_and_keeps_the_definitions(core: ReplCore) -> None:
    core.feed_line("grasp tripod")
    core.feed_line("approach(5 mm)")
    assert (
        core.feed_line(":reset")
        == "reset: 1 move(s) forgotten; the next move starts from the object's declared pose"
    )
    assert core.plan is None and core.statements_text() == ""
    assert core.feed_line(":show plan") == "nothing planned yet: type a move or :plan TASK"
    assert "FREE_MOVE before any grasp" in core.feed_line("approach(5 mm)")  # the grasp is gone too
    core.feed_line("grasp tripod")
    out = core.feed_line("approach(5 mm)")
    assert table_rows(out)[0][:2] == ["0", "FREE_MOVE"]  # numbered from 0 again
    assert core.plan.moves[0].t_start == 0.0


def test_reset_all_empties_the_session(core: ReplCore) -> None:
    core.feed_line("grasp tripod")
    core.feed_line("approach(5 mm)")
    assert (
        core.feed_line(":reset all")
        == "reset: the session is empty (1 move(s) and every definition forgotten)"
    )
    assert core.feed_line(":list") == "(nothing defined yet)"
    assert core.feed_line(":reset everything") == "error: :reset takes nothing or 'all', not 'everything'"
    assert core.feed_line("use hands.karlsruhe") == "defined hand karlsruhe"  # definable again


def test_command_arguments_complete(core: ReplCore, highs: str) -> None:
    scope = session_scope(core.session, core.base_dir)
    assert [c.label for c in commands(":method h", ROOT, scope)[1]] == ["hooke-jeeves", highs]
    assert [c.label for c in commands(":reset ", ROOT, scope)[1]] == ["all"]
    assert [c.label for c in commands(":plan ins", ROOT, scope)[1]] == ["insert", "insert_box"]
    prefix, found = commands(":show pe", ROOT, scope)
    assert prefix == "pe" and [(c.label, c.kind) for c in found] == [
        ("peg", "object"),
        ("peg_length", "constant"),
        ("peg_radius", "constant"),
    ]
    assert [c.label for c in commands(":show pl", ROOT, scope)[1]] == ["plan"]


def test_load_completes_paths_with_spaces_and_from_home(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "my programs").mkdir()
    (tmp_path / "my programs" / "first try.dex").write_text("const a = 1 mm\n")
    (tmp_path / "my programs" / "notes.txt").write_text("not a program\n")
    assert [c.label for c in commands(":load my", tmp_path)[1]] == ["my programs/"]
    prefix, found = commands(":load my programs/fi", tmp_path)
    assert prefix == "fi" and [(c.label, c.kind) for c in found] == [("first try.dex", "file")]
    assert [c.label for c in commands(":load my programs/", tmp_path)[1]] == ["first try.dex"]
    monkeypatch.setenv("HOME", str(tmp_path))
    assert [c.label for c in commands(":load ~/my programs/f", ROOT)[1]] == ["first try.dex"]
    core = ReplCore(tmp_path)
    assert core.feed_line(":load my programs/first try.dex").startswith("loaded my programs/first try.dex")


def _slippery(tmp_path: Path) -> Path:
    """The peg program with too little friction: touch() breaks a limit as the guard fires."""
    variant = tmp_path / "slippery.dex"
    variant.write_text(PEG.read_text().replace("model PF mu 0.4 fmax 10 N", "model PF mu 0.05 fmax 10 N"))
    return variant


@pytest.mark.slow
def test_an_infeasible_entry_says_so_with_dex_runs_verdict(tmp_path: Path) -> None:
    variant = _slippery(tmp_path)
    core = ReplCore(tmp_path)
    core.feed_line(":load slippery.dex")
    core.feed_line("grasp tripod")
    assert "error" not in core.feed_line("approach(10 mm)")
    out = core.feed_line("touch()")
    text = variant.read_text().replace("  insert()\n}", "}")  # main(): grasp, approach, touch
    program = compile_source(text, str(variant), tmp_path)
    reference = plan_program(program, "lp")
    verdict = verdict_text(reference, program)
    guarded = next(i for i, line in enumerate(text.split("\n"), start=1) if "GUARDED_MOVE" in line)
    assert verdict is not None and verdict.startswith(
        f"{variant}:{guarded}:3: error: infeasible plan: 2 of 363 steps break a limit; first at step 361"
    )
    assert out.endswith("\n" + verdict.replace(str(variant), "slippery.dex"))
    assert core.plan.status == "infeasible" and core.moves.count == 2  # kept: it ran to its end


def test_a_plan_infeasible_since_an_earlier_entry_says_so_in_one_line(core: ReplCore) -> None:
    core.feed_line("grasp tripod")
    pushed = core.feed_line(
        "FREE_MOVE translate (0, 0, -1) mm in hand over 0.5 s step 10 ms force weight + box { fx [0, 20] N }"
    )
    assert "<repl>:3:1: error: infeasible plan: 51 of 51 steps break a limit; first at step 0" in pushed
    later = core.feed_line("approach(1 mm)")  # feasible itself: the verdict is not repeated
    assert later.splitlines()[-1] == (
        "note: the session's plan is infeasible since move 0 (line 3); :show plan gives its verdict"
    )
    shown = core.feed_line(":show plan")
    assert shown == summary_table(core.plan) + "\n" + verdict_text(core.plan, core.program)
    assert "<repl>:3:1: error: infeasible plan: 51 of 151 steps break a limit" in shown

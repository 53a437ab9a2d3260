"""Moves typed at the REPL run at once through the real runtime; :plan, :show plan, :preview."""

from __future__ import annotations

import urllib.request
from pathlib import Path

import pytest

from dexlang.compiler import compile_file
from dexlang.plan import plan_to_json
from dexlang.repl.core import ReplCore
from dexlang.runtime import plan_program
from dexlang.runtime.report import summary_table

ROOT = Path(__file__).resolve().parents[2]
PEG = ROOT / "programs" / "peg_in_hole.dex"


@pytest.fixture()
def repl() -> ReplCore:
    core = ReplCore(ROOT)
    core.feed_line(":load programs/peg_in_hole.dex")
    return core


def _rows(table: str) -> list[str]:
    """The move rows of a result table (its header, rule, notes and legend dropped)."""
    lines = table.splitlines()
    head = next(k for k, line in enumerate(lines) if line.startswith("#"))
    assert lines[head].split()[:3] == ["#", "move", "line"] and set(lines[head + 1]) == {"-"}
    return [line for line in lines[head + 2 :] if line[:2].strip().isdigit()]


def test_a_typed_move_runs_at_once_and_prints_its_row(repl: ReplCore) -> None:
    assert repl.feed_line("grasp tripod") == "ok (no moves)"
    out = repl.feed_line("approach(5 mm)")
    rows = _rows(out)
    assert len(rows) == 1 and rows[0].split()[:2] == ["0", "FREE_MOVE"]
    out = repl.feed_line("FREE_MOVE translate (0, 0, -2) mm in hand over 0.5 s step 50 ms force weight")
    rows = _rows(out)
    assert len(rows) == 1 and rows[0].split()[:2] == ["1", "FREE_MOVE"]
    assert repl.plan is not None and len(repl.plan.moves) == 2
    assert repl.feed_line(":show plan") == summary_table(repl.plan)
    assert "2 move(s) run in this session" in repl.feed_line(":list")


@pytest.mark.slow
def test_moves_continue_where_the_last_one_ended(repl: ReplCore) -> None:
    repl.feed_line("grasp tripod")
    repl.feed_line("approach(5 mm)")
    repl.feed_line("approach(5 mm)")
    steps = plan_to_json(repl.plan)["steps"]
    start, end = steps[0]["object_pose"]["position"][2], steps[-1]["object_pose"]["position"][2]
    assert end == pytest.approx(start - 0.010, abs=1e-6)


def test_a_multi_line_move_runs_when_its_box_closes(repl: ReplCore) -> None:
    repl.feed_line("grasp tripod")
    assert repl.feed_line("FREE_MOVE translate (0, 0, -3) mm in hand over 0.5 s step 50 ms") == ""
    assert repl.feed_line("          force weight + box { fx [0, 100] mN") == ""
    out = repl.feed_line("          fz [0, 100] mN }")
    assert _rows(out)[0].split()[:2] == ["0", "FREE_MOVE"]


def test_a_move_before_any_grasp_is_an_error_and_nothing_is_kept(repl: ReplCore) -> None:
    out = repl.feed_line("approach(5 mm)")
    assert "error" in out and "grasp" in out and "^" in out
    assert repl.plan is None and repl.statements_text() == ""


def test_a_physics_error_prints_its_caret_and_keeps_the_session(repl: ReplCore) -> None:
    repl.feed_line("grasp tripod")
    repl.feed_line("approach(5 mm)")
    before = repl.plan
    out = repl.feed_line("FREE_MOVE translate (0, 0, -300) mm in hand over 1 s force weight")
    lines = out.splitlines()
    assert _rows(out)[0].split()[:2] == ["1", "FREE_MOVE"]
    head = next(k for k, line in enumerate(lines) if line.startswith("<repl>:4:1: error: "))
    assert "hits 'hole1'" in lines[head]
    assert lines[head + 1] == "    FREE_MOVE translate (0, 0, -300) mm in hand over 1 s force weight"
    assert lines[head + 2] == "    " + "^" * len(lines[head + 1].strip())
    assert lines[head + 3].startswith("hint: keep the path at least")
    assert repl.plan is before
    assert repl.statements_text() == "grasp tripod\napproach(5 mm)"
    assert _rows(repl.feed_line("approach(2 mm)"))[0].split()[:2] == ["1", "FREE_MOVE"]


@pytest.mark.slow
def test_plan_command_prints_the_runtime_table(repl: ReplCore) -> None:
    out = repl.feed_line(":plan main()")
    expected = summary_table(plan_program(compile_file(PEG), "lp"))
    assert out == expected
    kinds = [row.split()[1] for row in _rows(out)]
    assert kinds == ["FREE_MOVE", "GUARDED_MOVE", "COMPLIANT_MOVE"]
    assert repl.feed_line(":plan") == out  # the session's own run
    assert repl.feed_line(":show plan") == out


@pytest.mark.slow
def test_method_changes_the_planner(repl: ReplCore) -> None:
    repl.feed_line(":method hooke-jeeves")
    repl.feed_line("grasp tripod")
    repl.feed_line("approach(5 mm)")
    assert repl.plan.method == "hooke-jeeves"


@pytest.mark.slow
def test_preview_follows_the_session(repl: ReplCore) -> None:
    repl.preview_port = 0
    repl.feed_line("grasp tripod")
    repl.feed_line("approach(5 mm)")
    try:
        out = repl.feed_line(":preview")
        assert out.startswith("preview at http://127.0.0.1:") and out.endswith("(follows the session)")
        preview = repl.preview
        first = preview.step_count
        with urllib.request.urlopen(preview.url, timeout=10) as page:
            assert page.status == 200
        repl.feed_line("approach(5 mm)")
        assert repl.preview is preview
        assert preview.step_count > first
        assert preview.step == preview.step_count - 1
        assert repl.feed_line(":preview") == out  # already running: same server
    finally:
        repl.close()
    assert repl.preview is None


def test_save_after_moves_writes_a_program_that_replays_them(repl: ReplCore, tmp_path: Path) -> None:
    repl.feed_line("grasp tripod")
    repl.feed_line("approach(5 mm)")
    repl.feed_line("FREE_MOVE translate (0, 0, -2) mm in hand over 0.5 s step 50 ms force weight")
    saved = tmp_path / "session.dex"
    assert repl.feed_line(f":save {saved}") == f"saved {saved}"
    text = saved.read_text()
    assert "task repl_session() {\n    grasp tripod\n    approach(5 mm)\n" in text
    assert text.rstrip().endswith("run repl_session()") and "run main()" not in text
    program = compile_file(saved)
    assert [m.kind.value for m in program.moves] == ["FREE_MOVE", "FREE_MOVE"]
    replay = plan_program(program, "lp")
    assert len(plan_to_json(replay)["steps"]) == len(plan_to_json(repl.plan)["steps"])


def test_a_typed_run_plans_that_call(tmp_path: Path) -> None:
    core = ReplCore(ROOT)
    text = PEG.read_text().replace("run main()", "")
    for line in text.splitlines():
        core.feed_line(line)
    out = core.feed_line("run main()")
    kinds = [row.split()[1] for row in _rows(out)]
    assert kinds == ["FREE_MOVE", "GUARDED_MOVE", "COMPLIANT_MOVE"]
    assert core.session.run_call == "main()"

"""Moves typed one by one plan incrementally and give the plan of the same moves in a file.

The issue's case: after loading the peg-in-hole program's definitions, typing ``grasp tripod``,
``approach(10 mm)``, ``touch()`` said the guard never held while ``dex run`` said it fired.  The
cause: the hole's ``error`` was written on the later COMPLIANT_MOVE, and the runtime displaced
the hole by the error of the first compliant move into it - in the file, the touch() before the
insertion met the displaced hole; typed, the insertion was not typed yet and touch() met the
declared one.  The error is now the hole's (``hole ... error x ..``; on a move it is a check
error), so every move sees one real hole, typed or in a file; these tests hold the REPL to the
file's plan step by step, through failures, Ctrl-C, and changes of the world and the method.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from dexlang.compiler import compile_file, compile_source
from dexlang.plan import Plan
from dexlang.repl.core import ReplCore
from dexlang.runtime import plan_program
from dexlang.runtime.moves.guarded import GUARD_CHUNK
from dexlang.semantics.session import Session

ROOT = Path(__file__).resolve().parents[2]
PEG = ROOT / "programs" / "peg_in_hole.dex"
#: the per-step arrays compared (positions, joints, contact geometry, forces, margins, times)
FIELDS = (
    "t",
    "move",
    "object_position",
    "object_rotation",
    "joints",
    "fingertip_position",
    "point",
    "eta",
    "xi",
    "force",
    "external_wrench",
    "joint_torques",
    "margin",
)


def line_of(kind: str) -> int:
    """The line of the first move of ``kind`` in the peg program."""
    return next(i for i, text in enumerate(PEG.read_text().split("\n"), start=1) if kind in text)


@pytest.fixture(scope="module")
def file_plan() -> Plan:
    """``dex run programs/peg_in_hole.dex``'s plan: main() is grasp, approach, touch, insert."""
    return plan_program(compile_file(PEG), "lp")


def _loaded(**options: object) -> ReplCore:
    core = ReplCore(ROOT, **options)  # type: ignore[arg-type]
    assert core.feed_line(":load programs/peg_in_hole.dex").startswith("loaded")
    return core


def assert_same_plan(plan: Plan, reference: Plan) -> None:
    """Step for step the same plan: every per-step array to 1e-9, the moves' records and events."""
    assert plan.step_count == reference.step_count and plan.status == reference.status
    assert [len(b) for b in plan.blocks] == [len(b) for b in reference.blocks]
    for name in FIELDS:
        ours = np.concatenate([getattr(b, name) for b in plan.blocks])
        theirs = np.concatenate([getattr(b, name) for b in reference.blocks])
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-9, err_msg=name)
    for mine, file_move in zip(plan.moves, reference.moves, strict=True):
        assert (mine.index, mine.kind, mine.first_step, mine.last_step) == (
            file_move.index,
            file_move.kind,
            file_move.first_step,
            file_move.last_step,
        )
        assert mine.least_margin == pytest.approx(file_move.least_margin, abs=1e-9)
        assert [(e.kind, e.step, e.message) for e in mine.events] == [
            (e.kind, e.step, e.message) for e in file_move.events
        ]


@pytest.mark.slow
def test_the_issues_case_the_guard_fires_as_in_the_file(file_plan: Plan) -> None:
    core = _loaded()
    assert core.feed_line("grasp tripod") == "ok (no moves)"
    core.feed_line("approach(10 mm)")
    out = core.feed_line("touch()")
    (fired,) = file_plan.moves[1].events
    assert (fired.kind, fired.message) == ("guard_fired", "guard 'object.fz > 200 mN' fired")
    assert fired.t == pytest.approx(3.3058, abs=5e-5)
    assert f"+{fired.t - file_plan.moves[1].t_start:.3f} s  {fired.message}" in out
    (typed,) = core.plan.moves[1].events
    assert (typed.kind, typed.step, typed.t) == (fired.kind, fired.step, pytest.approx(fired.t, abs=1e-12))


@pytest.mark.slow
def test_moves_typed_one_by_one_give_the_files_plan_step_for_step(file_plan: Plan) -> None:
    core = _loaded()
    for entry in ("grasp tripod", "approach(10 mm)", "touch()", "insert()"):
        core.feed_line(entry)
    assert core.plan.status == "ok"
    assert_same_plan(core.plan, file_plan)


def test_an_entry_compiles_and_plans_only_its_own_moves(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each entry is compiled once, alone, and planned from where the last one ended: the
    steps planned per entry are that entry's, never the session's again."""
    compiled: list[str] = []
    original = Session.check_statements

    def counting(self: Session, text: str, *args: object, **kwargs: object) -> object:
        compiled.append(text.strip())
        return original(self, text, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(Session, "check_statements", counting)
    planned: list[tuple[str, int, int]] = []

    @contextmanager
    def recording(total: int, what: str) -> Iterator[Callable[[int], None]]:
        done = [0]
        yield lambda n: done.__setitem__(0, done[0] + n)
        planned.append((what, total, done[0]))

    core = _loaded(progress=recording)
    steps = []
    up = "FREE_MOVE translate (0, 0, 2) mm in hand over 1 s step 10 ms force weight"
    for entry in ("grasp tripod", "approach(10 mm)", "touch()", up):
        before = 0 if core.plan is None else core.plan.step_count
        core.feed_line(entry)
        steps.append(core.plan.step_count - before if core.plan else 0)
    assert compiled == ["grasp tripod", "approach(10 mm)", "touch()", up]
    assert [what for what, _, _ in planned] == ["planning move 0", "planning move 1", "planning move 2"]
    # told of exactly the new steps (the first move's first step has no earlier one to share)
    assert [done for _, _, done in planned] == steps[1:] == [101, 262, 100]
    # the total is the moves' samples: touch() may stop early (its guard fired at 262 of 401)
    assert [total for _, total, _ in planned] == [101, 401, 101]


@pytest.mark.slow
def test_a_failed_entry_is_undone_and_the_session_goes_on_as_the_file(file_plan: Plan) -> None:
    core = _loaded()
    core.feed_line("grasp tripod")
    core.feed_line("approach(10 mm)")
    out = core.feed_line("FREE_MOVE translate (0, 0, -300) mm in hand over 1 s force weight")
    assert "<repl>:4:1: error: the object hits 'hole1' during a FREE_MOVE" in out
    assert len(core.plan.moves) == 1 and core.moves.count == 1
    core.feed_line("touch()")
    core.feed_line("insert()")
    assert_same_plan(core.plan, file_plan)


@pytest.mark.slow
def test_ctrl_c_during_a_plan_keeps_the_session_and_the_plan_goes_on_as_the_file(file_plan: Plan) -> None:
    """Ctrl-C arrives as KeyboardInterrupt wherever the plan is; here after 130 steps of touch()."""
    stop_after = [None]

    @contextmanager
    def interrupting(total: int, what: str) -> Iterator[Callable[[int], None]]:
        done = [0]

        def on_step(n: int) -> None:
            done[0] += n
            if stop_after[0] is not None and done[0] >= stop_after[0]:
                raise KeyboardInterrupt

        yield on_step

    core = _loaded(progress=interrupting)
    core.feed_line("grasp tripod")
    core.feed_line("approach(10 mm)")
    stop_after[0] = 130
    out = core.feed_line("touch()")
    # the plan sees it when a chunk of the guarded move is recorded: after 130 steps rounded up
    done = -(-130 // GUARD_CHUNK) * GUARD_CHUNK
    assert out == (
        f"interrupted: the entry was stopped at move 1 (GUARDED_MOVE, line {line_of('GUARDED_MOVE')}), "
        f"step {101 + done}, t = {2.0 + 0.005 * done:.2f} s; "  # approach: 101 steps, 2 s; touch: 5 ms a step
        "nothing of it is kept, and the session is as it was before it"
    )
    assert (
        len(core.plan.moves) == 1
        and core.plan.step_count == 101
        and core.statements_text() == ("grasp tripod\napproach(10 mm)")
    )
    stop_after[0] = None
    core.feed_line("touch()")
    core.feed_line("insert()")
    assert_same_plan(core.plan, file_plan)


def test_ctrl_c_while_definitions_are_checked_leaves_nothing_behind(monkeypatch: pytest.MonkeyPatch) -> None:
    from dexlang.semantics.checker import Checker

    core = _loaded()
    kinds = core.session.kinds()

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    with monkeypatch.context() as patch:
        patch.setattr(Checker, "check_alone", interrupted)
        out = core.feed_line("task lower() { approach(1 mm) }\nconst extra = 1 mm")
    assert (
        out
        == "interrupted: the entry was stopped; nothing of it is kept, and the session is as it was before it"
    )
    assert core.session.kinds() == kinds
    assert core.feed_line("task lower() { approach(1 mm) }") == "defined task lower"  # the name is free


@pytest.mark.slow
def test_a_part_defined_after_the_moves_plans_them_again_as_the_file_would() -> None:
    """The world is the program's: a table defined after two moves is there for them too."""
    table = "environment { table low at (0, 0, -400) mm normal (0, 0, 1) stiffness 20 N/mm mu 0.5 }"
    core = _loaded()
    for entry in ("grasp tripod", "approach(10 mm)", table):
        core.feed_line(entry)
    out = core.feed_line("touch()")
    assert (
        out.splitlines()[0]
        == "note: the environment changed: the session's 1 earlier move(s) were planned again"
    )
    text = PEG.read_text().replace("task main() {", table + "\n\ntask main() {")
    text = text.replace("  insert()\n}", "}")  # main(): grasp, approach, touch
    reference = plan_program(compile_source(text, str(PEG), ROOT), "lp")
    assert_same_plan(core.plan, reference)
    assert [p["name"] for p in core.plan.environment] == ["bench", "hole1", "low"]


@pytest.mark.slow
def test_another_method_plans_the_session_again_with_it() -> None:
    core = _loaded()
    core.feed_line("grasp tripod")
    core.feed_line("approach(10 mm)")
    assert core.feed_line(":method socp") == "method socp"
    out = core.feed_line("approach(2 mm)")
    assert (
        out.splitlines()[0]
        == "note: the force method changed: the session's 1 earlier move(s) were planned again"
    )
    assert core.plan.method == "socp" and [m.index for m in core.plan.moves] == [0, 1]
    program = compile_source(
        PEG.read_text().replace("  touch()\n  insert()\n", "  approach(2 mm)\n"), str(PEG), ROOT
    )
    assert_same_plan(core.plan, plan_program(program, "socp"))


def test_ctrl_c_during_a_typed_runs_plan_keeps_the_run() -> None:
    @contextmanager
    def interrupting(total: int, what: str) -> Iterator[Callable[[int], None]]:
        def on_step(n: int) -> None:
            raise KeyboardInterrupt

        yield on_step

    core = ReplCore(ROOT, progress=interrupting)
    core.feed_line(":load programs/peg_in_hole.dex")
    # stopped where the first chunk of steps ends (its size is the runtime's)
    assert re.fullmatch(
        rf"interrupted: the plan of run main\(\) was stopped at move 0 \(FREE_MOVE, line {line_of('FREE_MOVE')}\), "
        r"step \d+, t = [\d.]+ s; nothing of it is kept, the definitions and the run stay \(:plan plans it again\)",
        core.feed_line("run main()"),
    )
    assert core.session.run_call == "main()" and core.plan is None

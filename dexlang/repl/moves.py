"""The moves of a REPL session, planned as they are typed: one plan that goes on (issue 14).

Each statement entry (moves, task calls, ``grasp NAME``, ``repeat``) is checked and compiled on
its own, after the statements kept before it (:class:`Continuation`: the grasp held, the
nominal pose and the numbering of the moves go on; :meth:`dexlang.semantics.Session.check_statements`
then :func:`dexlang.compiler.compile_checked`), and planned by
extending the session's plan (:meth:`dexlang.runtime.Executor.extend`): the object, the
kinematic state, the world's friction and the clock go on from where the last entry left
them.  So an entry costs its own moves, never the session's again, and the plan is step for
step the plan of the same statements written one after the other in a task of a file.

An entry is kept only when its moves plan without a physics error.  One that fails, or that
Ctrl-C (``KeyboardInterrupt``) stops anywhere, is undone (:meth:`~dexlang.runtime.Executor.restore`)
and the session goes on as it was before it.  A plan is planned with one force method in one
world: when the method changed (``:method``) or the world did (an environment part defined
after moves were planned), the kept statements are planned again from the start before the
new ones, so that the plan stays the one a file would give.

Every entry is compiled from its text placed at its line in the session
(:attr:`Typed.source`), so that every place in it reads ``<repl>:LINE:COLUMN`` with the
session's line numbers, however long ago it was typed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from msgspec import Struct
from msgspec.structs import replace

from dexlang.compiled.ir import Transform
from dexlang.compiler import compile_checked, end_pose, sample_count
from dexlang.repl.progress import Progress, no_progress
from dexlang.semantics.session import Session
from dexlang.semantics.tasks import NO_GRASP

if TYPE_CHECKING:
    from dexlang.compiled.ir import HandDef, Program
    from dexlang.kinematics import HandModel
    from dexlang.plan import Plan
    from dexlang.runtime.executor import Executor

__all__ = [
    "Typed",
    "Outcome",
    "Interrupted",
    "SessionMoves",
    "Continuation",
    "continue_statements",
    "stopped_at",
]


class Continuation(Struct, frozen=True):
    """Where statements typed after earlier ones go on: the grasp the earlier ones ended with
    (``""``: none yet), the nominal object pose their last move ends in (None: the object's
    declared pose), and how many moves and trajectory samples they made."""

    grasp: str = NO_GRASP
    pose: Transform | None = None
    moves: int = 0
    samples: int = 0

    def after(self, program: Program, grasp: str) -> Continuation:
        """Where statements go on after ``program`` (compiled from here), which ended in ``grasp``."""
        if not program.moves:
            return replace(self, grasp=grasp)
        return Continuation(
            grasp,
            end_pose(program.moves[-1].trajectory),
            self.moves + len(program.moves),
            self.samples + sum(sample_count(m.motion.time_law) for m in program.moves),
        )


def continue_statements(
    session: Session, text: str, after: Continuation, filename: str = "<repl>"
) -> tuple[Program, Continuation]:
    """The program of statements typed after those that ended at ``after``, compiled as they
    would be after the earlier ones in one task, and where the next ones go on."""
    run = session.check_statements(text, filename, after.grasp)
    program = compile_checked(
        run.program, run.sources, start=after.pose, first_index=after.moves, samples_before=after.samples
    )
    return program, after.after(program, run.grasp)


class Typed(Struct, frozen=True):
    """An entry as typed: its ``text`` and the session line its first line is on (from 1)."""

    text: str
    line: int

    @property
    def source(self) -> str:
        """The text at its place in the session: ``line - 1`` empty lines before it, so that
        the parser's lines are the session's."""
        return "\n" * (self.line - 1) + self.text


class Outcome(Struct, frozen=True):
    """What planning an entry gave.

    ``plan``: the session's plan with the entry's moves (when they failed: the plan as it
    failed, the session's own plan being back as before), None when the entry has no moves;
    ``first``: the index of the entry's first move; ``kept``: whether the entry is now part of
    the session; ``replanned``: how many earlier moves were planned again first, ``why``
    (``"the force method"`` or ``"the environment"`` changed), and ``earlier_failed``: whether
    those failed (then the entry was not run).
    """

    plan: Plan | None
    first: int
    kept: bool
    replanned: int = 0
    why: str = ""
    earlier_failed: bool = False


class Interrupted(KeyboardInterrupt):
    """Ctrl-C stopped a plan; ``where`` says where it was (move, step, plan time)."""

    def __init__(self, where: str) -> None:
        super().__init__(where)
        self.where = where


#: Where a plan stopped before it began.
BEFORE = "before its first move"


def stopped_at(executor: Executor) -> str:
    """Where a running plan is: ``at move 2 (GUARDED_MOVE, line 9), step 130, t = 1.3 s``."""
    moves = executor.plan.moves
    if not moves:
        return BEFORE
    move = moves[-1]
    return (
        f"at move {move.index} ({move.kind}, line {move.line}), step {executor.recorded}, "
        f"t = {executor.last_t:.4g} s"
    )


class SessionMoves:
    """The statements kept in a REPL session and the plan that goes on with each entry."""

    def __init__(self, session: Session) -> None:
        self.session = session
        #: the statement entries kept, in order
        self.typed: list[Typed] = []
        #: where the next statements go on
        self.after = Continuation()
        #: the program of the entry planned last (its source lines, its hand for the preview)
        self.program: Program | None = None
        self._executor: Executor | None = None
        self._hand: tuple[HandDef, HandModel] | None = None

    @property
    def count(self) -> int:
        """The moves the kept statements made."""
        return self.after.moves

    @property
    def plan(self) -> Plan | None:
        """The session's plan of the kept statements (None before the first move, or while it
        is to be planned again)."""
        return None if self._executor is None else self._executor.plan

    def text(self) -> str:
        """The kept statements as typed, one entry after the other."""
        return "\n".join(t.text for t in self.typed)

    def reset(self) -> int:
        """Forget the kept statements and their plan (the next move starts from the object's
        declared pose, without a grasp); returns how many moves were forgotten."""
        count = self.count
        self.typed.clear()
        self.after = Continuation()
        self._executor = None
        return count

    def hand_model(self, program: Program) -> HandModel:
        """The Pinocchio model of ``program``'s hand, built once per hand definition."""
        if self._hand is None or self._hand[0] is not program.hand:
            from pathlib import Path

            from dexlang.kinematics import HandModel

            self._hand = (program.hand, HandModel.from_def(program.hand, Path(program.file).parent))
        return self._hand[1]

    def run(self, typed: Typed, method: str, progress: Progress = no_progress) -> Outcome:
        """Compile and plan one statement entry after the kept ones; keep it when it plans.

        ``progress`` is shown while it plans.  Raises SourceErrors for an entry that does not
        check, :class:`Interrupted` when Ctrl-C stopped the plan (nothing of the entry is kept,
        the session's plan is as before)."""
        program, after = continue_statements(self.session, typed.source, self.after)
        if not program.moves:
            self._keep(typed, after)
            return Outcome(None, after.moves, True)
        self.program = program
        why, earlier = self._earlier(program, method)
        first, last = program.moves[0].index, program.moves[-1].index
        what = f"planning move {first}" if first == last else f"planning moves {first}-{last}"
        if earlier is not None and self.count:
            what += f" (and the {self.count} before, again)"
        total = sum(_steps(p) for p in [*(earlier or ()), program])
        again = self.count if earlier is not None else 0
        with progress(total, what) as on_step:
            try:
                if earlier is not None:
                    failed = self._plan_again(program, method, earlier, on_step)
                    if failed is not None:
                        return Outcome(failed, 0, False, again, why, earlier_failed=True)
                executor = self._executor
                assert executor is not None
                plan = _planned(executor, program, on_step, undo=True)
            except KeyboardInterrupt as stop:  # e.g. while the hand model is built
                raise stop if isinstance(stop, Interrupted) else Interrupted(BEFORE) from None
        kept = plan.error is None
        if kept:
            self._keep(typed, after)
        return Outcome(plan, first, kept, again, why)

    def _keep(self, typed: Typed, after: Continuation) -> None:
        self.typed.append(typed)
        self.after = after

    def _earlier(self, program: Program, method: str) -> tuple[str, list[Program] | None]:
        """``(why, None)`` when the session's plan can go on with ``program`` (same method, same
        world), else what changed and the kept statements compiled again, to be planned again."""
        current = self._executor
        if current is None and not self.count:
            return "", []  # a first move: nothing to plan again
        if current is None:  # stopped while planning them again: again
            why = ""
        elif current.method != method:
            why = "the force method"
        elif not current.same_world(program):
            why = "the environment"
        else:
            return "", None
        programs, after = [], Continuation()
        for typed in self.typed:
            earlier, after = continue_statements(self.session, typed.source, after)
            programs.append(earlier)
        return why, programs

    def _plan_again(
        self, program: Program, method: str, earlier: list[Program], on_step: Callable[[int], None] | None
    ) -> Plan | None:
        """A new plan of the kept statements' ``earlier`` programs in ``program``'s world with
        ``method``; their plan when it fails (there is then no session plan until the next
        entry tries again, as after Ctrl-C here)."""
        from dexlang.runtime.executor import Executor

        self._executor = None
        executor = Executor(replace(program, moves=()), method, hand_model=self.hand_model(program))
        for moves in earlier:
            if moves.moves:
                plan = _planned(executor, moves, on_step, undo=False)
                if plan.error is not None:
                    return plan
        self._executor = executor
        return None


def _steps(program: Program) -> int:
    """The steps ``program``'s moves plan at most (a guarded move may stop early)."""
    return sum(len(m.trajectory.times) for m in program.moves)


def _planned(
    executor: Executor, program: Program, on_step: Callable[[int], None] | None, *, undo: bool
) -> Plan:
    """Extend ``executor``'s plan with ``program``'s moves, ``on_step`` told of the steps.
    With ``undo``, a plan that fails is returned as it failed (a copy) and the executor
    restored; anything that stops it (Ctrl-C: :class:`Interrupted`) restores it too."""
    checkpoint = executor.checkpoint() if undo else None
    executor.on_step = on_step
    try:
        plan = executor.extend(program)
    except KeyboardInterrupt:
        where = stopped_at(executor)
        if checkpoint is not None:
            executor.restore(checkpoint)
        raise Interrupted(where) from None
    except BaseException:
        if checkpoint is not None:
            executor.restore(checkpoint)
        raise
    finally:
        executor.on_step = None
    if plan.error is not None and checkpoint is not None:
        failed = replace(plan, moves=list(plan.moves), blocks=list(plan.blocks))
        executor.restore(checkpoint)
        return failed
    return plan

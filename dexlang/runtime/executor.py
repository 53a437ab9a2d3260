"""The executor: runs a compiled program's moves against the simulated world (report sec. 2).

For each move the executor

1. takes the move's grasp (a new grasp: the initial configuration from the pre-selected contact
   points, report sec. 3; checked against the environment, :mod:`.preflight`);
2. lets the move's runner (:mod:`dexlang.runtime.moves`, one per kind) say where the object
   goes - the commanded screw motion, or for a COMPLIANT_MOVE the motion that its stiffness law
   executes against the environment;
3. follows it with the kinematic core (report sec. 3: rolling fingertips, RK4), in chunks of
   the runner's ``chunk`` steps (64 for a guarded move, so that it can stop where its
   condition starts to hold with little integrated past it; 512 otherwise), every stage
   vectorised over a chunk's steps;
4. evaluates each chunk (:mod:`.evaluation`): the external wrench (weight + environment), the
   force area, and the contact forces, internal forces and joint torques of the force core
   (report sec. 4-6), robust over the area and the step's actual wrench;
5. asks the runner where the move stops and records the steps it keeps (:mod:`.recorder`).

The plan's verdict (:class:`dexlang.plan.Plan` ``status``): ``failed`` when a physics error
stopped it (the plan up to there is kept, the error located at its move with a caret),
``infeasible`` when it ran to its end but some step breaks a limit (every such move carries the
advice that would make it feasible, verified), ``ok`` otherwise.

A plan can go on with more moves (:meth:`Executor.extend`: the REPL's moves, typed one by one,
are each planned once), and an extension that failed or was interrupted can be undone
(:meth:`Executor.checkpoint`, :meth:`Executor.restore`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from msgspec import Struct

from dexlang.compiled.ir import (
    GraspDef,
    GuardedSpec,
    HoleBlock,
    Move,
    Program,
    TablePlane,
    Transform,
    to_jsonable,
)
from dexlang.contacts import ContactSpec, contact_specs
from dexlang.errors import PhysicsError
from dexlang.forces import advise
from dexlang.forces.batch import prepare_by_rank
from dexlang.forces.geometry import StepGeometries
from dexlang.kinematics import HandModel, KinematicState, RollingIntegrator, initial_state
from dexlang.plan import Event, FingerInfo, HandInfo, MoveRecord, Plan, StepBlock, Verdict
from dexlang.runtime.evaluation import Chunk, Evaluator, area_box
from dexlang.runtime.moves import RUNNERS, MoveRunner
from dexlang.runtime.preflight import check_fingertips_apart, check_grasp_against_environment
from dexlang.runtime.recorder import BlockRecorder, ChunkRows
from dexlang.runtime.world import World

__all__ = ["plan_program", "Executor", "Checkpoint"]


def plan_program(
    program: Program,
    method: str = "lp",
    on_step: Callable[[int], None] | None = None,
    *,
    hand_model: HandModel | None = None,
    max_steps: int | None = None,
    **options: Any,
) -> Plan:
    """Execute every move of ``program`` and return the plan (never raises PhysicsError: a
    physics failure ends the plan and is stored in ``Plan.error``).

    ``hand_model``: a :class:`HandModel` of ``program.hand`` built earlier (sweeps and the REPL
    reuse one across plans); ``max_steps``: stop after that many steps (a quick look; the plan
    then says ``complete: false``); ``options`` go to the force method."""
    return Executor(program, method, on_step, hand_model=hand_model, max_steps=max_steps, **options).run()


class Checkpoint(Struct, frozen=True):
    """An executor as it was (:meth:`Executor.checkpoint`): its attributes, and copies of what
    it changes in place (the plan's lists and verdict, the open block, the world's friction)."""

    attributes: dict[str, Any]
    moves: list[MoveRecord]
    blocks: list[StepBlock]
    outcome: tuple[Any, Verdict | None, bool]  # the plan's error, verdict and complete flag
    block: BlockRecorder | None
    anchors: list[np.ndarray | None]


class Executor:
    """Runs a program move by move, keeping the object pose, the kinematic state and the world
    (friction) between moves."""

    def __init__(
        self,
        program: Program,
        method: str = "lp",
        on_step: Callable[[int], None] | None = None,
        *,
        hand_model: HandModel | None = None,
        max_steps: int | None = None,
        **options: Any,
    ) -> None:
        self.program = program
        self.method = method
        self.options = options
        self.on_step = on_step
        self.max_steps = max_steps
        self.hand = hand_model or HandModel.from_def(program.hand, Path(program.file).parent)
        self.pose = Transform(program.object.pose.position.copy(), program.object.pose.rotation.copy())
        self.t = 0.0
        self.world = World(program.environment, program.object)
        self.state: KinematicState | None = None
        self.integrator: RollingIntegrator
        self.evaluator: Evaluator
        self.grasp: GraspDef | None = None
        self.specs: tuple[ContactSpec, ...] = ()
        self.block: BlockRecorder | None = None
        self.recorded = 0  # plan steps recorded so far
        self.last_t = 0.0  # the plan time of the last recorded step
        self.plan = Plan(
            program.file,
            method,
            hand_info(self.hand),
            _object_json(program),
            [_part_json(p, d) for p, d in zip(self.world.parts, program.environment, strict=True)],
        )
        # the infeasible steps of the current move: geometry, force area, actual wrench
        self._infeasible: list[tuple[StepGeometries, list[np.ndarray], np.ndarray]] = []
        self._block_shown = False  # the open block's steps so far are the plan's last block

    @property
    def contact_names(self) -> tuple[str, ...]:
        return tuple(s.finger for s in self.specs)

    def plan_step(self, k: int, first: int) -> int:
        """The plan step index that row ``k`` of the current chunk (new rows from ``first``) gets."""
        return self.recorded + k - first

    # -- driving -----------------------------------------------------------------------
    def run(self) -> Plan:
        """Execute the program's moves (after :meth:`extend`: the moves it was given)."""
        if self._block_shown:  # the open block goes on
            self.plan.blocks.pop()
            self._block_shown = False
        for move in self.program.moves:
            if self.max_steps is not None and self.recorded >= self.max_steps:
                self.plan.complete = False
                break
            t_start = self.t
            try:
                self.run_move(move)
            except PhysicsError as err:
                self.plan.error = self._located(err, move, t_start)
                self._stop_move(self.plan.error)
                break
        if self.block is not None and self.block.count:  # shown, and kept open for extend()
            self.plan.blocks.append(self.block.block())
            self._block_shown = True
        self.plan.verdict = _verdict(self.plan)
        return self.plan

    def same_world(self, program: Program) -> bool:
        """Whether ``program`` has this plan's hand, object and environment (the same objects),
        so that :meth:`extend` can go on with its moves."""
        mine = self.program
        return (
            program.hand is mine.hand
            and program.object is mine.object
            and len(program.environment) == len(mine.environment)
            and all(a is b for a, b in zip(program.environment, mine.environment))
        )

    def extend(self, program: Program) -> Plan:
        """Go on with the moves of ``program`` after those planned so far, and return the plan.

        ``program`` is the same world (:meth:`same_world`) with moves that continue this plan's,
        numbered from ``len(plan.moves)`` on
        (:func:`dexlang.repl.moves.continue_statements` compiles them so).  They start
        where the plan ended - the object's pose, the kinematic state and grasp, the world's
        friction, the clock and the open block of steps - so that the plan is, step for step,
        the plan of all the moves at once.  A plan that failed or was cut by ``max_steps``
        cannot go on (ValueError)."""
        if self.plan.error is not None or not self.plan.complete:
            raise ValueError("a plan that failed or was cut short cannot go on")
        if not self.same_world(program):
            raise ValueError("the program's hand, object or environment is not the plan's")
        if program.moves and program.moves[0].index != len(self.plan.moves):
            raise ValueError(
                f"the moves go on from move {len(self.plan.moves)}, not {program.moves[0].index}"
            )
        self.program = program
        return self.run()

    def checkpoint(self) -> Checkpoint:
        """The executor as it is now, for :meth:`restore` (cheap: copies of lists, not of steps)."""
        plan = self.plan
        return Checkpoint(
            dict(vars(self)),
            list(plan.moves),
            list(plan.blocks),
            (plan.error, plan.verdict, plan.complete),
            None if self.block is None else self.block.copy(),
            self.world.snapshot(),
        )

    def restore(self, checkpoint: Checkpoint) -> None:
        """Undo everything since ``checkpoint``: an :meth:`extend` that failed, or that an
        exception (e.g. ``KeyboardInterrupt``) stopped anywhere, leaves the plan, the open block,
        the world and the state as they were, ready to go on with other moves.  (The hand
        model, integrator and evaluator keep no state between chunks.)"""
        vars(self).update(checkpoint.attributes)
        plan = self.plan
        plan.moves[:] = checkpoint.moves
        plan.blocks[:] = checkpoint.blocks
        plan.error, plan.verdict, plan.complete = checkpoint.outcome
        self.block = None if checkpoint.block is None else checkpoint.block.copy()
        self.world.restore(checkpoint.anchors)

    def run_move(self, move: Move) -> MoveRecord:
        """Execute one move, appending its steps and record to the plan."""
        record = MoveRecord(
            move.index,
            move.kind.value,
            move.grasp,
            move.span,
            self.t,
            self.t,
            self.recorded,
            self.recorded - 1,
            sensor=move.spec.sensor if isinstance(move.spec, GuardedSpec) else None,
        )
        self.plan.moves.append(record)
        self._infeasible = []
        self._take_grasp(move)
        runner = RUNNERS[move.kind](self, move, self.pose)
        record.force_area = _force_area_box(move, runner, self.pose)
        times = runner.times
        if self.max_steps is not None:
            room = self.max_steps - self.recorded + (1 if self.recorded else 0)
            if room < len(times):
                times = times[: max(room, 2)]
                self.plan.complete = False
        state = self.state
        assert state is not None
        k = 0
        while True:
            stop_at = min(k + runner.chunk, len(times) - 1)
            chunk_times = times[k : stop_at + 1].copy()
            # a chunk's first state was recorded already (the previous chunk's or move's last),
            # except at the very start of the plan
            first = 0 if not self.recorded else 1
            states, failure = self._integrate(state, runner, chunk_times, self.recorded - first)
            if len(states) <= first:
                raise failure or PhysicsError("no state could be integrated", span=move.span)
            chunk = self.evaluator.evaluate(runner, states, chunk_times[: len(states)])
            last_chunk = stop_at >= len(times) - 1 and failure is None
            stop = runner.stop(chunk, first, last_chunk and len(states) == len(chunk_times))
            if stop.end < len(chunk) - 1:
                runner.keep(chunk, stop.end)
            self._record(record, runner, chunk, first, stop.end)
            state = self.state
            assert state is not None  # the chunk recorded its last state
            if stop.error is not None:
                raise stop.error
            if stop.done:
                break
            if failure is not None:  # the steps before the kinematic failure are in the plan
                raise failure
            if stop_at >= len(times) - 1:
                break
            k = stop_at
        self._finish_move(record, runner)
        return record

    def _stop_move(self, err: PhysicsError) -> None:
        """Close the record of the move an error stopped, with the error as its last event."""
        record = self.plan.moves[-1]
        if record.last_step >= record.first_step:
            record.t_end = self.last_t
        step = int(err.data.get("step", record.last_step))
        record.events.append(
            Event("error", float(err.data.get("t", record.t_end)), step, err.message, dict(err.data))
        )

    # -- pieces ------------------------------------------------------------------------
    def _take_grasp(self, move: Move) -> None:
        grasp = self.program.grasp_of(move)
        if self.grasp is grasp:
            return
        first_grasp = self.grasp is None
        self._close_block()
        self.grasp = grasp
        self.integrator = RollingIntegrator(self.hand, self.program.object, grasp)
        self.state = initial_state(self.hand, self.program.object, self.pose, grasp)
        check_grasp_against_environment(self.hand, self.world, self.state, grasp, object_too=first_grasp)
        check_fingertips_apart(self.hand, self.state, grasp)
        self.specs = contact_specs(grasp)
        self.evaluator = Evaluator(
            self.program.object, self.specs, self.hand.torque_limits, self.method, self.options
        )
        self.block = BlockRecorder(
            self.specs, self.state.contact_fingers, self.hand.joint_slices, self.recorded
        )

    def _close_block(self) -> None:
        if self.block is not None and self.block.count:
            self.plan.blocks.append(self.block.block())
        self.block = None

    def _integrate(
        self, state: KinematicState, runner: MoveRunner, times: np.ndarray, step_offset: int
    ) -> tuple[list[KinematicState], PhysicsError | None]:
        """The states at ``times``; on a kinematic failure the states before it and the error."""
        try:
            return list(self.integrator.run(state, runner.path, times, step_offset=step_offset).states), None
        except PhysicsError as err:
            partial = getattr(err, "partial_run", None)
            return (list(partial.states) if partial is not None else []), err

    def _record(self, record: MoveRecord, runner: MoveRunner, chunk: Chunk, first: int, end: int) -> None:
        """Record rows ``first..end`` of ``chunk`` (none when ``end < first``)."""
        rows = slice(first, end + 1)
        count = end + 1 - first
        if count > 0:
            assert self.block is not None
            times = chunk.times[rows]
            phase, insertion, has = runner.extras(times)
            self.block.add(
                record.index,
                ChunkRows(chunk.stack, chunk.forces, rows, self.t + times, phase, insertion, has),
            )
            self._update_record(record, chunk, rows)
            bad = first + np.flatnonzero(~chunk.forces.feasible[rows])
            if bad.size:
                self._infeasible.append(
                    (chunk.geometry.subset(bad), list(chunk.area[bad]), chunk.external[bad])
                )
            self.recorded += count
            self.last_t = float(self.t + times[-1])
            record.last_step = self.recorded - 1
            record.lambda_basis = str(chunk.forces.basis[end])
            if self.on_step:
                self.on_step(count)
        self.state = chunk.states[end]
        self.pose = Transform(self.state.object_position.copy(), self.state.object_rotation.copy())

    def _update_record(self, record: MoveRecord, chunk: Chunk, rows: slice) -> None:
        """The move record's aggregates over the chunk's recorded rows (vectorised over them)."""
        forces, stack = chunk.forces, chunk.stack
        margins = forces.margin[rows]
        k = int(np.argmin(margins))
        if margins[k] < record.least_margin:
            record.least_margin = float(margins[k])
            record.worst_step = self.recorded + k
        bad = np.flatnonzero(~forces.feasible[rows])
        if bad.size and record.infeasible_steps == 0:
            j = rows.start + int(bad[0])
            record.events.append(
                Event(
                    "infeasible",
                    self.t + float(chunk.times[j]),
                    self.recorded + int(bad[0]),
                    forces.message(j),
                    {"margin": float(forces.margin[j]), **_named_binding(forces.binding(j), self.specs)},
                )
            )
        record.infeasible_steps += int(bad.size)
        torques = [float(np.abs(t[rows]).max(initial=0.0)) for t in forces.joint_torques]
        record.max_abs_torque = max([record.max_abs_torque, *torques])
        record.max_gap = max(record.max_gap, float(np.abs(stack.gap[rows]).max()))
        # the joint closest to a limit: the first (step, finger, joint) with the least margin
        q = stack.q[rows]
        widest = max(lim.shape[0] for lim in self.hand.limits)
        margin_q = np.full((q.shape[0], len(self.hand.limits), widest), np.inf)
        for i, (sl, lim) in enumerate(zip(self.hand.joint_slices, self.hand.limits, strict=True)):
            margin_q[:, i, : lim.shape[0]] = np.minimum(q[:, sl] - lim[:, 0], lim[:, 1] - q[:, sl])
        step, i, j = map(int, np.unravel_index(int(np.argmin(margin_q)), margin_q.shape))
        least = float(margin_q[step, i, j])
        if record.closest_joint_limit is None or least < record.closest_joint_limit[2]:
            record.closest_joint_limit = (self.hand.finger_names[i], j, least)

    def _finish_move(self, record: MoveRecord, runner: MoveRunner) -> None:
        record.t_end = self.last_t
        t_move = record.t_end - self.t
        self.t = record.t_end
        record.events.extend(runner.finish(record.last_step, record.t_end, t_move))
        if self._infeasible:
            self._advise(record)

    def _advise(self, record: MoveRecord) -> None:
        """Verified advice for the move's infeasible steps (:mod:`dexlang.forces.advice`)."""
        geoms, areas, actual = zip(*self._infeasible, strict=True)
        groups = prepare_by_rank(
            StepGeometries.join(geoms),
            self.specs,
            [a for part in areas for a in part],
            np.concatenate(actual),
        )
        batches = [batch for _, batch in groups]
        record.advice = tuple(advise(batches, self.method, **self.options).phrases())
        event = next(e for e in record.events if e.kind == "infeasible")
        steps = record.last_step - record.first_step + 1
        event.message = (
            f"{record.infeasible_steps} of {steps} steps infeasible, from step {event.step}; worst at step "
            f"{record.worst_step} (margin {record.least_margin:.4g} N); first: {event.message}; "
            f"would fix the move: {'; '.join(record.advice)}"
        )
        event.data["advice"] = list(record.advice)

    def _located(self, err: PhysicsError, move: Move, t_start: float) -> PhysicsError:
        """Complete a physics error from inside a move with the move, its source span and line,
        and plan time (the kinematic core reports ``time`` on the move's own clock)."""
        if err.data.get("move") is None:
            err.data["move"] = move.index
        if "time" in err.data and "t" not in err.data:
            err.data["t"] = t_start + float(err.data.pop("time"))
        if err.span is None:
            err.span = move.span
        if err.span is not None and err.source_line is None:
            err.source_line = self.program.source_line(err.span.file, err.span.line)
        return err


def hand_info(hand: HandModel) -> HandInfo:
    """The plan's description of the hand."""
    return HandInfo(
        hand.name,
        tuple(
            FingerInfo(n, tuple(j), float(r), np.asarray(lim), np.asarray(t))
            for n, j, r, lim, t in zip(
                hand.finger_names,
                hand.joint_names,
                hand.tip_radius,
                hand.limits,
                hand.torque_limits,
                strict=True,
            )
        ),
        dict(hand.sources),
    )


def _force_area_box(move: Move, runner: MoveRunner, start: Transform) -> dict[str, Any] | None:
    """The move's force area as one box ``{lo, hi}`` (object frame, at the move's start): the
    spec's box and its spectrum's box summed (the runtime's area, without weight and constant)."""
    box = area_box(move.force, runner, start.rotation[None])
    return None if box is None else {"lo": box[0][0].tolist(), "hi": box[1][0].tolist()}


def _named_binding(binding: dict[str, Any], specs: tuple[ContactSpec, ...]) -> dict[str, Any]:
    data = dict(binding)
    data["finger"] = specs[data["finger"]].finger
    return data


def _verdict(plan: Plan) -> Verdict | None:
    """The infeasible steps' summary, when a complete-or-stopped plan has any."""
    bad = [m for m in plan.moves if m.infeasible_steps]
    if not bad:
        return None
    first = min((e.step, m.index) for m in bad for e in m.events if e.kind == "infeasible")
    worst = min(bad, key=lambda m: m.least_margin)
    return Verdict(
        infeasible_steps=sum(m.infeasible_steps for m in bad),
        total_steps=plan.step_count,
        first_step=first[0],
        first_move=first[1],
        worst_step=int(worst.worst_step if worst.worst_step is not None else first[0]),
        worst_move=worst.index,
        worst_margin=worst.least_margin,
    )


def _object_json(program: Program) -> dict[str, Any]:
    obj = program.object
    data: dict[str, Any] = {
        "name": obj.name,
        "shape": obj.shape.value,
        "mass": obj.mass,
        "com": obj.com.tolist(),
    }
    if obj.radius is not None:
        data["radius"] = obj.radius
    if obj.length is not None:
        data["length"] = obj.length
    if obj.half_extents is not None:
        data["half_extents"] = obj.half_extents.tolist()
    return data


def _part_json(part: TablePlane | HoleBlock, declared: TablePlane | HoleBlock) -> dict[str, Any]:
    """An environment part as the world has it; a hole displaced by its ``error`` also says
    where the program declared it (``declared_pose``)."""
    data = to_jsonable(part)
    data.pop("span", None)
    data["kind"] = "table" if isinstance(part, TablePlane) else "hole"
    if isinstance(part, HoleBlock) and isinstance(declared, HoleBlock) and part.error:
        data["declared_pose"] = to_jsonable(declared.pose)
    return data

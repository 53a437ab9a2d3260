"""The executor: runs a compiled program's moves against the simulated world (report sec. 2).

For each move the executor

1. builds the object path: the commanded screw motion (FREE_MOVE, GUARDED_MOVE) or, for a
   COMPLIANT_MOVE, the commanded motion plus the compliant support's deflection: into a hole
   under the insertion simulator's reaction wrench, elsewhere in quasi-static equilibrium with
   the environment's push (:mod:`dexlang.runtime.compliance`);
2. follows it with the kinematic core (report sec. 3: rolling fingertips, RK4), in chunks so
   that a guarded move can stop where its condition starts to hold;
3. computes the external wrench at each step (weight + environment or insertion reaction),
   and the contact forces, internal forces and joint torques with the force core (report
   sec. 4-6), robust over the move's force area (Rule 3 of sec. 5) and the step's own wrench;
4. evaluates the move's semantics: a FREE_MOVE must not collide; a GUARDED_MOVE ends at the
   instant its sensor condition starts to hold (located inside the step by interpolating the
   condition's margin and integrating a partial step), or with a warning at the motion's end,
   or with an error at its timeout; a COMPLIANT_MOVE ends early on jamming or wedging.

Decisions: the force area of a step is the move's force spec (weight, box and spectrum,
summed as boxes, report sec. 5 "task polyeder") **plus the step's actual wrench as one more
vertex**, so the internal force is valid for what really acts even where the programmer's area
is too small.  A move may start touching the environment (e.g. after a guarded contact); a
FREE_MOVE collides when the penetration grows beyond its starting value.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dexlang.compiled.ir import (
    ForceSpec,
    GraspDef,
    Move,
    MoveKind,
    Program,
    Transform,
    condition_text,
)
from dexlang.contacts import ContactSpec
from dexlang.errors import PhysicsError
from dexlang.forces import StepGeometry, advise, prepare, solve_steps
from dexlang.forces.force_area import box_vertices
from dexlang.forces.transforms import rotate_wrench
from dexlang.kinematics import (
    HandModel,
    KinematicState,
    RollingIntegrator,
    initial_state,
)
from dexlang.motion import ScrewPath, sample_times
from dexlang.runtime.compliance import (
    Compliant,
    actual_environment,
    plan_compliant_contact,
    plan_compliant_path,
)
from dexlang.runtime.plan import Event, MoveRecord, Plan, StepRecord, named_binding
from dexlang.runtime.sensors import (
    SensorReadings,
    closest_comparison,
    condition_margin,
    holds,
)
from dexlang.runtime.world import (
    contact_wrench_hand,
    environment_contact,
    object_surface_samples,
    weight_wrench_hand,
)

__all__ = ["plan_program", "Executor"]

CHUNK = 64  # steps integrated before a guard is looked at
GUARD_TIME_TOL = 1e-9  # s, how closely a guard's firing instant is located
GUARD_MAX_ITERATIONS = 60


@dataclass
class _StepData:
    """Everything computed for a batch of steps before they become records."""

    states: list[KinematicState]
    wrenches_obj: np.ndarray  # (S, 6) actual external wrench, object frame
    env_wrench_obj: np.ndarray  # (S, 6) environment part only (what the F/T sensor reads)
    penetration: np.ndarray  # (S,)
    forces: list
    geoms: list[StepGeometry]
    vertices: list[np.ndarray]


def plan_program(
    program: Program,
    method: str = "lp",
    on_step: Callable[[int], None] | None = None,
    *,
    hand_model: HandModel | None = None,
    max_steps: int | None = None,
) -> Plan:
    """Execute every move of ``program`` and return the plan (never raises PhysicsError:
    a physics failure ends the plan and is stored in ``Plan.error``).

    ``hand_model``: a :class:`HandModel` of ``program.hand`` built earlier (sweeps and the REPL
    reuse one across plans); ``max_steps``: stop after that many steps (a quick look; the plan
    then says ``complete: false``)."""
    return Executor(program, method, on_step, hand_model=hand_model, max_steps=max_steps).run()


class Executor:
    """Runs a program move by move, keeping the object pose and kinematic state between moves."""

    def __init__(
        self,
        program: Program,
        method: str = "lp",
        on_step: Callable[[int], None] | None = None,
        *,
        hand_model: HandModel | None = None,
        max_steps: int | None = None,
    ) -> None:
        self.program = program
        self.method = method
        self.on_step = on_step
        self.max_steps = max_steps
        self.hand = hand_model or HandModel.from_def(program.hand, Path(program.file).parent)
        self.pose = (program.object.pose.position.copy(), program.object.pose.rotation.copy())
        self.t = 0.0
        self.state: KinematicState | None = None
        self.integrator: RollingIntegrator | None = None
        self.grasp: GraspDef | None = None
        self.environment = actual_environment(program)
        self.surface_samples = object_surface_samples(program.object)
        self.plan = Plan(program, method, _hand_json(self.hand), self.environment)

    # -- driving -----------------------------------------------------------------------
    def run(self) -> Plan:
        for move in self.program.moves:
            if self.max_steps is not None and len(self.plan.steps) >= self.max_steps:
                self.plan.complete = False
                break
            t_start = self.t
            try:
                self.run_move(move)
            except PhysicsError as err:
                self.plan.error = _located(err, move, t_start)
                self._stop_move(self.plan.error)
                break
        return self.plan

    def run_move(self, move: Move) -> MoveRecord:
        """Execute one move, appending its steps and record to the plan."""
        record = MoveRecord(move, self.t, self.t, len(self.plan.steps), len(self.plan.steps) - 1)
        self.plan.moves.append(record)
        self._take_grasp(move)
        compliant: Compliant | None = None
        if move.kind is MoveKind.COMPLIANT and move.hole is not None:
            compliant = plan_compliant_path(self.program, self.environment, move, Transform(*self.pose))
            path = compliant.path
        elif move.kind is MoveKind.COMPLIANT:
            compliant = plan_compliant_contact(self._environment_wrench, move, Transform(*self.pose))
            path = compliant.path
        else:
            path = ScrewPath(move.motion, Transform(*self.pose))
        times = sample_times(path.duration, move.motion.time_law.dt)
        if self.max_steps is not None:
            room = self.max_steps - len(self.plan.steps) + (1 if self.plan.steps else 0)
            if room < len(times):
                times = times[: max(room, 2)]
                self.plan.complete = False
        start_penetration: float | None = None
        best_guard: tuple[float, str, float] | None = None
        fired_at: float | None = None
        state = self.state
        k = 0
        while True:
            stop = min(k + CHUNK, len(times) - 1)
            chunk_times = times[k : stop + 1].copy()
            # a chunk's first state was recorded already (the previous chunk's or move's last),
            # except at the very start of the plan
            first = 0 if not self.plan.steps else 1
            states, failure = self._integrate(state, path, chunk_times, len(self.plan.steps) - first)
            if len(states) <= first:
                raise failure
            chunk_times = chunk_times[: len(states)]
            data = self._evaluate(states, move, compliant)
            if start_penetration is None:
                start_penetration = float(data.penetration[0])
            if move.kind is MoveKind.FREE:
                self._check_collision(move, record, data, chunk_times, first, start_penetration)
            fired = None
            if move.kind is MoveKind.GUARDED:
                fired, best_guard = self._check_guard(
                    move, record, data, chunk_times, first, best_guard, path
                )
            end = fired if fired is not None else len(chunk_times) - 1
            jam = compliant.stop_index(chunk_times[first : end + 1]) if compliant else None
            if jam is not None:
                end = first + jam
            self._record(move, record, data, chunk_times, first, end, compliant)
            state = self.state
            if fired is not None:
                fired_at = self.t + float(chunk_times[fired])
            if fired is not None or jam is not None:
                break
            if failure is not None:  # the steps before the kinematic failure are in the plan
                raise failure
            if stop >= len(times) - 1:
                break
            k = stop
        self._finish_move(move, record, best_guard, fired_at, compliant)
        return record

    def _stop_move(self, err: PhysicsError) -> None:
        """Close the record of the move an error stopped, with the error as its last event."""
        record = self.plan.moves[-1]
        if record.last_step >= record.first_step:
            record.t_end = self.plan.steps[record.last_step].t
        step = int(err.data.get("step", record.last_step))
        record.events.append(
            Event("error", float(err.data.get("t", record.t_end)), step, err.message, dict(err.data))
        )

    # -- pieces ------------------------------------------------------------------------
    def _take_grasp(self, move: Move) -> None:
        grasp = self.program.grasp_of(move)
        if self.grasp is grasp:
            return
        self.grasp = grasp
        self.integrator = RollingIntegrator(self.hand, self.program.object, grasp)
        self.state = initial_state(self.hand, self.program.object, self.pose, grasp)
        self.contact_specs = [ContactSpec(c.model, c.mu, c.mu_n, c.f_max, c.finger) for c in grasp.contacts]

    def _integrate(
        self, state: KinematicState, path, times: np.ndarray, step_offset: int
    ) -> tuple[list[KinematicState], PhysicsError | None]:
        """The states at ``times``; on a kinematic failure the states before it and the error."""
        try:
            return list(self.integrator.run(state, path, times, step_offset=step_offset).states), None
        except PhysicsError as err:
            partial = getattr(err, "partial_run", None)
            return (list(partial.states) if partial is not None else []), err

    def _evaluate(self, states: list[KinematicState], move: Move, compliant: Compliant | None) -> _StepData:
        obj = self.program.object
        wrenches, env, depth, geoms = [], [], [], []
        for s in states:
            position, rotation = s.object_position, s.object_rotation
            weight = rotate_wrench(rotation.T, weight_wrench_hand(obj, position, rotation))
            if compliant is not None:
                env_obj = compliant.reaction_object(s.t, rotation)
                pen = 0.0
            else:
                env_hand, pen = self._environment_wrench(position, rotation)
                env_obj = rotate_wrench(rotation.T, env_hand)
            wrenches.append(weight + env_obj)
            env.append(env_obj)
            depth.append(pen)
            geoms.append(
                StepGeometry.from_kinematic_state(s, [self.hand.torque_limits[i] for i in s.contact_fingers])
            )
        wrenches_arr = np.array(wrenches)
        vertices = [
            self._force_area(move.force, w, s, compliant) for w, s in zip(wrenches_arr, states, strict=True)
        ]
        # infeasible steps are diagnosed (what would fix them) only when recorded: a guarded
        # move's chunk runs on past its firing instant, and those steps are dropped
        forces = solve_steps(geoms, self.contact_specs, vertices, wrenches_arr, method=self.method)
        return _StepData(states, wrenches_arr, np.array(env), np.array(depth), forces, geoms, vertices)

    def _environment_wrench(self, position: np.ndarray, rotation: np.ndarray) -> tuple[np.ndarray, float]:
        total = np.zeros(6)
        deepest = 0.0
        for part in self.environment:
            contact = environment_contact(part, self.program.object, position, rotation, self.surface_samples)
            if contact is not None:
                total += contact_wrench_hand(contact, position)
                deepest = max(deepest, contact.penetration)
        return total, deepest

    def _force_area(
        self, spec: ForceSpec, actual: np.ndarray, state: KinematicState, compliant: Compliant | None
    ) -> np.ndarray:
        """The step's force-area vertices (object frame): the spec's boxes summed (a box again),
        its 2^k corners over the k non-degenerate axes, plus the actual wrench as the last."""
        rotation = state.object_rotation
        base = spec.constant.copy()
        if spec.weight:
            base += rotate_wrench(
                rotation.T, weight_wrench_hand(self.program.object, state.object_position, rotation)
            )
        lo, hi = np.zeros(6), np.zeros(6)
        if spec.area is not None:
            lo, hi = lo + spec.area.lo, hi + spec.area.hi
        if spec.spectrum is not None and compliant is not None:
            s_lo, s_hi = compliant.spectrum_box_object(rotation)
            lo, hi = lo + s_lo, hi + s_hi
        hi = np.where(hi - lo > 1e-12, hi, lo)  # rotation round-off is no tolerance
        return base + box_vertices(lo, hi, unique=True)

    def _fail_at(
        self, move: Move, record: MoveRecord, data: _StepData, times: np.ndarray, first: int, k: int
    ) -> int:
        """Record the chunk's steps up to and including step ``k``, where the move fails; its
        index in the plan."""
        self._record(move, record, data, times, first, max(k, first), None)
        return len(self.plan.steps) - 1

    def _check_collision(
        self, move: Move, record: MoveRecord, data: _StepData, times: np.ndarray, first: int, start: float
    ) -> None:
        grown = np.nonzero(data.penetration > start + 1e-6)[0]
        if grown.size:
            k = int(grown[0])
            step = self._fail_at(move, record, data, times, first, k)
            raise PhysicsError(
                "the object hits the environment during a FREE_MOVE (use a GUARDED_MOVE to make contact)",
                span=move.span,
                step=step,
                t=self.t + float(times[k]),
                penetration=float(data.penetration[k]),
            )

    def _readings(self, data: _StepData, k: int) -> SensorReadings:
        s, f = data.states[k], data.forces[k]
        return SensorReadings(
            object_wrench=data.env_wrench_obj[k],
            contact_forces=f.forces_hand,
            contact_normals=s.normals,
            joint_torques=f.joint_torques,
            object_position=s.object_position,
            finger_names=tuple(c.finger for c in self.grasp.contacts),
        )

    def _check_guard(
        self,
        move: Move,
        record: MoveRecord,
        data: _StepData,
        times: np.ndarray,
        first: int,
        best: tuple[float, str, float] | None,
        path,
    ) -> tuple[int | None, tuple[float, str, float] | None]:
        """The index in the chunk where the guard fires (after refining that step), if any."""
        condition = move.sensor.condition
        previous = None
        for k in range(len(times)):
            readings = self._readings(data, k)
            margin = condition_margin(condition, readings)
            comparison, value = closest_comparison(condition, readings)
            if best is None or margin > best[0]:
                best = (margin, comparison.text, value)
            timeout = move.sensor.timeout
            if k >= first and holds(condition, readings):
                if k > 0 and previous is not None:
                    self._locate_guard(data, k, times, previous, move, path)
                return k, best
            if k >= first and timeout is not None and times[k] > timeout:
                step = self._fail_at(move, record, data, times, first, k)
                raise PhysicsError(
                    f"GUARDED_MOVE timed out after {timeout:g} s: '{condition_text(condition)}' never held",
                    span=move.span,
                    step=step,
                    t=self.t + float(times[k]),
                    closest=best[1],
                    closest_value=best[2],
                )
            previous = margin
        return None, best

    def _locate_guard(
        self, data: _StepData, k: int, times: np.ndarray, margin_before: float, move: Move, path
    ) -> None:
        """Replace step ``k`` by the first instant in ``(t_{k-1}, t_k]`` where the guard holds.

        The condition's margin is continuous in time but may have a kink inside the step (a
        contact starting there), so one interpolation is not enough: regula falsi with the
        Illinois modification brackets the crossing, integrating partial RK4 steps from
        ``t_{k-1}``, until the bracket is under ``GUARD_TIME_TOL``; the state kept is the
        bracket's end where the condition holds.
        """
        condition = move.sensor.condition
        t_lo, t_hi = float(times[k - 1]), float(times[k])
        m_lo, m_hi = margin_before, condition_margin(condition, self._readings(data, k))
        best: _StepData | None = None
        side = 0
        for _ in range(GUARD_MAX_ITERATIONS):
            if t_hi - t_lo <= GUARD_TIME_TOL:
                break
            t = t_lo - m_lo * (t_hi - t_lo) / (m_hi - m_lo) if m_hi != m_lo else 0.5 * (t_lo + t_hi)
            t = float(np.clip(t, t_lo + 0.01 * (t_hi - t_lo), t_hi - 0.01 * (t_hi - t_lo)))
            state = self.integrator.step(data.states[k - 1], path, times[k - 1], t - times[k - 1])
            trial = self._evaluate([state], move, None)
            readings = self._readings(trial, 0)
            margin = condition_margin(condition, readings)
            if holds(condition, readings):
                t_hi, m_hi, best = t, margin, trial
                m_lo = m_lo * 0.5 if side == 1 else m_lo
                side = 1
            else:
                t_lo, m_lo = t, margin
                m_hi = m_hi * 0.5 if side == -1 else m_hi
                side = -1
        if best is not None:
            times[k] = t_hi
            data.states[k] = best.states[0]
            data.wrenches_obj[k] = best.wrenches_obj[0]
            data.env_wrench_obj[k] = best.env_wrench_obj[0]
            data.penetration[k] = best.penetration[0]
            data.forces[k] = best.forces[0]
            data.geoms[k] = best.geoms[0]
            data.vertices[k] = best.vertices[0]

    def _record(
        self,
        move: Move,
        record: MoveRecord,
        data: _StepData,
        times: np.ndarray,
        first: int,
        end: int,
        compliant: Compliant | None,
    ) -> None:
        for k in range(first, end + 1):
            s, f = data.states[k], data.forces[k]
            index = len(self.plan.steps)
            if not f.feasible and not any(e.kind == "infeasible" for e in record.events):
                batch = prepare([data.geoms[k]], self.contact_specs, data.vertices[k], data.wrenches_obj[k])
                advice = "; ".join(advise(batch, self.method).phrases())
                record.events.append(
                    Event(
                        "infeasible",
                        self.t + float(times[k]),
                        index,
                        f"{f.message}; would fix it: {advice}",
                        {"margin": f.margin, **named_binding(f.binding, self.grasp.contacts)},
                    )
                )
            split = (f.manipulation_hand, f.forces_hand - f.manipulation_hand)
            phase, insertion = compliant.sample_json(s.t) if compliant else (None, None)
            kinematics = s.to_step_json()
            frames = s.object_rotation @ s.contact_rotations  # C_oi in the hand frame
            for contact, gap, frame in zip(kinematics["contacts"], s.gap, frames, strict=True):
                contact["gap"] = float(gap)
                contact["frame"] = frame.tolist()
            self.plan.steps.append(
                StepRecord(
                    self.t + float(times[k]),
                    move.index,
                    s.object_position,
                    s.object_rotation,
                    kinematics,
                    f,
                    split,
                    self.grasp.contacts,
                    s.contact_fingers,
                    len(self.hand.finger_names),
                    phase,
                    insertion,
                )
            )
            record.least_margin = min(record.least_margin, float(f.margin))
            record.max_abs_torque = max(
                record.max_abs_torque, *(float(np.max(np.abs(t))) for t in f.joint_torques)
            )
            record.max_gap = max(record.max_gap, float(np.max(np.abs(s.gap))))
            if self.on_step:
                self.on_step(1)
        self.state = data.states[end]
        self.pose = (self.state.object_position.copy(), self.state.object_rotation.copy())
        record.lambda_basis = data.forces[end].lambda_basis
        record.last_step = len(self.plan.steps) - 1

    def _finish_move(
        self, move: Move, record: MoveRecord, best_guard, fired_at: float | None, compliant: Compliant | None
    ) -> None:
        record.t_end = self.plan.steps[record.last_step].t
        self.t = record.t_end
        if move.kind is MoveKind.GUARDED and (fired_at is not None or self.plan.complete):
            text = condition_text(move.sensor.condition)
            if fired_at is not None:
                record.events.append(
                    Event(
                        "guard_fired",
                        fired_at,
                        record.last_step,
                        f"guard '{text}' fired at t = {fired_at:.4f} s",
                        {"condition": text},
                    )
                )
            else:
                _, closest, value = best_guard
                record.events.append(
                    Event(
                        "guard_not_fired",
                        record.t_end,
                        record.last_step,
                        f"warning: guard '{text}' never held; closest: '{closest}' with the sensor at {value:.6g} (SI)",
                        {"condition": text, "closest": closest, "closest_value": value},
                    )
                )
        if compliant is not None:
            record.events.extend(compliant.events(record, self.plan))
        record.closest_joint_limit = self._closest_joint_limit(record)

    def _closest_joint_limit(self, record: MoveRecord) -> tuple[str, int, float]:
        best = ("", 0, np.inf)
        for step in self.plan.steps[record.first_step : record.last_step + 1]:
            for i, (joints, lim) in enumerate(zip(step.kinematics["joints"], self.hand.limits)):
                q = np.asarray(joints)
                margins = np.minimum(q - lim[:, 0], lim[:, 1] - q)
                j = int(np.argmin(margins))
                if margins[j] < best[2]:
                    best = (self.hand.finger_names[i], j, float(margins[j]))
        return best


def _located(err: PhysicsError, move: Move, t_start: float) -> PhysicsError:
    """Complete a physics error from inside a move with the move, its source span, and plan
    time (the kinematic core reports ``time`` on the move's own clock)."""
    if err.data.get("move") is None:
        err.data["move"] = move.index
    if "time" in err.data and "t" not in err.data:
        err.data["t"] = t_start + float(err.data.pop("time"))
    if err.span is None:
        err.span = move.span
    return err


def _hand_json(hand: HandModel) -> dict:
    return {
        "name": hand.name,
        "fingers": [
            {"name": n, "joints": list(j), "tip_radius": float(r)}
            for n, j, r in zip(hand.finger_names, hand.joint_names, hand.tip_radius)
        ],
        "torque_limits": [t.tolist() for t in hand.torque_limits],
        "joint_limits": [lim.tolist() for lim in hand.limits],
    }

"""The cheap stages of the grasp search: reject early, then order what is left.

Each stage takes the job (:class:`~dexlang.grasps.job.GraspJob`, with its trace) and a list of
candidates and returns one :class:`Screened` per candidate; the force core solves all the
candidates' steps of one contact layout as one batch (report sec. 6.3's LP, batched like the
steps of one move), whatever candidate they belong to.

1. **reach** (exact, at every grasp the task takes, at the pose it takes it): each contact's
   fingertip centre must be reachable within the joint limits (for fingers of the report's
   sec. 7 type by the closed form alone, so an unreachable contact costs a few microseconds; for
   others by the initial configuration of :func:`dexlang.kinematics.initial_state`), the
   fingertip must face the contact, and no finger may start inside the environment
   (:func:`dexlang.runtime.preflight.check_grasp_against_environment`) nor two fingertips
   inside each other (:func:`~dexlang.runtime.preflight.check_fingertips_apart`) - exactly what
   a plan checks when it takes the grasp.
2. **screen** (:func:`screen`, approximate): the contacts held fixed on the object at a few key
   poses of each move (its first and last step, the reference's worst, and the fifth step of the
   task for the limits in the first steps), the fingers placed by the closed form (the branch
   nearest the previous pose), the fingertip checked to face the contact; the margin there over
   the step's force area and actual wrench.  The first step is exact (nothing has rolled yet).
   Hands whose fingers have no closed form are screened at the first step only.
3. **rolling** (:func:`rolling`, approximate): the rolling fingertips integrated by the kinematic
   core itself (:class:`~dexlang.kinematics.RollingIntegrator`, RK4) along the trace at a coarse
   step - a few samples per move, the plan's own resolution around kinks of a compliant path
   (:mod:`~dexlang.grasps.trace`) - with its joint-limit, reach and singularity checks, and the
   margin at every sample.  On the sec. 7 task it is within a few percent of the full plan's
   task margin (``tests/grasps``).

A candidate rejected by a stage carries why (``rejected``) and where (move, step of the
reference plan); the screens' rejections are approximate too, and say so (``stage``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from msgspec import Struct

from dexlang.compiled.ir import GraspDef, Program, Transform
from dexlang.contacts import ContactSpec, contact_specs
from dexlang.errors import PhysicsError
from dexlang.forces import StepGeometry, solve_steps
from dexlang.grasps.job import GraspJob
from dexlang.grasps.space import Candidate
from dexlang.grasps.trace import MoveTrace
from dexlang.kinematics import (
    HemisphereTip,
    KinematicState,
    RollingIntegrator,
    initial_state,
    normal_frames,
    object_surface,
    tip_parameters,
)
from dexlang.kinematics.inverse_kinematics import direct_solutions
from dexlang.quantities import Physical
from dexlang.runtime.preflight import check_fingertips_apart, check_grasp_against_environment

__all__ = ["Screened", "screen", "rolling", "reaches", "UNBALANCED"]

#: Why a grasp whose contacts cannot balance the task's wrenches at all is rejected (the grip
#: matrix cannot produce them, report sec. 4.2: no internal force helps).
UNBALANCED = "the grip cannot balance the external wrench (no internal force can)"


class Screened(Struct):
    """What a stage found for one candidate: the least ``margin`` (N) over the steps it
    evaluated and where it binds (``binding``: ``{move, step, t, finger, constraint, vertex}``,
    ``step`` a step of the reference plan), or why it was ``rejected`` (``move``, ``step``);
    ``stage``: ``reach``, ``screen`` or ``rolling``."""

    stage: str
    margin: float | None = None
    binding: dict[str, Any] | None = None
    rejected: str | None = None
    move: int | None = None
    step: int | None = None


class _Rejected(Exception):
    def __init__(self, stage: str, reason: str, move: int, step: int) -> None:
        super().__init__(reason)
        self.result = Screened(stage, rejected=reason, move=move, step=step)


class _Sample(Struct, frozen=True):
    """One step to solve: the candidate's geometry there and the step's force area."""

    move: int
    step: int
    t: float
    geometry: StepGeometry
    specs: tuple[ContactSpec, ...]
    area: np.ndarray
    actual: np.ndarray


def _segments(job: GraspJob, program: Program) -> list[tuple[GraspDef, list[MoveTrace]]]:
    """The trace's moves grouped by the grasp the candidate's program holds them with."""
    assert job.trace is not None
    out: list[tuple[GraspDef, list[MoveTrace]]] = []
    for move in job.trace.moves:
        grasp = program.grasp_of(program.moves[move.index])
        if out and out[-1][0] is grasp:
            out[-1][1].append(move)
        else:
            out.append((grasp, [move]))
    return out


def _contact_points(job: GraspJob, grasp: GraspDef) -> tuple[np.ndarray, np.ndarray]:
    """Contact points and outward normals (n, 3) on the object, object frame, at the grasp's params."""
    packs = np.concatenate(
        [object_surface(job.program.object, c.surface).pack(np.array([c.params])) for c in grasp.contacts]
    )
    return packs[:, :, 0], packs[:, :, 3]


def _start(
    job: GraspJob, grasp: GraspDef, pose: Transform, first: bool, move: int, step: int
) -> KinematicState:
    """The grasp taken at ``pose`` as a plan takes it (stage ``reach``), or :class:`_Rejected`."""
    hand = job.hand
    points, normals = _contact_points(job, grasp)
    for c, p, n in zip(grasp.contacts, points, normals, strict=True):
        i = hand.finger_index(c.finger)
        chain = job.chains[i]
        if chain is None:
            continue  # the initial configuration decides, below
        target = pose.position + pose.rotation @ (p + hand.tip_radius[i] * n)
        ik = direct_solutions(chain, target, hand.limits[i])
        if not ik.solutions:
            how = (
                f"its fingertip centre would be {Physical(ik.distance, 'length')} beyond the finger's reach"
                if ik.distance > 0
                else "only beyond its joint limits"
            )
            raise _Rejected("reach", f"{c.finger} cannot reach its contact ({how})", move, step)
    try:
        state = initial_state(hand, job.program.object, pose, grasp)
        check_grasp_against_environment(hand, job.world, state, grasp, object_too=first)
        check_fingertips_apart(hand, state, grasp)
    except PhysicsError as err:
        finger = err.data.get("finger")
        raise _Rejected("reach", f"{finger}: {err.message}" if finger else err.message, move, step) from None
    return state


def _fixed_samples(
    job: GraspJob, grasp: GraspDef, state: KinematicState, moves: list[MoveTrace]
) -> list[_Sample]:
    """Stage ``screen`` for one grasp segment: the contacts fixed on the object at the key poses."""
    hand = job.hand
    specs = contact_specs(grasp)
    fingers = list(state.contact_fingers)
    limits = [hand.torque_limits[i] for i in fingers]
    if any(job.chains[i] is None for i in fingers):  # no closed form: the first step only
        m = moves[0]
        geometry = StepGeometry.from_kinematic_state(state, limits)
        return [_Sample(m.index, int(m.steps[0]), float(m.times[0]), geometry, specs, m.area[0], m.actual[0])]
    points, normals = _contact_points(job, grasp)
    frames = normal_frames(normals)
    tips = [HemisphereTip(float(hand.tip_radius[i])) for i in fingers]
    q = state.q.copy()
    out = []
    for m in moves:
        for k in m.keys:
            position, rotation = m.positions[k], m.rotations[k]
            for c, i, p, n in zip(grasp.contacts, fingers, points, normals, strict=True):
                target = position + rotation @ (p + hand.tip_radius[i] * n)
                solutions = direct_solutions(job.chains[i], target, hand.limits[i]).solutions  # type: ignore[arg-type]
                if not solutions:
                    raise _Rejected(
                        "screen", f"{c.finger} out of reach or at a joint limit (contacts held fixed)", m.index,
                        int(m.steps[k]),
                    )  # fmt: skip
                sl = hand.joint_slices[i]
                previous = q[sl].copy()
                q[sl] = min(solutions, key=lambda s: float(np.abs(s - previous).sum()))
            pin.computeJointJacobians(hand.model, hand.data, q)
            _, tip_rot = hand.tip_poses_from_data(fingers)
            facing = np.einsum("kji,kj->ki", tip_rot, -(normals @ rotation.T))
            for c, tip, e in zip(grasp.contacts, tips, tip_parameters(facing), strict=True):
                if tip.margin(e[None])[0] < 0.0:
                    raise _Rejected(
                        "screen", f"{c.finger}: the fingertip cannot face the contact (contacts held fixed)",
                        m.index, int(m.steps[k]),
                    )  # fmt: skip
            jacobians = hand.point_jacobians_from_data(fingers, position + points @ rotation.T)
            geometry = StepGeometry(points, frames, jacobians, rotation, limits)
            out.append(
                _Sample(m.index, int(m.steps[k]), float(m.times[k]), geometry, specs, m.area[k], m.actual[k])
            )
    return out


def _rolling_samples(
    job: GraspJob, grasp: GraspDef, state: KinematicState, moves: list[MoveTrace]
) -> list[_Sample]:
    """Stage ``rolling`` for one grasp segment: the kinematic core along the trace, coarsely."""
    hand = job.hand
    specs = contact_specs(grasp)
    integrator = RollingIntegrator(hand, job.program.object, grasp)
    out = []
    for m in moves:
        sample_times = m.times[m.rolling]
        times = np.unique(np.concatenate([[0.0], sample_times]))
        try:
            run = integrator.run(state, m.path, times, move=m.index)
        except PhysicsError as err:
            k = int(err.data.get("step") or 0)
            at = int(np.searchsorted(m.times, times[min(k, len(times) - 1)]))
            step = int(m.steps[min(at, len(m.steps) - 1)])
            finger = err.data.get("finger")
            reason = f"{finger}: {err.message}" if finger else err.message
            raise _Rejected("rolling", reason, m.index, step) from None
        index = np.searchsorted(times, sample_times)
        for r, j in zip(m.rolling, index, strict=True):
            s = run.states[int(j)]
            geometry = StepGeometry.from_kinematic_state(
                s, [hand.torque_limits[i] for i in s.contact_fingers]
            )
            out.append(
                _Sample(m.index, int(m.steps[r]), float(m.times[r]), geometry, specs, m.area[r], m.actual[r])
            )
        state = run.states[-1]
    return out


_SamplesOf = Callable[[GraspJob, GraspDef, KinematicState, list[MoveTrace]], list[_Sample]]


def _walk(job: GraspJob, candidate: Candidate, samples_of: _SamplesOf) -> list[_Sample] | Screened:
    """A candidate's samples through every grasp segment of the trace (or its rejection)."""
    program = job.space.resolve(candidate)
    out: list[_Sample] = []
    try:
        segments = _segments(job, program)
        if not segments:  # the reference has no step: the reach stage where the task starts only
            _start(job, program.grasp_of(program.moves[0]), program.object.pose, True, 0, 0)
        for n, (grasp, moves) in enumerate(segments):
            state = _start(job, grasp, moves[0].start, n == 0, moves[0].index, int(moves[0].steps[0]))
            out.extend(samples_of(job, grasp, state, moves))
    except _Rejected as rejected:
        return rejected.result
    return out


def _solve(job: GraspJob, stage: str, walks: list[list[_Sample] | Screened]) -> list[Screened]:
    """Every candidate's least margin: the samples of all candidates solved in one batch per
    contact layout (the force core batches steps that share one)."""
    groups: dict[tuple, list[tuple[int, _Sample]]] = {}
    for c, walk in enumerate(walks):
        if isinstance(walk, Screened):
            continue
        for sample in walk:
            key = (sample.specs, sample.geometry.jno)
            groups.setdefault(key, []).append((c, sample))
    best: dict[int, tuple[float, dict[str, Any]]] = {}
    unbalanced: dict[int, _Sample] = {}
    for (specs, _), items in groups.items():
        results = solve_steps(
            [s.geometry for _, s in items],
            specs,
            [s.area for _, s in items],
            np.stack([s.actual for _, s in items]),
            method=job.method,
            **job.options,
        )
        for (c, s), r in zip(items, results, strict=True):
            if r.equilibrium_residual > 0.0 and (c not in unbalanced or s.step < unbalanced[c].step):
                unbalanced[c] = s
            if c not in best or r.margin < best[c][0]:
                binding = {
                    "move": s.move,
                    "step": s.step,
                    "t": s.t,
                    "finger": specs[r.binding["finger"]].finger,
                    "constraint": r.binding["row_name"],
                    "vertex": r.binding["vertex"],
                }
                best[c] = (float(r.margin), binding)
    out = []
    for c, walk in enumerate(walks):
        if isinstance(walk, Screened):
            out.append(walk)
        elif c in unbalanced:
            s = unbalanced[c]
            out.append(Screened(stage, rejected=UNBALANCED, move=s.move, step=s.step))
        else:
            margin, binding = best.get(c, (None, None))  # type: ignore[assignment]
            out.append(Screened(stage, margin, binding))
    return out


def reaches(job: GraspJob, candidate: Candidate) -> bool:
    """Whether the candidate passes the reach stage where the task starts (no trace needed)."""
    program = job.space.resolve(candidate)
    try:
        _start(job, program.grasp_of(program.moves[0]), program.object.pose, True, 0, 0)
    except _Rejected:
        return False
    return True


def screen(job: GraspJob, candidates: Sequence[Candidate]) -> list[Screened]:
    """Stages ``reach`` and ``screen`` for every candidate (see the module's doc)."""
    return _solve(job, "screen", [_walk(job, c, _fixed_samples) for c in candidates])


def rolling(job: GraspJob, candidates: Sequence[Candidate]) -> list[Screened]:
    """Stages ``reach`` and ``rolling`` for every candidate (see the module's doc)."""
    return _solve(job, "rolling", [_walk(job, c, _rolling_samples) for c in candidates])

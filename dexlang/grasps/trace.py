"""The task as every candidate grasp meets it, read from one reference plan.

What a task does to the object does not depend on the grasp: a commanded motion is the same
screw motion, a compliant motion the same answer of the stiffness law to the same environment,
a guard on the object's force sensor fires at the same instant, and the external wrenches and
force areas (report sec. 5, 7) are the same at the same poses.  So one plan - of the program's
nominal grasp, or of the first candidate that gets furthest - gives, per move, the object's
poses at every step, the actual external wrench and the force-area vertices, and a path the
kinematic core can follow (:class:`MoveTrace`).  The screening stages evaluate every candidate
against this trace; the full plans that rank the best candidates run the whole task again.

Decisions (the trace is exact for the reference, an approximation for other candidates where
the task depends on the grasp, which the full plans then settle):

* a guard on a contact force or joint torque may fire elsewhere for another grasp: the trace
  keeps the reference's motion;
* the force area at a step is the move's box (its own box and its spectrum's, summed, as the
  plan records it at the move's start, object frame) plus the weight at that step's rotation and
  the spec's constant wrench: a spectrum box that turns with the object inside a move is taken
  at its start;
* commanded moves are followed on their exact screw path; compliant moves on a smooth path
  through the reference's poses (:class:`~dexlang.motion.SampledPath`, velocities by central
  differences);
* where a compliant path changes its velocity abruptly (a contact phase begins: the chamfer,
  one-point contact) a coarse integration step across the change would integrate the rolling
  wrongly (the spline's twist rings there); the rolling screen steps through every such
  *kink* at the plan's own resolution (:data:`KINK_NEIGHBOURS` steps either side) and
  coarsely elsewhere.
"""

from __future__ import annotations

import numpy as np
from msgspec import Struct
from scipy.spatial.transform import Rotation

from dexlang.compiled.ir import Move, MoveKind, Program, Trajectory, Transform
from dexlang.motion import ObjectPath, SampledPath, ScrewPath
from dexlang.plan import Plan
from dexlang.runtime.evaluation import area_corners
from dexlang.runtime.world import weight_wrenches_object

__all__ = ["MoveTrace", "TaskTrace", "task_trace", "KINK_JUMP", "KINK_NEIGHBOURS", "ROLLING_SAMPLES"]

#: A jump of the object's velocity between two steps by more than this fraction of the move's
#: largest speed (linear plus angular, each relative to its own largest) is a kink.
KINK_JUMP = 0.01
#: Steps either side of a kink that the rolling screen integrates at the plan's resolution.
KINK_NEIGHBOURS = 3
#: Evenly spaced samples per move for the rolling screen (besides kinks and the worst step).
ROLLING_SAMPLES = 4
#: Steps into the task at which the fixed-contact screen looks for limits in the first steps.
FIRST_STEPS = 5


class MoveTrace(Struct, frozen=True):
    """One move as the reference executed it.

    ``steps`` (S,): the plan step indices of the move's own steps; ``times`` (S,) on the move's
    clock (0 is the state the move starts in, ``start``); ``positions`` (S, 3), ``rotations``
    (S, 3, 3) of the object (hand frame); ``actual`` (S, 6) the external wrench and ``area``
    (S, K, 6) the force-area vertices, object frame, moment about its origin (N, N·m);
    ``path`` the object path from ``start`` on the move's clock; ``keys`` and ``rolling``:
    indices into ``steps`` where the fixed-contact and the rolling screens evaluate;
    ``worst``: the index of the reference's least margin.
    """

    index: int
    kind: MoveKind
    start: Transform
    steps: np.ndarray
    times: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    actual: np.ndarray
    area: np.ndarray
    path: ObjectPath
    keys: np.ndarray
    rolling: np.ndarray
    worst: int


class TaskTrace(Struct, frozen=True):
    """The moves of the reference plan, in order; ``complete`` when the plan ran to the end of
    the program (else the moves it reached); ``steps``: the plan's number of steps."""

    moves: tuple[MoveTrace, ...]
    complete: bool
    steps: int


class _SharedPath:
    """A path that every candidate follows at the same times: its vectorised ``sample``
    (which the rolling integrator uses when a path has one) evaluates the wrapped path once per
    set of times and then answers from the cache."""

    def __init__(self, path: ObjectPath) -> None:
        self.path = path
        self.duration = path.duration
        self._cache: dict[bytes, Trajectory] = {}

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.path(t)

    def sample(self, times: np.ndarray) -> Trajectory:
        times = np.asarray(times, dtype=float)
        key = times.tobytes()
        if key not in self._cache:
            samples = [self.path(float(t)) for t in times]
            self._cache[key] = Trajectory(
                times,
                np.array([s[0] for s in samples]),
                np.array([s[1] for s in samples]),
                np.array([s[2] for s in samples]),
            )
        return self._cache[key]


def _object_frame(wrench: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """Hand-frame wrenches (S, 6) in the object frames ``A_o,h`` (S, 3, 3)."""
    return np.concatenate(
        [
            np.einsum("sji,sj->si", rotations, wrench[:, :3]),
            np.einsum("sji,sj->si", rotations, wrench[:, 3:]),
        ],
        axis=1,
    )


def _twists(times: np.ndarray, positions: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """(N, 6) velocities of the origin and angular velocities (hand frame) by central differences."""
    v = np.gradient(positions, times, axis=0)
    dt = np.diff(times)
    w_seg = Rotation.from_matrix(rotations[1:] @ rotations[:-1].transpose(0, 2, 1)).as_rotvec() / dt[:, None]
    w = np.empty_like(positions)
    w[0], w[-1] = w_seg[0], w_seg[-1]
    w[1:-1] = 0.5 * (w_seg[1:] + w_seg[:-1])
    return np.hstack([v, w])


def _kinks(times: np.ndarray, positions: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """Sample indices (into the samples, the start at 0) where the velocity jumps (:data:`KINK_JUMP`)."""
    if len(times) < 3:
        return np.zeros(0, dtype=int)
    dt = np.diff(times)[:, None]
    v = np.diff(positions, axis=0) / dt
    w = Rotation.from_matrix(rotations[1:] @ rotations[:-1].transpose(0, 2, 1)).as_rotvec() / dt
    jump = np.zeros(len(v) - 1)
    for rate in (v, w):
        top = float(np.linalg.norm(rate, axis=1).max())
        if top > 0.0:
            jump += np.linalg.norm(np.diff(rate, axis=0), axis=1) / top
    return np.nonzero(jump > KINK_JUMP)[0] + 1


def _move_trace(
    program: Program, move: Move, plan: Plan, arrays: dict[str, np.ndarray], first: int, last: int, worst: int
) -> MoveTrace:
    """The trace of one move from the plan's steps ``first..last`` (its start: ``first - 1``)."""
    start_k = max(first - 1, 0)
    steps = np.arange(first, last + 1)
    t0 = float(arrays["t"][start_k]) if first > 0 else 0.0
    times = arrays["t"][steps] - t0
    rot, pos = arrays["rotation"][steps], arrays["position"][steps]
    start = Transform(arrays["position"][start_k].copy(), arrays["rotation"][start_k].copy())
    record = next(m for m in plan.moves if m.index == move.index)
    lo, hi = np.zeros(6), np.zeros(6)
    if record.force_area is not None:
        lo, hi = np.asarray(record.force_area["lo"]), np.asarray(record.force_area["hi"])
    base = np.broadcast_to(move.force.constant, (len(steps), 6)).copy()
    if move.force.weight:
        base += weight_wrenches_object(program.object, rot)
    area = base[:, None, :] + area_corners(lo, hi)  # (2^k, 6), the same at every step
    # the samples the path runs through: the start, then the move's steps
    all_t = np.concatenate([[0.0], times]) if first > 0 else times
    all_p = np.concatenate([start.position[None], pos]) if first > 0 else pos
    all_r = np.concatenate([start.rotation[None], rot]) if first > 0 else rot
    offset = 1 if first > 0 else 0
    kinks = np.zeros(0, dtype=int)
    if move.kind == MoveKind.COMPLIANT and len(all_t) >= 2:
        path: ObjectPath = _SharedPath(
            SampledPath(Trajectory(all_t, all_p, all_r, _twists(all_t, all_p, all_r)))
        )
        kinks = _kinks(all_t, all_p, all_r) - offset
    else:
        path = ScrewPath(move.motion, start)
    s = len(steps)
    local_worst = int(np.clip(worst - first, 0, s - 1))
    rolling = set(np.linspace(0, s - 1, min(ROLLING_SAMPLES, s)).round().astype(int).tolist())
    rolling.add(local_worst)
    for k in kinks:
        rolling.update(range(max(int(k) - KINK_NEIGHBOURS, 0), min(int(k) + KINK_NEIGHBOURS + 1, s)))
    keys = {0, local_worst, s - 1}
    if first == 0:
        keys.add(min(FIRST_STEPS, s - 1))
    return MoveTrace(
        move.index,
        move.kind,
        start,
        steps,
        times,
        pos,
        rot,
        arrays["actual"][steps],
        area,
        path,
        np.array(sorted(keys)),
        np.array(sorted(rolling)),
        local_worst,
    )


def task_trace(program: Program, plan: Plan) -> TaskTrace:
    """The trace of ``plan``, a plan of ``program`` (resolved: one grasp per move): every move
    that recorded at least one step of its own."""
    blocks = plan.blocks
    if not blocks:
        return TaskTrace((), False, 0)
    rotation = np.concatenate([b.object_rotation for b in blocks])
    arrays = {
        "t": np.concatenate([b.t for b in blocks]),
        "position": np.concatenate([b.object_position for b in blocks]),
        "rotation": rotation,
        "actual": _object_frame(np.concatenate([b.external_wrench for b in blocks]), rotation),
    }
    moves = []
    for record in plan.moves:
        if record.last_step < record.first_step:
            break
        worst = record.worst_step if record.worst_step is not None else record.first_step
        moves.append(
            _move_trace(
                program, program.moves[record.index], plan, arrays, record.first_step, record.last_step, worst
            )
        )
    complete = plan.complete and plan.error is None and len(moves) == len(program.moves)
    return TaskTrace(tuple(moves), complete, plan.step_count)

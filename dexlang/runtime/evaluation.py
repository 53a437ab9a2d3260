"""Evaluating a chunk of kinematic states: external wrenches, force areas, forces (report sec. 4-6).

For the states of a chunk (vectorised over them): the weight (report sec. 2: external forces
acting on the object) and the environment's reaction (from the move's runner: the world, or the
insertion simulator), the step's force area - the move's force spec (weight, box and spectrum
summed as boxes, the report's sec. 5 "task polyeder") - and the force core's solution, robust
over the area and the step's actual wrench (always held too, :mod:`dexlang.forces.batch`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from msgspec import Struct
from msgspec.structs import replace

from dexlang.boxes import box_corners, wide_axes
from dexlang.compiled.ir import ForceSpec, ObjectDef
from dexlang.contacts import ContactSpec
from dexlang.forces.geometry import StepGeometries
from dexlang.forces.solve import StepForces, solve_forces
from dexlang.kinematics import KinematicState, StateStack
from dexlang.runtime.world import weight_wrenches_object
from dexlang.sensors import SensorReadings

if TYPE_CHECKING:
    from dexlang.runtime.moves.base import MoveRunner

__all__ = ["Chunk", "Evaluator", "DEGENERATE_BOX", "area_box", "area_corners"]

#: Box axes narrower than this (N or N·m) after summing and rotating are flat: round-off of the
#: rotation is no tolerance.
DEGENERATE_BOX = 1e-12


class Chunk(Struct):
    """The evaluated states of a chunk (``S`` rows; ``times`` on the move's clock), as arrays:
    the states stacked (``stack``), the force core's input (``geometry``) and results
    (``forces``), one row per state."""

    states: list[KinematicState]
    times: np.ndarray
    stack: StateStack
    environment: np.ndarray  # (S, 6) environment on the object, object frame (the F/T sensor)
    external: np.ndarray  # (S, 6) weight + environment, object frame
    penetration: np.ndarray  # (S,)
    geometry: StepGeometries
    area: np.ndarray  # (S, K, 6) the force area's vertices, object frame
    forces: StepForces

    def __len__(self) -> int:
        return len(self.states)

    @property
    def positions(self) -> np.ndarray:
        """(S, 3) the object's positions."""
        return self.stack.object_position

    @property
    def rotations(self) -> np.ndarray:
        """(S, 3, 3) the object's rotations ``A_o,h``."""
        return self.stack.object_rotation

    def readings(self, finger_names: tuple[str, ...]) -> SensorReadings:
        """What the simulated sensors read at the chunk's rows (:mod:`dexlang.sensors`)."""
        return SensorReadings(
            object_wrench=self.environment,
            contact_forces=self.forces.forces_hand,
            contact_normals=self.stack.normals,
            joint_torques=self.forces.joint_torques,
            object_position=self.positions,
            finger_names=finger_names,
        )

    def replace_row(self, k: int, other: Chunk, j: int = 0) -> None:
        """Row ``k`` becomes row ``j`` of ``other`` (a refined state inside the step); the
        arrays are copied first (the stack's are views of the run's derivation)."""
        self.states[k] = other.states[j]
        self.times[k] = other.times[j]
        for name in ("environment", "external", "penetration", "area"):
            getattr(self, name)[k] = getattr(other, name)[j]
        self.stack = _with_row(self.stack, k, other.stack, j)
        self.geometry = _with_row(self.geometry, k, other.geometry, j)
        self.forces = _with_row(self.forces, k, other.forces, j)


def _with_row(target: Any, k: int, source: Any, j: int) -> Any:
    """A copy of ``target`` (a struct of arrays with the rows first: a :class:`StateStack`,
    :class:`StepGeometries` or :class:`StepForces`) whose row ``k`` is row ``j`` of ``source``."""
    values: dict[str, Any] = {}
    for name in target.__struct_fields__:
        a, b = getattr(target, name), getattr(source, name)
        if isinstance(a, np.ndarray) and a.ndim:
            width = tuple(max(x, y) for x, y in zip(a.shape[1:], b.shape[1:], strict=True))  # lambda
            out = np.zeros((a.shape[0], *width), dtype=a.dtype)
            head: tuple[Any, ...] = (slice(None), *[slice(0, w) for w in a.shape[1:]])
            row: tuple[Any, ...] = (k, *[slice(0, w) for w in b.shape[1:]])
            out[head] = a
            out[k] = 0
            out[row] = b[j]
            values[name] = out
        elif isinstance(a, (list, tuple)) and a and isinstance(a[0], np.ndarray):
            rows = [x.copy() for x in a]
            for x, y in zip(rows, b, strict=True):
                x[k] = y[j]
            values[name] = type(a)(rows)
        elif isinstance(a, dict):  # violations: step -> ...
            values[name] = {**{r: v for r, v in a.items() if r != k}, **({k: b[j]} if j in b else {})}
        elif isinstance(a, list):  # details
            values[name] = [*a[:k], b[j], *a[k + 1 :]]
        else:
            values[name] = a
    return replace(target, **values)


def area_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The distinct corners (S, 2^k, 6) of the force-area boxes ``[lo, hi]`` (S, 6) of a chunk's
    steps (or (2^k, 6) of one box (6,)), over the ``k`` axes wider than :data:`DEGENERATE_BOX` at
    some step (N, N·m)."""
    return box_corners(lo, hi, wide_axes(lo, hi, DEGENERATE_BOX))


def area_box(
    spec: ForceSpec, runner: MoveRunner, rotations: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """The box ``(lo, hi)`` (S, 6) of a move's force area in the object frames ``rotations``:
    the spec's box and the move's spectrum box summed; None when the move has neither."""
    spectrum = runner.spectrum_box(rotations) if spec.spectrum is not None else None
    if spec.area is None and spectrum is None:
        return None
    lo, hi = np.zeros((len(rotations), 6)), np.zeros((len(rotations), 6))
    if spec.area is not None:
        lo, hi = lo + spec.area.lo, hi + spec.area.hi
    if spectrum is not None:
        lo, hi = lo + spectrum[0], hi + spectrum[1]
    return lo, hi


class Evaluator:
    """Evaluates chunks for one move with one grasp."""

    def __init__(
        self,
        obj: ObjectDef,
        specs: Sequence[ContactSpec],
        torque_limits: Sequence[np.ndarray],
        method: str,
        options: dict[str, Any] | None = None,
    ) -> None:
        self.object = obj
        self.specs = tuple(specs)
        self.torque_limits = [np.asarray(t, dtype=float).reshape(-1, 2) for t in torque_limits]
        self.method = method
        self.options = dict(options or {})

    def area(
        self, spec: ForceSpec, runner: MoveRunner, rotations: np.ndarray, weight: np.ndarray
    ) -> np.ndarray:
        """The force-area vertices (S, K, 6), object frame: the spec's constant wrench and (when
        ``weight``) the weight at each step, plus the corners of the spec's box and the move's
        spectrum box summed."""
        base = np.broadcast_to(spec.constant, (len(rotations), 6)) + (weight if spec.weight else 0.0)
        box = area_box(spec, runner, rotations)
        lo, hi = box if box is not None else (np.zeros((len(rotations), 6)),) * 2
        return base[:, None, :] + area_corners(lo, hi)

    def evaluate(
        self,
        runner: MoveRunner,
        states: list[KinematicState],
        times: np.ndarray,
        trial: tuple[Chunk, int] | None = None,
    ) -> Chunk:
        """The chunk of ``states`` at move times ``times``; ``trial = (chunk, k)`` evaluates a
        state refined inside step ``k`` of ``chunk`` (friction as after row ``k - 1``)."""
        stack = StateStack.of(states)
        positions, rotations = stack.object_position, stack.object_rotation
        weight = weight_wrenches_object(self.object, rotations)
        if trial is None:
            env, depth = runner.environment(positions, rotations, times)
        else:
            chunk, k = trial
            env = runner.environment_at(chunk, k, positions[0], rotations[0])[None]
            depth = np.zeros(1)
        external = weight + env
        area = self.area(runner.move.force, runner, rotations, weight)
        geometry = self.geometry(stack, states[0].contact_fingers)
        forces = solve_forces(geometry, self.specs, area, external, method=self.method, **self.options)
        return Chunk(
            states, np.array(times, dtype=float), stack, env, external, depth, geometry, area, forces
        )

    def geometry(self, stack: StateStack, contact_fingers: Sequence[int]) -> StepGeometries:
        """The force core's input for the stacked states (contact points and frames in the
        object frame, the contact Jacobians, each contact finger's torque limits)."""
        s_count = len(stack)
        return StepGeometries(
            stack.contact_points_object,
            stack.contact_rotations,
            list(stack.jacobians),
            stack.object_rotation,
            [
                np.broadcast_to(self.torque_limits[i], (s_count, *self.torque_limits[i].shape))
                for i in contact_fingers
            ],
        )

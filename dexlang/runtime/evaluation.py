"""Evaluating a chunk of kinematic states: external wrenches, force areas, forces (report sec. 4-6).

For the states of a chunk (vectorised over them): the weight (report sec. 2: external forces
acting on the object) and the environment's reaction (from the move's runner: the world, or the
insertion simulator), the step's force area - the move's force spec (weight, box and spectrum
summed as boxes, the report's sec. 5 "task polyeder") - and the force core's solution, robust
over the area and the step's actual wrench (always held too, :mod:`dexlang.forces.batch`).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from dexlang.compiled.ir import ForceSpec, ObjectDef
from dexlang.contacts import ContactSpec
from dexlang.forces import ForceResult, StepGeometry, solve_steps
from dexlang.kinematics import KinematicState
from dexlang.runtime.world import weight_wrenches_object
from dexlang.sensors import SensorReadings

if TYPE_CHECKING:
    from dexlang.runtime.moves.base import MoveRunner

__all__ = ["Chunk", "Evaluator", "DEGENERATE_BOX"]

#: Box axes narrower than this (N or N·m) after summing and rotating are flat: round-off of the
#: rotation is no tolerance.
DEGENERATE_BOX = 1e-12


@dataclass
class Chunk:
    """The evaluated states of a chunk (``S`` rows; ``times`` on the move's clock)."""

    states: list[KinematicState]
    times: np.ndarray
    positions: np.ndarray  # (S, 3)
    rotations: np.ndarray  # (S, 3, 3)
    environment: np.ndarray  # (S, 6) environment on the object, object frame (the F/T sensor)
    external: np.ndarray  # (S, 6) weight + environment, object frame
    penetration: np.ndarray  # (S,)
    geometry: list[StepGeometry]
    area: np.ndarray  # (S, K, 6) the force area's vertices, object frame
    forces: list[ForceResult]

    def __len__(self) -> int:
        return len(self.states)

    def readings(self, finger_names: tuple[str, ...]) -> SensorReadings:
        """What the simulated sensors read at the chunk's rows (:mod:`dexlang.sensors`)."""
        n = len(finger_names)
        return SensorReadings(
            object_wrench=self.environment,
            contact_forces=np.stack([f.forces_hand for f in self.forces]).reshape(len(self), n, 3),
            contact_normals=np.stack([s.normals for s in self.states]).reshape(len(self), n, 3),
            joint_torques=[np.stack([f.joint_torques[i] for f in self.forces]) for i in range(n)],
            object_position=self.positions,
            finger_names=finger_names,
        )

    def replace_row(self, k: int, other: Chunk, j: int = 0) -> None:
        """Row ``k`` becomes row ``j`` of ``other`` (a refined state inside the step)."""
        self.states[k] = other.states[j]
        self.times[k] = other.times[j]
        for name in ("positions", "rotations", "environment", "external", "penetration", "area"):
            getattr(self, name)[k] = getattr(other, name)[j]
        self.geometry[k] = other.geometry[j]
        self.forces[k] = other.forces[j]


def box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The distinct corners (S, 2^k, 6) of boxes ``[lo, hi]`` (S, 6), over the ``k`` axes that are
    not flat at any step, in lexicographic order of the axes (``x_lo`` before ``x_hi``)."""
    axes = np.flatnonzero((hi - lo > DEGENERATE_BOX).any(axis=0))
    pick = np.array(list(itertools.product((0, 1), repeat=len(axes))), dtype=float)
    corners = np.repeat(lo[:, None, :], len(pick), axis=1)
    corners[:, :, axes] = lo[:, None, axes] + pick[None] * (hi - lo)[:, None, axes]
    return corners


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
        self.torque_limits = list(torque_limits)
        self.method = method
        self.options = dict(options or {})

    def area(
        self, spec: ForceSpec, runner: MoveRunner, rotations: np.ndarray, weight: np.ndarray
    ) -> np.ndarray:
        """The force-area vertices (S, K, 6), object frame: the spec's constant wrench and (when
        ``weight``) the weight at each step, plus the corners of the spec's box and the move's
        spectrum box summed."""
        s_count = len(rotations)
        base = np.broadcast_to(spec.constant, (s_count, 6)) + (weight if spec.weight else 0.0)
        lo, hi = np.zeros((s_count, 6)), np.zeros((s_count, 6))
        if spec.area is not None:
            lo, hi = lo + spec.area.lo, hi + spec.area.hi
        spectrum = runner.spectrum_box(rotations) if spec.spectrum is not None else None
        if spectrum is not None:
            lo, hi = lo + spectrum[0], hi + spectrum[1]
        return base[:, None, :] + box_corners(lo, hi)

    def evaluate(
        self,
        runner: MoveRunner,
        states: list[KinematicState],
        times: np.ndarray,
        trial: tuple[Chunk, int] | None = None,
    ) -> Chunk:
        """The chunk of ``states`` at move times ``times``; ``trial = (chunk, k)`` evaluates a
        state refined inside step ``k`` of ``chunk`` (friction as after row ``k - 1``)."""
        positions = np.stack([s.object_position for s in states])
        rotations = np.stack([s.object_rotation for s in states])
        weight = weight_wrenches_object(self.object, rotations)
        if trial is None:
            env, depth = runner.environment(positions, rotations, times)
        else:
            chunk, k = trial
            env = runner.environment_at(chunk, k, positions[0], rotations[0])[None]
            depth = np.zeros(1)
        external = weight + env
        area = self.area(runner.move.force, runner, rotations, weight)
        geometry = [
            StepGeometry.from_kinematic_state(s, [self.torque_limits[i] for i in s.contact_fingers])
            for s in states
        ]
        forces = solve_steps(geometry, self.specs, area, external, method=self.method, **self.options)
        return Chunk(
            states,
            np.array(times, dtype=float),
            positions,
            rotations,
            env,
            external,
            depth,
            geometry,
            area,
            forces,
        )

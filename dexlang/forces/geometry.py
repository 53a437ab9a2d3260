"""Per-step input geometry of the force core (everything comes from the kinematic core)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from msgspec import Struct, field

__all__ = ["StepGeometry", "StepGeometries", "as_stacked"]


class StepGeometry(Struct):
    """One motion step.

    ``contact_positions`` (n, 3): contact points ``o r_oi,o`` in the OBJECT frame, m.
    ``contact_rotations`` (n, 3, 3): ``A_oi,o``, columns = contact-frame x, y, z axes in the
    object frame; z is the object's OUTWARD normal.
    ``jacobians``: per finger (6, jno_i), rows 0-2 linear, 3-5 angular Jacobian of the finger
    body point at the contact, HAND frame (Pinocchio LOCAL_WORLD_ALIGNED).
    ``object_rotation`` (3, 3): ``A_o,h`` (object-frame components to hand-frame components).
    ``torque_limits``: per finger (jno_i, 2) ``[tau_min, tau_max]`` N m (``+-inf`` allowed).
    """

    contact_positions: np.ndarray
    contact_rotations: np.ndarray
    jacobians: list[np.ndarray]
    object_rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    torque_limits: list[np.ndarray] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.contact_positions = np.asarray(self.contact_positions, dtype=float).reshape(-1, 3)
        n = self.contact_positions.shape[0]
        self.contact_rotations = np.asarray(self.contact_rotations, dtype=float).reshape(n, 3, 3)
        self.object_rotation = np.asarray(self.object_rotation, dtype=float).reshape(3, 3)
        self.jacobians = [np.asarray(j, dtype=float).reshape(6, -1) for j in self.jacobians]
        if len(self.jacobians) != n:
            raise ValueError(f"{len(self.jacobians)} Jacobians for {n} contacts")
        if not self.torque_limits:
            self.torque_limits = [np.tile([-np.inf, np.inf], (j.shape[1], 1)) for j in self.jacobians]
        self.torque_limits = [np.asarray(t, dtype=float).reshape(-1, 2) for t in self.torque_limits]
        for i, (j, t) in enumerate(zip(self.jacobians, self.torque_limits)):
            if t.shape[0] != j.shape[1]:
                raise ValueError(f"finger {i}: {t.shape[0]} torque limits for {j.shape[1]} joints")

    @classmethod
    def from_kinematic_state(
        cls, state: Any, torque_limits: Sequence[np.ndarray] | None = None
    ) -> StepGeometry:
        """From a :class:`dexlang.kinematics.state.KinematicState` (duck-typed): its
        ``contact_points_object``, ``contact_rotations``, ``jacobians`` and ``object_rotation``."""
        return cls(
            np.asarray(state.contact_points_object),
            np.asarray(state.contact_rotations),
            [np.asarray(j) for j in state.jacobians],
            np.asarray(state.object_rotation),
            list(torque_limits) if torque_limits is not None else [],
        )

    @property
    def fno(self) -> int:
        return self.contact_positions.shape[0]

    @property
    def jno(self) -> tuple[int, ...]:
        return tuple(j.shape[1] for j in self.jacobians)


class StepGeometries(Struct):
    """Steps with one finger layout, stacked (leading axis ``S``): what the force core computes
    on.  The fields of :class:`StepGeometry`, each with the steps first: ``positions`` (S, n, 3),
    ``rotations`` (S, n, 3, 3), ``jacobians`` per contact (S, 6, jno_i), ``object_rotation``
    (S, 3, 3), ``torque_limits`` per contact (S, jno_i, 2) (broadcast views are fine)."""

    positions: np.ndarray
    rotations: np.ndarray
    jacobians: list[np.ndarray]
    object_rotation: np.ndarray
    torque_limits: list[np.ndarray]

    @classmethod
    def of(cls, geoms: Sequence[StepGeometry]) -> StepGeometries:
        """Stack steps with the same finger layout (``ValueError`` when they differ)."""
        jno = geoms[0].jno
        for k, g in enumerate(geoms):
            if g.jno != jno:
                raise ValueError(f"step {k}: joints per finger {g.jno} differ from step 0 {jno}")
        return cls(
            np.stack([g.contact_positions for g in geoms]),
            np.stack([g.contact_rotations for g in geoms]),
            [np.stack([g.jacobians[i] for g in geoms]) for i in range(len(jno))],
            np.stack([g.object_rotation for g in geoms]),
            [np.stack([g.torque_limits[i] for g in geoms]) for i in range(len(jno))],
        )

    @property
    def steps(self) -> int:
        return self.positions.shape[0]

    @property
    def fno(self) -> int:
        return self.positions.shape[1]

    @property
    def jno(self) -> tuple[int, ...]:
        return tuple(j.shape[2] for j in self.jacobians)

    @classmethod
    def join(cls, parts: Sequence[StepGeometries]) -> StepGeometries:
        """The steps of ``parts`` one after the other."""
        return cls(
            np.concatenate([p.positions for p in parts]),
            np.concatenate([p.rotations for p in parts]),
            [np.concatenate(js) for js in zip(*(p.jacobians for p in parts), strict=True)],
            np.concatenate([p.object_rotation for p in parts]),
            [np.concatenate(ts) for ts in zip(*(p.torque_limits for p in parts), strict=True)],
        )

    def subset(self, idx: np.ndarray) -> StepGeometries:
        """The steps ``idx``."""
        return StepGeometries(
            self.positions[idx],
            self.rotations[idx],
            [j[idx] for j in self.jacobians],
            self.object_rotation[idx],
            [t[idx] for t in self.torque_limits],
        )


def as_stacked(geoms: Sequence[StepGeometry] | StepGeometries) -> StepGeometries:
    """``geoms`` stacked (as they are when they already are)."""
    return geoms if isinstance(geoms, StepGeometries) else StepGeometries.of(geoms)

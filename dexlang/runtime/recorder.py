"""Recording planned steps into a plan's blocks (:class:`dexlang.plan.StepBlock`).

The executor hands over the steps it keeps chunk by chunk (the kinematic states, the force
results and the move's extras); the recorder stacks each chunk into arrays at once and joins a
block's chunks when its grasp ends, so that a long plan is a few large arrays, never one object
per step.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from dexlang.contacts import ContactSpec
from dexlang.forces import ForceResult
from dexlang.kinematics import KinematicState
from dexlang.plan import ContactInfo, StepBlock, Violation

__all__ = ["BlockRecorder", "ChunkRows"]


@dataclass
class ChunkRows:
    """The rows of one chunk to record: states and force results (one each per row), plan
    times, and the move's extras (``phase`` per row, ``insertion`` (S, 6) with ``has_insertion``)."""

    states: Sequence[KinematicState]
    forces: Sequence[ForceResult]
    t: np.ndarray
    phase: list[str | None]
    insertion: np.ndarray
    has_insertion: np.ndarray


_FIELDS = (
    "t", "move", "object_position", "object_rotation", "joints", "fingertip_position", "fingertip_rotation",
    "point", "normal", "tip_center", "eta", "xi", "gamma", "gap", "frame", "force", "force_manipulation",
    "torque_normal", "external_wrench", "lam", "lam_size", "margin", "feasible", "binding_contact",
    "binding_row", "binding_vertex", "binding_name", "joint_torques", "phase", "insertion", "has_insertion",
)  # fmt: skip


@dataclass
class BlockRecorder:
    """The block of steps of one grasp being recorded."""

    specs: tuple[ContactSpec, ...]
    contact_fingers: tuple[int, ...]
    joint_slices: tuple[slice, ...]
    first_step: int
    lambda_basis: str = "orthonormal"
    parts: dict[str, list[np.ndarray]] = field(default_factory=lambda: {name: [] for name in _FIELDS})
    violations: dict[int, tuple[Violation, ...]] = field(default_factory=dict)
    count: int = 0

    def add(self, move: int, rows: ChunkRows) -> None:
        """Stack one chunk's rows into the block."""
        states, forces = rows.states, rows.forces
        s_count = len(states)
        if s_count == 0:
            return
        names = tuple(spec.finger for spec in self.specs)
        rot = np.stack([s.object_rotation for s in states])
        torques = np.zeros((s_count, sum(sl.stop - sl.start for sl in self.joint_slices)))
        for i, finger in enumerate(self.contact_fingers):
            torques[:, self.joint_slices[finger]] = np.stack([f.joint_torques[i] for f in forces])
        lam_size = np.array([f.lambda_.size for f in forces], dtype=int)
        lam = np.zeros((s_count, int(lam_size.max(initial=0))))
        for k, f in enumerate(forces):
            lam[k, : f.lambda_.size] = f.lambda_
        values: dict[str, np.ndarray] = {
            "t": np.asarray(rows.t, dtype=float),
            "move": np.full(s_count, move, dtype=int),
            "object_position": np.stack([s.object_position for s in states]),
            "object_rotation": rot,
            "joints": np.stack([s.q for s in states]),
            "fingertip_position": np.stack([s.fingertip_positions for s in states]),
            "fingertip_rotation": np.stack([s.fingertip_rotations for s in states]),
            "point": np.stack([s.contact_points for s in states]),
            "normal": np.stack([s.normals for s in states]),
            "tip_center": np.stack([s.tip_centers for s in states]),
            "eta": np.stack([s.eta for s in states]),
            "xi": np.stack([s.xi for s in states]),
            "gamma": np.stack([s.gamma for s in states]),
            "gap": np.stack([s.gap for s in states]),
            "frame": np.einsum("sab,snbc->snac", rot, np.stack([s.contact_rotations for s in states])),
            "force": np.stack([f.forces_hand for f in forces]),
            "force_manipulation": np.stack([f.manipulation_hand for f in forces]),
            "torque_normal": np.stack([f.torque_normal for f in forces]),
            "external_wrench": np.stack([f.external_wrench_hand for f in forces]),
            "lam": lam,
            "lam_size": lam_size,
            "margin": np.array([f.margin for f in forces]),
            "feasible": np.array([f.feasible for f in forces], dtype=bool),
            "binding_contact": np.array([f.binding["finger"] for f in forces], dtype=int),
            "binding_row": np.array([f.binding["row"] for f in forces], dtype=int),
            "binding_vertex": np.array([f.binding["vertex"] for f in forces], dtype=int),
            "binding_name": np.array([f.binding["row_name"] for f in forces], dtype=object),
            "joint_torques": torques,
            "phase": np.array(rows.phase, dtype=object),
            "insertion": np.asarray(rows.insertion, dtype=float).reshape(s_count, 6),
            "has_insertion": np.asarray(rows.has_insertion, dtype=bool),
        }
        for name, value in values.items():
            self.parts[name].append(value)
        for k, f in enumerate(forces):
            if f.violations:
                self.violations[self.count + k] = tuple(
                    Violation(names[v.contact], v.constraint, v.excess, v.unit, v.vertex)
                    for v in f.violations
                )
        self.lambda_basis = forces[-1].lambda_basis
        self.count += s_count

    def copy(self) -> BlockRecorder:
        """A recorder with the steps recorded so far, recording on independently of this one."""
        parts = {name: list(chunks) for name, chunks in self.parts.items()}
        return replace(self, parts=parts, violations=dict(self.violations))

    def block(self) -> StepBlock:
        """The recorded steps as one :class:`StepBlock`."""
        joined: dict[str, np.ndarray] = {}
        for name, parts in self.parts.items():
            if name == "lam":
                width = max((p.shape[1] for p in parts), default=0)
                joined[name] = np.concatenate([np.pad(p, ((0, 0), (0, width - p.shape[1]))) for p in parts])
            else:
                joined[name] = np.concatenate(parts)
        contacts = tuple(
            ContactInfo(s.finger, s.model, *s.kind.plan_friction(s), s.f_max) for s in self.specs
        )
        return StepBlock(
            contacts, self.contact_fingers, self.lambda_basis, violations=self.violations, **joined
        )

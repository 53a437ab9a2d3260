"""Recording planned steps into a plan's blocks (:class:`dexlang.plan.StepBlock`).

The executor hands over the steps it keeps chunk by chunk (the kinematic states, the force
results and the move's extras); the recorder stacks each chunk into arrays at once and joins a
block's chunks when its grasp ends, so that a long plan is a few large arrays, never one object
per step.
"""

from __future__ import annotations

import numpy as np
from msgspec import Struct, field
from msgspec.structs import replace

from dexlang.contacts import ContactSpec
from dexlang.forces.grip import contact_to_hand
from dexlang.forces.solve import StepForces
from dexlang.kinematics import StateStack
from dexlang.plan import ContactInfo, StepBlock, Violation

__all__ = ["BlockRecorder", "ChunkRows"]


class ChunkRows(Struct):
    """The rows ``rows`` of one chunk to record: its stacked states and force results, the
    rows' plan times, and the move's extras (``phase`` per row, ``insertion`` (S, 6) with
    ``has_insertion``)."""

    stack: StateStack
    forces: StepForces
    rows: slice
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


class BlockRecorder(Struct):
    """The block of steps of one grasp being recorded."""

    specs: tuple[ContactSpec, ...]
    contact_fingers: tuple[int, ...]
    joint_slices: tuple[slice, ...]
    first_step: int
    lambda_basis: str = "orthonormal"
    parts: dict[str, list[np.ndarray]] = field(default_factory=lambda: {name: [] for name in _FIELDS})
    violations: dict[int, tuple[Violation, ...]] = field(default_factory=dict)
    count: int = 0

    def add(self, move: int, chunk: ChunkRows) -> None:
        """Append one chunk's rows to the block (slices of its arrays)."""
        rows, st, fo = chunk.rows, chunk.stack, chunk.forces
        s_count = len(st.t[rows])
        if s_count == 0:
            return
        names = tuple(spec.finger for spec in self.specs)
        rot = st.object_rotation[rows]
        torques = np.zeros((s_count, sum(sl.stop - sl.start for sl in self.joint_slices)))
        for i, finger in enumerate(self.contact_fingers):
            torques[:, self.joint_slices[finger]] = fo.joint_torques[i][rows]
        values: dict[str, np.ndarray] = {
            "t": np.asarray(chunk.t, dtype=float),
            "move": np.full(s_count, move, dtype=int),
            "object_position": st.object_position[rows],
            "object_rotation": rot,
            "joints": st.q[rows],
            "fingertip_position": st.fingertip_positions[rows],
            "fingertip_rotation": st.fingertip_rotations[rows],
            "point": st.contact_points[rows],
            "normal": st.normals[rows],
            "tip_center": st.tip_centers[rows],
            "eta": st.eta[rows],
            "xi": st.xi[rows],
            "gamma": st.gamma[rows],
            "gap": st.gap[rows],
            "frame": contact_to_hand(st.contact_rotations[rows], rot),
            "force": fo.forces_hand[rows],
            "force_manipulation": fo.manipulation_hand[rows],
            "torque_normal": fo.torque_normal[rows],
            "external_wrench": fo.external_wrench_hand[rows],
            "lam": fo.lam[rows],
            "lam_size": fo.lam_size[rows],
            "margin": fo.margin[rows],
            "feasible": fo.feasible[rows],
            "binding_contact": fo.binding_finger[rows],
            "binding_row": fo.binding_row[rows],
            "binding_vertex": fo.binding_vertex[rows],
            "binding_name": fo.binding_name[rows],
            "joint_torques": torques,
            "phase": np.array(chunk.phase, dtype=object),
            "insertion": np.asarray(chunk.insertion, dtype=float).reshape(s_count, 6),
            "has_insertion": np.asarray(chunk.has_insertion, dtype=bool),
        }
        for name, value in values.items():
            # slices are copied: a view would keep the chunk's whole arrays (and the states'
            # derivation they are views of) alive until the block is closed
            self.parts[name].append(value if value.base is None else value.copy())
        start = rows.start or 0
        for k, found in fo.violations.items():
            if start <= k < start + s_count and found:
                self.violations[self.count + k - start] = tuple(
                    Violation(names[v.contact], v.constraint, v.excess, v.unit, v.vertex) for v in found
                )
        self.lambda_basis = str(fo.basis[start + s_count - 1])
        self.count += s_count

    def copy(self) -> BlockRecorder:
        """A recorder with the steps recorded so far, recording on independently of this one."""
        parts = {name: list(chunks) for name, chunks in self.parts.items()}
        return replace(self, parts=parts, violations=dict(self.violations))

    def block(self) -> StepBlock:
        """The recorded steps as one :class:`StepBlock`.  Each field's chunks are joined and
        the recorder keeps the joined array as its one chunk (shared with the block, so that
        the steps are never held twice), so that it can record on after the block is shown
        (a plan that goes on: :meth:`dexlang.runtime.Executor.extend`)."""
        joined: dict[str, np.ndarray] = {}
        for name in _FIELDS:
            parts = self.parts[name]
            if name == "lam":
                width = max((p.shape[1] for p in parts), default=0)
                parts = [np.pad(p, ((0, 0), (0, width - p.shape[1]))) for p in parts]
            joined[name] = np.concatenate(parts)
            self.parts[name] = [joined[name]]
            del parts
        contacts = tuple(
            ContactInfo(s.finger, s.model, *s.kind.plan_friction(s), s.f_max) for s in self.specs
        )
        return StepBlock(
            contacts, self.contact_fingers, self.lambda_basis, violations=self.violations, **joined
        )

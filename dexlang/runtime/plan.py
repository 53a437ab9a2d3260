"""The plan: what executing a program produced, and its JSON form ``dexlang.plan/1``.

The format is documented in ``docs/plan-format.md``; this module is its only writer.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dexlang.compiled.ir import HoleBlock, Move, Program, TablePlane, to_jsonable
from dexlang.errors import PhysicsError

__all__ = ["PLAN_FORMAT", "Event", "StepRecord", "MoveRecord", "Plan", "named_binding"]

PLAN_FORMAT = "dexlang.plan/1"


@dataclass
class Event:
    """Something that happened during a move (``kind`` as in docs/plan-format.md)."""

    kind: str
    t: float
    step: int
    message: str
    data: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "t": self.t,
            "step": self.step,
            "message": self.message,
            **to_jsonable(self.data),
        }


@dataclass
class StepRecord:
    """One planned step: kinematics (``kinematics`` = the step's JSON part from the kinematic
    core), forces, wrench and insertion values."""

    t: float
    move: int
    object_position: np.ndarray
    object_rotation: np.ndarray
    kinematics: dict[str, Any]
    forces: Any  # dexlang.forces.ForceResult
    force_split: tuple[np.ndarray, np.ndarray]  # (f_p, f_h) per contact, hand frame (n, 3) each
    contacts: tuple[Any, ...]  # ContactDef per contact
    contact_fingers: tuple[int, ...]  # the hand finger of each contact
    n_fingers: int
    phase: str | None = None
    insertion: dict[str, float] | None = None

    def joint_torques_by_finger(self) -> list[list[float] | None]:
        """Per hand finger (hand order) its joint torques, ``None`` for a finger without contact."""
        out: list[list[float] | None] = [None] * self.n_fingers
        for tau, finger in zip(self.forces.joint_torques, self.contact_fingers, strict=True):
            out[finger] = np.asarray(tau).tolist()
        return out

    def to_json(self) -> dict[str, Any]:
        f = self.forces
        contacts = []
        for k, c in enumerate(self.kinematics["contacts"]):
            spec = self.contacts[k]
            contacts.append(
                {
                    **c,
                    "force": f.forces_hand[k].tolist(),
                    "force_manipulation": self.force_split[0][k].tolist(),
                    "force_grasp": self.force_split[1][k].tolist(),
                    "model": spec.model,
                    "mu": 0.0 if spec.model == "P" else spec.mu,  # a frictionless point has no cone
                    "mu_n": spec.mu_n,
                    "fmax": spec.f_max,
                    "torque_normal": float(f.torque_normal[k]),
                }
            )
        return {
            "t": self.t,
            "move": self.move,
            "object_pose": {
                "position": self.object_position.tolist(),
                "rotation": self.object_rotation.tolist(),
            },
            "joints": self.kinematics["joints"],
            "fingertips": self.kinematics["fingertips"],
            "contacts": contacts,
            "external_wrench": f.external_wrench_hand.tolist(),
            "lambda": np.asarray(f.lambda_).tolist(),
            "margin": _finite(float(f.margin)),
            "binding": _finite(named_binding(f.binding, self.contacts)),
            "joint_torques": self.joint_torques_by_finger(),
            "phase": self.phase,
            "insertion": self.insertion,
        }


@dataclass
class MoveRecord:
    """One executed move."""

    move: Move
    t_start: float
    t_end: float
    first_step: int
    last_step: int
    events: list[Event] = field(default_factory=list)
    least_margin: float = float("inf")
    max_abs_torque: float = 0.0
    max_gap: float = 0.0
    closest_joint_limit: tuple[str, int, float] | None = None
    lambda_basis: str | None = None

    def to_json(self) -> dict[str, Any]:
        span = self.move.span
        return {
            "index": self.move.index,
            "kind": self.move.kind.value,
            "line": span.line if span else None,
            "t_start": self.t_start,
            "t_end": self.t_end,
            "first_step": self.first_step,
            "last_step": self.last_step,
            "events": [_finite(e.to_json()) for e in self.events],
            "least_margin": _finite(self.least_margin),
            "max_abs_torque": self.max_abs_torque,
            "max_gap": self.max_gap,
            "lambda_basis": self.lambda_basis,
            "closest_joint_limit": None
            if self.closest_joint_limit is None
            else dict(zip(("finger", "joint", "margin"), self.closest_joint_limit, strict=True)),
            # what the move was asked to do, as the compiled form has it (read by the figures)
            "sensor": None if self.move.sensor is None else to_jsonable(self.move.sensor),
            "force_area": None
            if (area := self.move.force.area) is None
            else {"lo": area.lo.tolist(), "hi": area.hi.tolist()},
        }


@dataclass
class Plan:
    """A planned program: moves, steps, and how it ended."""

    program: Program
    method: str
    hand_json: dict[str, Any]
    environment: tuple[TablePlane | HoleBlock, ...]
    moves: list[MoveRecord] = field(default_factory=list)
    steps: list[StepRecord] = field(default_factory=list)
    error: PhysicsError | None = None
    complete: bool = True  # False when planning stopped at ``max_steps``

    @property
    def ok(self) -> bool:
        return self.error is None

    @property
    def lambda_basis(self) -> str | None:
        """The internal-force basis of the plan's moves, ``"per-move"`` when they differ."""
        bases = {m.lambda_basis for m in self.moves if m.lambda_basis}
        return bases.pop() if len(bases) == 1 else ("per-move" if bases else None)

    def to_json(self) -> dict[str, Any]:
        return {
            "format": PLAN_FORMAT,
            "program": self.program.file,
            "units": "SI",
            "frame": "hand",
            "method": self.method,
            "lambda_basis": self.lambda_basis,
            "hand": self.hand_json,
            "object": _object_json(self.program),
            "environment": [_part_json(p) for p in self.environment],
            "moves": [m.to_json() for m in self.moves],
            "steps": [s.to_json() for s in self.steps],
            "status": "ok" if self.ok else "failed",
            "complete": self.complete,
            "error": None
            if self.ok
            else _finite({"message": self.error.message, **to_jsonable(self.error.data)}),
        }

    def summary_table(self) -> str:
        """The per-move table ``dex run`` prints."""
        head = (
            f"{'#':>2} {'kind':<14} {'line':>4} {'duration':>9} {'steps':>5} {'least margin':>12} "
            f"{'max |tau|':>10} {'max gap':>9}  events"
        )
        rows = [head, "-" * len(head)]
        for m in self.moves:
            events = "; ".join(e.message for e in m.events) or "-"
            line = m.move.span.line if m.move.span else 0
            rows.append(
                f"{m.move.index:>2} {m.move.kind.value:<14} {line:>4} {m.t_end - m.t_start:>8.3f}s "
                f"{m.last_step - m.first_step + 1:>5} {m.least_margin:>10.4f} N {m.max_abs_torque:>8.4f}Nm "
                f"{m.max_gap:>8.1e}m  {events}"
            )
            if m.closest_joint_limit is not None:
                finger, joint, margin = m.closest_joint_limit
                rows.append(
                    f"{'':>22}closest joint limit: {finger} joint {joint + 1}, {np.rad2deg(margin):.2f} deg away"
                )
        return "\n".join(rows)


def named_binding(binding: dict[str, Any], contacts: tuple[Any, ...]) -> dict[str, Any]:
    """The force core's binding constraint with its contact index replaced by the finger name."""
    data = to_jsonable(binding)
    if "finger" in data:
        data["finger"] = contacts[data["finger"]].finger
    return data


def _finite(value: Any) -> Any:
    """JSON has no infinities or NaN: they become ``null`` (e.g. the least margin of a move
    without steps)."""
    if isinstance(value, float):
        return value if np.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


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


def _part_json(part: TablePlane | HoleBlock) -> dict[str, Any]:
    data = to_jsonable(part)
    data.pop("span", None)
    data["kind"] = "table" if isinstance(part, TablePlane) else "hole"
    return data

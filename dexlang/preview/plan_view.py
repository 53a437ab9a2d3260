"""A plan (``dexlang.plan/1``, docs/plan-format.md) as arrays indexed by step.

The preview reads only the plan's JSON form, so that what it shows is exactly what
``dex run --json`` writes.  :class:`PlanView` checks the format version and turns the list of
step objects into NumPy arrays (one row per step) for the scene, the timeline and the plots.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dexlang.contacts import contact_model
from dexlang.errors import DexError

__all__ = ["PLAN_MAJOR", "ContactTrack", "PlanView", "tangent_frames"]

PLAN_MAJOR = "dexlang.plan/1"


def _vec(value: Any, size: int) -> np.ndarray:
    """A float vector of ``size`` from JSON, NaN when missing."""
    if value is None:
        return np.full(size, np.nan)
    return np.asarray(value, dtype=float).reshape(size)


def tangent_frames(normals: np.ndarray) -> np.ndarray:
    """Continuous tangent axes ``t1`` (N, 3) for a sequence of unit normals (N, 3).

    The first ``t1`` is a fixed choice perpendicular to the first normal; each later one is the
    previous one projected onto the new tangent plane, so the axes never flip along a plan.
    Rows whose normal is NaN (contact absent) keep the previous axis.
    """
    out = np.full_like(normals, np.nan)
    previous: np.ndarray | None = None
    for k, n in enumerate(normals):
        if not np.all(np.isfinite(n)):
            if previous is not None:
                out[k] = previous
            continue
        candidate = previous if previous is not None else np.array([1.0, 0.0, 0.0])
        t = candidate - np.dot(candidate, n) * n
        if np.linalg.norm(t) < 1e-6:
            helper = np.array([0.0, 1.0, 0.0]) if abs(n[1]) < 0.9 else np.array([0.0, 0.0, 1.0])
            t = helper - np.dot(helper, n) * n
        t /= np.linalg.norm(t)
        out[k] = t
        previous = t
    return out


@dataclass(frozen=True)
class ContactTrack:
    """One finger's contact over the whole plan (rows where it is absent are NaN / False).

    ``normal_force`` is the pushing normal component ``-f . n`` (N, >= 0 when feasible);
    ``tangential`` the tangential part of ``force``; ``tangent_x`` / ``tangent_y`` the tangent
    axes used for the Fig. 8 view and the linearised pyramid.
    """

    finger: str
    present: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    tip_center: np.ndarray
    force: np.ndarray
    force_manipulation: np.ndarray
    force_grasp: np.ndarray
    mu: float
    model: str
    normal_force: np.ndarray
    tangential: np.ndarray
    tangent_x: np.ndarray
    tangent_y: np.ndarray

    @property
    def has_cone(self) -> bool:
        """Whether the contact model has a friction cone to draw (a frictionless ``P`` has none)."""
        return contact_model(self.model).draws_cone

    def friction_slack(self) -> np.ndarray:
        """``1 - |f_t| / (mu f_n)`` per step: 1 = pure normal push, 0 = on the cone, < 0 = slipping.

        A contact without a cone (``P``) transmits only a normal push: its slack is 1 where present.
        """
        if not self.has_cone:
            return np.where(self.present, 1.0, np.nan)
        capacity = self.mu * np.maximum(self.normal_force, 1e-12)
        slack = 1.0 - np.linalg.norm(self.tangential, axis=1) / capacity
        return np.where(self.present, slack, np.nan)


def _contact_track(finger: str, rows: list[dict[str, Any] | None]) -> ContactTrack:
    """Stack one finger's contact dicts (None where the finger has no contact)."""
    n = len(rows)
    first = next(r for r in rows if r is not None)

    def stack(key: str) -> np.ndarray:
        """The (N, 3) rows of one vector field of the contacts."""
        return np.stack([_vec(r.get(key) if r else None, 3) for r in rows]).reshape(n, 3)

    point, normal, force = stack("point"), stack("normal"), stack("force")
    # the contact frame's x axis (the force core's pyramid axes) where the plan has it
    frames = [np.asarray(r["frame"], dtype=float) if r and "frame" in r else None for r in rows]
    tangent_x = tangent_frames(normal)
    for k, frame in enumerate(frames):
        if frame is not None:
            tangent_x[k] = frame[:, 0]
    tangent_y = np.cross(normal, tangent_x)
    normal_force = -np.einsum("ij,ij->i", force, normal)
    tangential = force + normal_force[:, None] * normal
    return ContactTrack(
        finger=finger,
        present=np.array([r is not None for r in rows]),
        point=point,
        normal=normal,
        tip_center=stack("tip_center"),
        force=force,
        force_manipulation=stack("force_manipulation"),
        force_grasp=stack("force_grasp"),
        mu=float(first.get("mu", 0.0)),
        model=str(first.get("model", "PF")),
        normal_force=normal_force,
        tangential=tangential,
        tangent_x=tangent_x,
        tangent_y=tangent_y,
    )


def _padded(rows: list[list[float]]) -> np.ndarray:
    """Ragged rows as an (N, max_len) array padded with NaN."""
    width = max((len(r) for r in rows), default=0)
    out = np.full((len(rows), width), np.nan)
    for k, r in enumerate(rows):
        out[k, : len(r)] = r
    return out


class PlanView:
    """The plan as per-step arrays.  Build it with :meth:`from_json`."""

    def __init__(self, plan: dict[str, Any]) -> None:
        steps = plan["steps"]
        self.plan = plan
        self.steps: list[dict[str, Any]] = steps
        self.moves: list[dict[str, Any]] = list(plan.get("moves", []))
        self.hand: dict[str, Any] = plan["hand"]
        self.object: dict[str, Any] = plan["object"]
        self.environment: list[dict[str, Any]] = list(plan.get("environment", []))
        self.finger_names: tuple[str, ...] = tuple(f["name"] for f in self.hand["fingers"])
        self.times = np.array([float(s["t"]) for s in steps])
        self.move_of_step = np.array([int(s["move"]) for s in steps], dtype=int)
        self.object_positions = np.stack([_vec(s["object_pose"]["position"], 3) for s in steps])
        self.object_rotations = np.stack(
            [np.asarray(s["object_pose"]["rotation"], dtype=float) for s in steps]
        )
        self.joints: list[np.ndarray] = [
            np.array([s["joints"][i] for s in steps], dtype=float).reshape(len(steps), -1)
            for i in range(len(self.finger_names))
        ]
        self.tip_positions = np.stack(
            [
                np.stack([_vec(s["fingertips"][i]["position"], 3) for s in steps])
                for i in range(len(self.finger_names))
            ]
        )
        self.tip_rotations = np.stack(
            [
                np.stack([np.asarray(s["fingertips"][i]["rotation"], dtype=float) for s in steps])
                for i in range(len(self.finger_names))
            ]
        )
        self.contacts: dict[str, ContactTrack] = self._contacts()
        self.external = np.stack([_vec(s.get("external_wrench"), 6) for s in steps])
        self.margins = np.array([np.nan if s.get("margin") is None else float(s["margin"]) for s in steps])
        self.lambdas = _padded([list(s.get("lambda") or []) for s in steps])
        self.torques: list[np.ndarray] = [
            _padded([list((s.get("joint_torques") or [[]] * len(self.finger_names))[i] or []) for s in steps])
            for i in range(len(self.finger_names))
        ]
        self.phases: list[str | None] = [s.get("phase") for s in steps]

    @classmethod
    def from_json(cls, plan: dict[str, Any]) -> PlanView:
        """Check the format version and build the view; a plan without steps is refused."""
        fmt = str(plan.get("format", ""))
        name, _, version = fmt.partition("/")
        if name != "dexlang.plan" or version.split(".")[0] != "1":
            raise DexError(f"cannot preview a plan in format {fmt!r}: this preview reads {PLAN_MAJOR}")
        if not plan.get("steps"):
            detail = (plan.get("error") or {}).get("message", "no steps were planned")
            raise DexError(f"nothing to preview: the plan has no steps ({detail})")
        return cls(plan)

    @property
    def step_count(self) -> int:
        """How many steps the plan has."""
        return len(self.steps)

    def _contacts(self) -> dict[str, ContactTrack]:
        """One :class:`ContactTrack` per finger that touches the object at some step."""
        rows: dict[str, list[dict[str, Any] | None]] = {}
        for k, step in enumerate(self.steps):
            for c in step.get("contacts", []):
                rows.setdefault(c["finger"], [None] * len(self.steps))[k] = c
        ordered = [f for f in self.finger_names if f in rows] + [
            f for f in rows if f not in self.finger_names
        ]
        return {f: _contact_track(f, rows[f]) for f in ordered}

    def move_label(self, index: int) -> str:
        """``"2: GUARDED_MOVE (line 14)"`` for move ``index``."""
        move = self.moves[index]
        line = move.get("line")
        where = f" (line {line})" if line else ""
        return f"{move.get('index', index)}: {move['kind']}{where}"

    def move_at(self, step: int) -> dict[str, Any] | None:
        """The move that step ``step`` belongs to."""
        index = int(self.move_of_step[step])
        return self.moves[index] if 0 <= index < len(self.moves) else None

    def events_until(self, step: int) -> list[dict[str, Any]]:
        """The events of the current move that happened at or before ``step``."""
        move = self.move_at(step)
        if move is None:
            return []
        return [e for e in move.get("events", []) if int(e.get("step", 0)) <= step]

    def status_text(self, step: int) -> str:
        """Markdown describing step ``step``: time, move kind, phase, margin and events so far."""
        move = self.move_at(step)
        kind = move["kind"] if move else "?"
        lines = [
            f"**step {step} / {self.step_count - 1}**, t = {self.times[step]:.3f} s",
            f"move {self.move_label(int(self.move_of_step[step])) if move else '?'}",
            f"margin {self.margins[step]:.4f} N",
        ]
        if self.phases[step]:
            lines.append(f"insertion phase: {self.phases[step]}")
        events = self.events_until(step)
        lines.extend(
            f"- {e['kind']} at t = {float(e.get('t', 0.0)):.3f} s: {e.get('message', '')}" for e in events
        )
        if self.plan.get("status") == "failed" and step == self.step_count - 1 and self.plan.get("error"):
            lines.append(f"**plan stopped**: {self.plan['error'].get('message', '')}")
        return f"`{kind}`  \n" + "  \n".join(lines)

    def caption(self, step: int) -> str:
        """A one-line caption for the scene: the move kind, the insertion phase, the last event."""
        move = self.move_at(step)
        parts = [move["kind"] if move else "?"]
        if self.phases[step]:
            parts.append(str(self.phases[step]))
        events = self.events_until(step)
        if events:
            parts.append(str(events[-1]["kind"]).replace("_", " "))
        return " · ".join(parts)

    def step_at_time(self, t: float) -> int:
        """The last step whose time is at or before ``t`` (clamped to the plan)."""
        return int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, self.step_count - 1))

    def extent(self) -> float:
        """A characteristic length of the scene (m): the spread of object and fingertip positions."""
        points = np.vstack([self.object_positions, self.tip_positions.reshape(-1, 3)])
        spread = float(np.max(np.ptp(points, axis=0)))
        return max(spread, 0.05)

"""A plan's records (:class:`dexlang.plan.Plan`) as arrays indexed by step, for the preview.

The preview reads the same records the runtime builds and :func:`dexlang.plan.read_plan` reads
back from a plan file, so that what it shows is exactly what ``dex run --json`` writes.
:class:`PlanView` joins the plan's blocks of steps into one row per step (NaN where a finger
has no contact) for the scene, the timeline and the charts.
"""

from __future__ import annotations

import numpy as np
from msgspec import Struct

from dexlang.contacts import contact_model, split_force
from dexlang.errors import DexError
from dexlang.plan import Event, MoveRecord, Plan
from dexlang.runtime.fig8 import friction_margin

__all__ = ["ContactTrack", "PlanView"]


class ContactTrack(Struct, frozen=True):
    """One finger's contact over the whole plan (rows where it is absent are NaN / False).

    ``normal_force`` is the pushing normal component ``-f . n`` (N, >= 0 when feasible) and
    ``tangential`` the tangential part of ``force`` (:func:`dexlang.contacts.split_force`);
    ``tangent_x`` / ``tangent_y`` the contact frame's x and y axes (the pyramid's axes)."""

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
        """``1 - |f_t| / (mu f_n)`` per step (:func:`dexlang.runtime.fig8.friction_margin`): 1 =
        pure normal push, 0 = on the cone, < 0 = slipping.  A contact without a cone (``P``)
        transmits only a normal push: its slack is 1 where present."""
        if not self.has_cone:
            return np.where(self.present, 1.0, np.nan)
        return np.where(self.present, friction_margin(self.normal_force, self.tangential, self.mu), np.nan)


def _contact_track(plan: Plan, finger: str) -> ContactTrack:
    """One finger's contact over the plan, from the plan's blocks."""
    force, normal = plan.contact_column(finger, "force"), plan.contact_column(finger, "normal")
    frame = plan.contact_column(finger, "frame")
    manipulation = plan.contact_column(finger, "force_manipulation")
    normal_force, tangential = split_force(force, normal)
    present = np.isfinite(normal_force)
    first = plan.contact_info(finger, int(np.argmax(present)))
    assert first is not None
    return ContactTrack(
        finger=finger,
        present=present,
        point=plan.contact_column(finger, "point"),
        normal=normal,
        tip_center=plan.contact_column(finger, "tip_center"),
        force=force,
        force_manipulation=manipulation,
        force_grasp=force - manipulation,
        mu=first.mu,
        model=first.model,
        normal_force=normal_force,
        tangential=tangential,
        tangent_x=frame[:, :, 0],
        tangent_y=frame[:, :, 1],
    )


class PlanView:
    """The plan as per-step arrays.  Build it with :meth:`from_plan`."""

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        self.moves: list[MoveRecord] = list(plan.moves)
        self.hand = plan.hand
        self.object = plan.object
        self.environment = list(plan.environment)
        self.finger_names: tuple[str, ...] = tuple(f.name for f in plan.hand.fingers)
        self.times = plan.times()
        self.move_of_step = plan.column("move").astype(int)
        self.object_positions = plan.column("object_position")
        self.object_rotations = plan.column("object_rotation")
        joints = plan.column("joints")
        self.joints: list[np.ndarray] = [joints[:, s] for s in plan.hand.joint_slices]
        self.tip_positions = np.swapaxes(plan.column("fingertip_position"), 0, 1)  # (F, S, 3)
        self.tip_rotations = np.swapaxes(plan.column("fingertip_rotation"), 0, 1)  # (F, S, 3, 3)
        self.contacts: dict[str, ContactTrack] = {f: _contact_track(plan, f) for f in plan.contact_fingers()}
        self.external = plan.column("external_wrench")
        self.margins = plan.margins()
        self.lambdas = plan.lambda_column()
        torques = plan.joint_torque_column()
        self.torques: list[np.ndarray] = [torques[:, s] for s in plan.hand.joint_slices]
        self.phases: list[str | None] = list(plan.column("phase"))

    @classmethod
    def from_plan(cls, plan: Plan) -> PlanView:
        """The view of ``plan``; a plan without steps is refused (there is nothing to show)."""
        if not plan.step_count:
            detail = (plan.error_info() or {}).get("message", "no steps were planned")
            raise DexError(f"nothing to preview: the plan has no steps ({detail})")
        return cls(plan)

    @property
    def step_count(self) -> int:
        """How many steps the plan has."""
        return self.plan.step_count

    def move_label(self, index: int) -> str:
        """``"2: GUARDED_MOVE (line 14)"`` for move ``index``."""
        move = self.moves[index]
        where = f" (line {move.line})" if move.line else ""
        return f"{move.index}: {move.kind}{where}"

    def move_at(self, step: int) -> MoveRecord | None:
        """The move that step ``step`` belongs to."""
        index = int(self.move_of_step[step])
        return self.moves[index] if 0 <= index < len(self.moves) else None

    def events_until(self, step: int) -> list[Event]:
        """The events of the current move that happened at or before ``step``."""
        move = self.move_at(step)
        return [] if move is None else [e for e in move.events if e.step <= step]

    def verdict_text(self) -> str:
        """The plan's verdict as ``dex run`` gives it: ``ok``, ``infeasible`` (how many steps
        break a limit, the worst) or ``failed`` (the plan stopped)."""
        verdict = self.plan.verdict
        error = self.plan.error_info()
        if error is not None:
            return f"plan **failed**, stopped after step {self.step_count - 1}: {error.get('message', '')}"
        if verdict is None:
            return "plan **ok**: every step within every limit"
        return (
            f"plan **infeasible**: {verdict.infeasible_steps} of {verdict.total_steps} steps break a "
            f"limit, the worst step {verdict.worst_step} (margin {verdict.worst_margin:.4g} N)"
        )

    def step_verdict(self, step: int) -> str | None:
        """What step ``step`` breaks (finger, constraint, by how much), or None if it holds."""
        view = self.plan.step(step)
        if view.feasible:
            return None
        broken = "; ".join(f"{v.finger} {v.constraint} by {v.excess:.4g} {v.unit}" for v in view.violations)
        return f"**this step is infeasible**: {broken or 'a limit is broken'}"

    def status_text(self, step: int) -> str:
        """Markdown describing step ``step``: the plan's verdict, time, move kind, phase, margin,
        what the step breaks if it is infeasible, and the events so far (event times counted
        from the move's start, as ``dex run`` shows them)."""
        move = self.move_at(step)
        kind = move.kind if move else "?"
        lines = [
            self.verdict_text(),
            f"**step {step} / {self.step_count - 1}**, t = {self.times[step]:.3f} s",
            f"move {self.move_label(int(self.move_of_step[step])) if move else '?'}",
            f"margin {self.margins[step]:.4f} N",
        ]
        broken = self.step_verdict(step)
        if broken is not None:
            lines.append(broken)
        if self.phases[step]:
            lines.append(f"insertion phase: {self.phases[step]}")
        start = move.t_start if move else 0.0
        lines.extend(
            f"- {e.kind} {e.t - start:.3f} s into the move: {e.message}" for e in self.events_until(step)
        )
        return f"`{kind}`  \n" + "  \n".join(lines)

    def caption(self, step: int) -> str:
        """A one-line caption for the scene: the move kind, the insertion phase, the last event."""
        move = self.move_at(step)
        parts = [move.kind if move else "?"]
        if self.phases[step]:
            parts.append(str(self.phases[step]))
        events = self.events_until(step)
        if events:
            parts.append(events[-1].kind.replace("_", " "))
        return " · ".join(parts)

    def step_at_time(self, t: float) -> int:
        """The last step whose time is at or before ``t`` (clamped to the plan)."""
        return int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, self.step_count - 1))

    def extent(self) -> float:
        """A characteristic length of the scene (m): the spread of object and fingertip positions."""
        points = np.vstack([self.object_positions, self.tip_positions.reshape(-1, 3)])
        spread = float(np.max(np.ptp(points, axis=0)))
        return max(spread, 0.05)

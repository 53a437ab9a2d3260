"""GUARDED_MOVE (report sec. 2): "a motion in the free space that is executed under sensor
supervision and interrupted when a termination condition is fulfilled".

Decisions:

* The move ends at the instant its condition starts to hold, located inside the step where it
  turns true by regula falsi (Illinois) on the condition's margin, integrating partial RK4 steps,
  to :data:`GUARD_TIME_TOL`; that instant's state is the move's last.
* A guard is a search: like a search instruction on an industrial controller, a condition that
  never holds before the motion ends, or before its ``timeout``, is an **error**; ``else
  continue`` accepts it (the move ends there with a ``guard_not_fired`` or ``guard_timeout``
  event and the program goes on).
* A condition that already holds when the move starts is an error too: the move would end
  before it began (typically a force threshold the planned grip force already exceeds).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from dexlang.compiled.ir import GuardedSpec, condition_text
from dexlang.errors import PhysicsError
from dexlang.plan import Event
from dexlang.runtime.moves.base import MoveRunner, Stop
from dexlang.runtime.sensors import closest_comparison, condition_holds, condition_margins

if TYPE_CHECKING:
    from dexlang.runtime.evaluation import Chunk

__all__ = ["GuardedRunner", "GUARD_TIME_TOL", "GUARD_MAX_ITERATIONS", "GUARD_CHUNK"]

GUARD_TIME_TOL = 1e-9  # s, how closely a guard's firing instant is located
GUARD_CHUNK = 128  # steps integrated before the guard is looked at (at most that many past it)
GUARD_MAX_ITERATIONS = 60


class GuardedRunner(MoveRunner):
    """A commanded screw motion that ends where its sensor condition starts to hold."""

    chunk = GUARD_CHUNK

    started = False
    fired_at: float | None = None
    ended: str | None = None  # "fired", "not_fired" or "timeout"
    closest: tuple[float, str, float] | None = None  # (margin, comparison, sensor value)

    @property
    def sensor(self):
        assert isinstance(self.move.spec, GuardedSpec)
        return self.move.spec.sensor

    def stop(self, chunk: Chunk, first: int, last_chunk: bool) -> Stop:
        condition = self.sensor.condition
        readings = chunk.readings(self.ex.contact_names)
        margins = condition_margins(condition, readings)
        holds = condition_holds(condition, readings)
        if not self.started:
            self.started = True
            if holds[0]:
                comparison, value = closest_comparison(condition, readings, 0)
                return Stop(0, done=True, error=self._error(
                    f"the guard '{condition_text(condition)}' already holds when the GUARDED_MOVE starts",
                    chunk, 0, first, comparison, value,
                    "the move would end before it begins: raise the threshold above what the grasp already "
                    "exerts, or start the move farther away",
                ))  # fmt: skip
        timeout = self.sensor.timeout
        for k in range(first, len(chunk)):
            # which comparison is closest is read only where it is needed: a new closest margin
            # or the row the move ends at (each reading is over the whole chunk)
            if self.closest is None or margins[k] > self.closest[0]:
                comparison, value = closest_comparison(condition, readings, k)
                self.closest = (float(margins[k]), comparison.text, value)
            if holds[k]:
                self._locate(chunk, k, float(margins[k - 1]), float(margins[k]))
                self.fired_at, self.ended = self.ex.t + float(chunk.times[k]), "fired"
                return Stop(k, done=True)
            if timeout is not None and chunk.times[k] > timeout:
                comparison, value = closest_comparison(condition, readings, k)
                return self._missed(chunk, k, first, "timeout", comparison, value)
        if last_chunk:
            comparison, value = closest_comparison(condition, readings, len(chunk) - 1)
            return self._missed(chunk, len(chunk) - 1, first, "not_fired", comparison, value)
        return Stop(len(chunk) - 1)

    def _missed(self, chunk: Chunk, k: int, first: int, why: str, comparison, value: float) -> Stop:
        """The guard did not hold (by the motion's end or by its timeout) at row ``k``."""
        self.ended = why
        if self.sensor.accept_miss:
            return Stop(k, done=True)
        text = condition_text(self.sensor.condition)
        if why == "timeout":
            message = f"GUARDED_MOVE timed out after {self.sensor.timeout:g} s: '{text}' never held"
        else:
            message = f"GUARDED_MOVE ended without its guard: '{text}' never held"
        closest_text, closest_value = (
            (self.closest[1], self.closest[2]) if self.closest else (comparison.text, value)
        )
        return Stop(k, done=True, error=self._error(
            message, chunk, k, first, comparison, value,
            f"the closest was '{closest_text}' with the sensor at {closest_value}; extend the motion, "
            "change the threshold, or accept it with 'else continue'",
        ))  # fmt: skip

    def _error(
        self, message: str, chunk: Chunk, k: int, first: int, comparison, value: float, hint: str
    ) -> PhysicsError:
        return PhysicsError(
            message,
            span=self.move.span,
            hint=hint,
            step=self.ex.plan_step(k, first),
            t=self.ex.t + float(chunk.times[k]),
            closest=comparison.text,
            closest_value=value,
        )

    def _locate(self, chunk: Chunk, k: int, m_lo: float, m_hi: float) -> None:
        """Replace row ``k`` by the first instant in ``(t_{k-1}, t_k]`` where the guard holds.

        The margin is continuous in time but may have a kink inside the step (a contact
        starting there), so one interpolation is not enough: regula falsi with the Illinois
        modification brackets the crossing, integrating partial RK4 steps from ``t_{k-1}``,
        until the bracket is under ``GUARD_TIME_TOL``; the state kept is the bracket's end where
        the condition holds."""
        if k == 0:
            return
        condition = self.sensor.condition
        t_lo, t_hi = float(chunk.times[k - 1]), float(chunk.times[k])
        best = None
        side = 0
        for _ in range(GUARD_MAX_ITERATIONS):
            if t_hi - t_lo <= GUARD_TIME_TOL:
                break
            t = t_lo - m_lo * (t_hi - t_lo) / (m_hi - m_lo) if m_hi != m_lo else 0.5 * (t_lo + t_hi)
            t = float(np.clip(t, t_lo + 0.01 * (t_hi - t_lo), t_hi - 0.01 * (t_hi - t_lo)))
            state = self.ex.integrator.step(
                chunk.states[k - 1], self.path, chunk.times[k - 1], t - chunk.times[k - 1]
            )
            trial = self.ex.evaluator.evaluate(self, [state], np.array([t]), trial=(chunk, k))
            readings = trial.readings(self.ex.contact_names)
            margin = float(condition_margins(condition, readings)[0])
            if condition_holds(condition, readings)[0]:
                t_hi, m_hi, best = t, margin, trial
                m_lo = m_lo * 0.5 if side == 1 else m_lo
                side = 1
            else:
                t_lo, m_lo = t, margin
                m_hi = m_hi * 0.5 if side == -1 else m_hi
                side = -1
        if best is not None:
            chunk.replace_row(k, best)

    def finish(self, step: int, t_plan: float, t_move: float) -> list[Event]:
        text = condition_text(self.sensor.condition)
        if self.ended == "fired":
            assert self.fired_at is not None
            return [
                Event(
                    "guard_fired",
                    self.fired_at,
                    step,
                    f"guard '{text}' fired",  # readers say when: the event's t (plan time)
                    {"condition": text},
                )
            ]
        if self.ended is None or self.closest is None:  # stopped early (max_steps)
            return []
        _, closest, value = self.closest
        kind = "guard_timeout" if self.ended == "timeout" else "guard_not_fired"
        what = f"timed out after {self.sensor.timeout:g} s" if self.ended == "timeout" else "never held"
        return [
            Event(
                kind,
                t_plan,
                step,
                f"guard '{text}' {what} (accepted: else continue); closest: '{closest}' with the sensor "
                f"at {value}",
                {"condition": text, "closest": closest, "closest_value": float(value)},
            )
        ]

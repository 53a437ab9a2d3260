"""Evaluating GUARDED_MOVE conditions on simulated sensor readings (report sec. 2).

A condition is scored by its *margin*: ``value - threshold`` for ``>``/``>=``, ``threshold -
value`` for ``<``/``<=``, the minimum over ``and`` and the maximum over ``or``.  It holds where
the margin is ``>= 0`` (``>``, ``<``: ``> 0``); margins are continuous in the readings, so the
instant a condition starts to hold can be located inside a step.  Everything is vectorised over
the ``S`` steps of a :class:`~dexlang.sensors.SensorReadings`; what the sensors read is declared
in :mod:`dexlang.sensors`.
"""

from __future__ import annotations

import numpy as np

from dexlang.compiled.ir import Comparison, SensorExpr
from dexlang.errors import PhysicsError
from dexlang.quantities import Physical
from dexlang.sensors import SENSOR_KINDS, SensorReadings, read_field

__all__ = ["read_values", "condition_margins", "condition_holds", "closest_comparison"]


def read_values(comparison: Comparison, readings: SensorReadings) -> np.ndarray:
    """(S,) the values the comparison's sensor reads (SI)."""
    ref = comparison.sensor
    try:
        return read_field(readings, ref.kind, ref.field, ref.finger, ref.joint)
    except ValueError:
        raise PhysicsError(
            f"the guard reads finger '{ref.finger}', which has no contact in the move's grasp",
            span=ref.span,
            finger=ref.finger,
            contacts=", ".join(readings.finger_names),
        ) from None


def _comparison_margins(c: Comparison, readings: SensorReadings) -> np.ndarray:
    value = read_values(c, readings)
    return value - c.threshold if c.op in (">", ">=") else c.threshold - value


def condition_margins(expr: SensorExpr, readings: SensorReadings) -> np.ndarray:
    """(S,) the condition's margin (>= 0 where it holds), in the units of its thresholds."""
    if isinstance(expr, Comparison):
        return _comparison_margins(expr, readings)
    margins = np.stack([condition_margins(e, readings) for e in expr.operands])
    return margins.min(axis=0) if expr.op == "and" else margins.max(axis=0)


def condition_holds(expr: SensorExpr, readings: SensorReadings) -> np.ndarray:
    """(S,) whether the condition holds (strict comparisons need a positive margin)."""
    if isinstance(expr, Comparison):
        m = _comparison_margins(expr, readings)
        return np.asarray(m > 0 if expr.op in (">", "<") else m >= 0)
    parts = np.stack([condition_holds(e, readings) for e in expr.operands])
    return np.asarray(parts.all(axis=0) if expr.op == "and" else parts.any(axis=0))


def closest_comparison(expr: SensorExpr, readings: SensorReadings, k: int) -> tuple[Comparison, float]:
    """The comparison that decides how near the condition is to holding at step ``k``, and the
    value its sensor read (for messages: a :class:`~dexlang.quantities.Physical`): ``or`` holds as
    soon as its nearest operand does,
    ``and`` waits for its farthest one."""
    if isinstance(expr, Comparison):
        quantity = SENSOR_KINDS[expr.sensor.kind].fields[expr.sensor.field].quantity
        return expr, Physical(float(read_values(expr, readings)[k]), quantity)
    scored = [closest_comparison(e, readings, k) for e in expr.operands]
    pick = max if expr.op == "or" else min
    return pick(scored, key=lambda cv: float(condition_margins(cv[0], readings)[k]))

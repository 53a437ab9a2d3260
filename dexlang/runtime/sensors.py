"""Simulated sensors and the evaluation of GUARDED_MOVE conditions (report sec. 2).

A guarded move "is executed under sensor supervision and interrupted when a termination
condition is fulfilled".  Each step produces :class:`SensorReadings`; a condition is scored by
its *margin*: ``value - threshold`` for ``>``/``>=``, ``threshold - value`` for ``<``/``<=``,
the minimum over ``and`` and the maximum over ``or``.  The condition holds when the margin is
``>= 0`` (``>``: ``> 0``), and because margins are continuous in the readings the instant it
starts to hold is located inside a step by linear interpolation of the margin.

Decisions: the object wrench sensor reads the wrench the environment exerts on the object in
the object frame (a force-torque sensor tared with the object at rest, so without the weight);
a finger's contact force is the force it exerts on the object (hand frame), ``normal`` being
its component into the object (positive when pushing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dexlang.compiled.ir import Comparison, SensorExpr, SensorRef
from dexlang.errors import PhysicsError

__all__ = ["SensorReadings", "read_sensor", "condition_margin", "holds", "closest_comparison"]


@dataclass(frozen=True)
class SensorReadings:
    """What the simulated sensors report at one instant (SI)."""

    object_wrench: np.ndarray  # (6,) environment on object, object frame
    contact_forces: np.ndarray  # (n, 3) finger on object, hand frame
    contact_normals: np.ndarray  # (n, 3) object's outward normals, hand frame
    joint_torques: list[np.ndarray]  # per finger (jno_i,)
    object_position: np.ndarray  # (3,) hand frame
    finger_names: tuple[str, ...]


def read_sensor(sensor: SensorRef, readings: SensorReadings) -> float:
    """The value of one sensor reading (SI)."""
    if sensor.kind == "object_wrench":
        return float(readings.object_wrench[sensor.component])
    if sensor.kind == "object_position":
        return float(readings.object_position[sensor.component])
    if sensor.finger not in readings.finger_names:
        raise PhysicsError(
            f"the guard reads finger '{sensor.finger}', which has no contact in the move's grasp",
            span=sensor.span,
            finger=sensor.finger,
            contacts=", ".join(readings.finger_names),
        )
    finger = readings.finger_names.index(sensor.finger)
    if sensor.kind == "joint_torque":
        return float(readings.joint_torques[finger][sensor.joint])
    force = readings.contact_forces[finger]
    if sensor.component == 3:
        return float(-force @ readings.contact_normals[finger])
    if sensor.component == -1:
        return float(np.linalg.norm(force))
    return float(force[sensor.component])


def condition_margin(expr: SensorExpr, readings: SensorReadings) -> float:
    """The condition's margin (>= 0 where it holds), in the units of its thresholds."""
    if isinstance(expr, Comparison):
        value = read_sensor(expr.sensor, readings)
        return value - expr.threshold if expr.op in (">", ">=") else expr.threshold - value
    margins = [condition_margin(e, readings) for e in expr.operands]
    return min(margins) if expr.op == "and" else max(margins)


def holds(expr: SensorExpr, readings: SensorReadings) -> bool:
    """Whether the condition holds for these readings (strict comparisons need margin > 0)."""
    if isinstance(expr, Comparison):
        m = condition_margin(expr, readings)
        return m > 0 if expr.op in (">", "<") else m >= 0
    parts = [holds(e, readings) for e in expr.operands]
    return all(parts) if expr.op == "and" else any(parts)


def closest_comparison(expr: SensorExpr, readings: SensorReadings) -> tuple[Comparison, float]:
    """The comparison that decides how near the condition is to holding, and the sensor value
    it read (for warnings)."""
    if isinstance(expr, Comparison):
        return expr, read_sensor(expr.sensor, readings)
    scored = [closest_comparison(e, readings) for e in expr.operands]
    # 'or' holds as soon as its nearest operand does; 'and' waits for its farthest one
    pick = max if expr.op == "or" else min
    return pick(scored, key=lambda cv: condition_margin(cv[0], readings))

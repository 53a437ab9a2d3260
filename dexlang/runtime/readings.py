"""What the simulated sensors read at each step of a plan, recomputed from its JSON form.

The plan (``dexlang.plan/1``, docs/plan-format.md) records per step the object pose, the
contact forces and normals, the joint torques and the external wrench; a guarded move records
its ``sensor`` condition.  From these, exactly as the executor read them while planning
(:mod:`dexlang.runtime.sensors` decides what each sensor means and is reused here):

* the **environment wrench** on the object, object frame, moment about its origin - what the
  tared force-torque sensor ``object.fx .. object.mz`` reads: the step's external wrench less
  the weight (:func:`dexlang.runtime.world.weight_wrenches_object`), in ``C_o``.  In a
  compliant move into a hole it is the insertion reaction that the move's force area bounds;
* **sensor values** of a condition's comparisons, and the condition's margin (>= 0 where it
  holds, :func:`dexlang.runtime.sensors.condition_margins`).

Readers of plans (the figures of ``dex run --plot``) use this module instead of the executor,
so they show what the plan file says.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dexlang.compiled.ir import BoolOp, Comparison, ObjectDef, SensorExpr, SensorRef, ShapeKind, Transform
from dexlang.forces.transforms import rotate_wrench
from dexlang.runtime.sensors import condition_holds, condition_margins, read_values
from dexlang.runtime.world import weight_wrenches_object
from dexlang.sensors import SensorReadings

__all__ = [
    "environment_wrench",
    "step_readings",
    "condition_from_json",
    "comparisons",
    "GuardSeries",
    "guard_series",
]


def _object(plan: dict[str, Any]) -> ObjectDef:
    """The plan's object as far as its weight needs it (mass, centre of mass)."""
    obj = plan["object"]
    return ObjectDef(
        obj["name"],
        ShapeKind(obj["shape"]),
        float(obj["mass"]),
        np.asarray(obj["com"], float),
        Transform.identity(),
    )


def environment_wrench(plan: dict[str, Any], step: dict[str, Any]) -> np.ndarray:
    """The environment's wrench on the object at ``step`` (6,), object frame, about its origin."""
    rotation = np.asarray(step["object_pose"]["rotation"], dtype=float)
    external = np.asarray(step["external_wrench"], dtype=float)
    return rotate_wrench(rotation.T, external) - weight_wrenches_object(_object(plan), rotation[None])[0]


def step_readings(plan: dict[str, Any], steps: list[dict[str, Any]]) -> SensorReadings:
    """The sensor readings of consecutive steps of one grasp (contacts in grasp order)."""
    hand_fingers = [f["name"] for f in plan["hand"]["fingers"]]
    contacts = steps[0]["contacts"]
    n = len(contacts)
    fingers = [hand_fingers.index(c["finger"]) for c in contacts]
    return SensorReadings(
        object_wrench=np.array([environment_wrench(plan, s) for s in steps]),
        contact_forces=np.array([[c["force"] for c in s["contacts"]] for s in steps], dtype=float).reshape(
            -1, n, 3
        ),
        contact_normals=np.array([[c["normal"] for c in s["contacts"]] for s in steps], dtype=float).reshape(
            -1, n, 3
        ),
        joint_torques=[np.array([s["joint_torques"][i] for s in steps], dtype=float) for i in fingers],
        object_position=np.array([s["object_pose"]["position"] for s in steps], dtype=float),
        finger_names=tuple(c["finger"] for c in contacts),
    )


def condition_from_json(data: dict[str, Any]) -> SensorExpr:
    """A move's ``sensor.condition`` (plan JSON) as the IR's :data:`SensorExpr`."""
    if "sensor" in data:
        ref = data["sensor"]
        return Comparison(
            SensorRef(ref["kind"], ref["field"], ref.get("finger"), ref.get("joint")),
            data["op"],
            float(data["threshold"]),
            data["text"],
        )
    return BoolOp(data["op"], tuple(condition_from_json(d) for d in data["operands"]))


def comparisons(expr: SensorExpr) -> list[Comparison]:
    """The comparisons of a condition, left to right."""
    if isinstance(expr, Comparison):
        return [expr]
    return [c for operand in expr.operands for c in comparisons(operand)]


@dataclass(frozen=True)
class GuardSeries:
    """A guarded move's sensors over its steps: ``t`` (N,) s since the plan's start, per
    comparison its ``values`` (N,) SI and whether it ``held``, and the condition's ``margin``
    (N,) (>= 0 where it holds)."""

    move: int
    condition: SensorExpr
    comparisons: tuple[Comparison, ...]
    t: np.ndarray
    values: np.ndarray  # (len(comparisons), N)
    held: np.ndarray  # (len(comparisons), N) bool
    margin: np.ndarray


def guard_series(plan: dict[str, Any], move: dict[str, Any]) -> GuardSeries | None:
    """The sensor series of a guarded ``move`` (an entry of ``plan["moves"]``), None when the
    move has no sensor or no steps."""
    if move.get("sensor") is None or move["last_step"] < move["first_step"]:
        return None
    condition = condition_from_json(move["sensor"]["condition"])
    parts = tuple(comparisons(condition))
    steps = plan["steps"][move["first_step"] : move["last_step"] + 1]
    readings = step_readings(plan, steps)
    return GuardSeries(
        move["index"],
        condition,
        parts,
        np.array([s["t"] for s in steps]),
        np.array([read_values(c, readings) for c in parts]),
        np.array([condition_holds(c, readings) for c in parts], dtype=bool),
        condition_margins(condition, readings),
    )

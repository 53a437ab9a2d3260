"""What the simulated sensors read at each step of a plan, recomputed from its records.

A plan (:class:`dexlang.plan.Plan`, the same records whether the runtime built it or
:func:`dexlang.plan.read_plan` read it back) holds per step the object pose, the contact forces
and normals, the joint torques and the external wrench; a guarded move holds its guard
(``MoveRecord.sensor``).  From these, exactly as the executor read them while planning
(:mod:`dexlang.runtime.sensors` decides what each sensor means and is reused here):

* the **environment wrench** on the object, object frame, moment about its origin - what the
  tared force-torque sensor ``object.fx .. object.mz`` reads: the step's external wrench less
  the weight (:func:`dexlang.runtime.world.weight_wrenches_object`), in ``C_o``.  In a
  compliant move into a hole it is the insertion reaction that the move's force area bounds;
* **sensor values** of a condition's comparisons, and the condition's margin (>= 0 where it
  holds, :func:`dexlang.runtime.sensors.condition_margins`).

Readers of plans (the figures of ``dex run --plot``, the preview's charts) use this module
instead of the executor, so they show what the plan says.
"""

from __future__ import annotations

import numpy as np
from msgspec import Struct

from dexlang.compiled.ir import Comparison, ObjectDef, SensorExpr, ShapeKind, Transform
from dexlang.forces.transforms import rotate_wrench
from dexlang.plan import MoveRecord, Plan, StepBlock
from dexlang.runtime.sensors import condition_holds, condition_margins, read_values
from dexlang.runtime.world import weight_wrenches_object
from dexlang.sensors import SensorReadings

__all__ = [
    "environment_wrenches",
    "plan_environment_wrenches",
    "step_readings",
    "comparisons",
    "GuardSeries",
    "guard_series",
]


def _object(plan: Plan) -> ObjectDef:
    """The plan's object as far as its weight needs it (mass, centre of mass)."""
    obj = plan.object
    return ObjectDef(
        obj["name"],
        ShapeKind(obj["shape"]),
        float(obj["mass"]),
        np.asarray(obj["com"], float),
        Transform.identity(),
    )


def environment_wrenches(plan: Plan, block: StepBlock, rows: slice = slice(None)) -> np.ndarray:
    """The environment's wrench on the object (S, 6) at ``rows`` of ``block``, object frame,
    moment about its origin (N, N·m)."""
    rotation = block.object_rotation[rows]
    external = rotate_wrench(np.swapaxes(rotation, -1, -2), block.external_wrench[rows])
    return external - weight_wrenches_object(_object(plan), rotation)


def plan_environment_wrenches(plan: Plan) -> np.ndarray:
    """(steps, 6) the environment's wrench on the object at every step of the plan."""
    parts = [environment_wrenches(plan, b) for b in plan.blocks]
    return np.concatenate(parts) if parts else np.zeros((0, 6))


def step_readings(plan: Plan, block: StepBlock, rows: slice = slice(None)) -> SensorReadings:
    """The sensor readings at ``rows`` of ``block`` (contacts in the block's grasp order)."""
    slices = plan.hand.joint_slices
    return SensorReadings(
        object_wrench=environment_wrenches(plan, block, rows),
        contact_forces=block.force[rows],
        contact_normals=block.normal[rows],
        joint_torques=[block.joint_torques[rows][:, slices[i]] for i in block.contact_fingers],
        object_position=block.object_position[rows],
        finger_names=block.finger_names,
    )


def comparisons(expr: SensorExpr) -> list[Comparison]:
    """The comparisons of a condition, left to right."""
    if isinstance(expr, Comparison):
        return [expr]
    return [c for operand in expr.operands for c in comparisons(operand)]


class GuardSeries(Struct, frozen=True):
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


def guard_series(plan: Plan, move: MoveRecord) -> GuardSeries | None:
    """The sensor series of a guarded ``move``, None when the move has no guard or no steps."""
    if move.sensor is None or move.steps == 0:
        return None
    condition = move.sensor.condition
    parts = tuple(comparisons(condition))
    block, rows = plan.move_rows(move)
    readings = step_readings(plan, block, rows)
    return GuardSeries(
        move.index,
        condition,
        parts,
        block.t[rows],
        np.array([read_values(c, readings) for c in parts]),
        np.array([condition_holds(c, readings) for c in parts], dtype=bool),
        condition_margins(condition, readings),
    )

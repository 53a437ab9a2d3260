"""Checks before a grasp is used: nothing of the hand or the object starts inside the world.

A grasp that puts the object, a fingertip or a finger link inside a table or a hole block is
physically impossible; the penalty contact model would push back with an enormous force (a ball
40 mm inside a table: 800 N) and the plan would go on as if nothing were wrong.  So it is an
error at the grasp, with its source line.

Decisions: the object is checked at its declared pose (the program's first grasp; a later grasp
may find it pressed against a part on purpose, after a guarded contact).  The hand is checked at
every grasp: each finger of the grasp as the segments through its joint origins to the fingertip
centre (sampled every 2 mm) and its fingertip sphere; a penetration deeper than
:data:`START_TOLERANCE` is an error.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin

from dexlang.compiled.ir import GraspDef, HoleBlock, TablePlane
from dexlang.errors import PhysicsError
from dexlang.kinematics import HandModel, KinematicState
from dexlang.quantities import Physical
from dexlang.runtime.world import World, hole_block_signed_distance

__all__ = ["START_TOLERANCE", "check_grasp_against_environment", "finger_points"]

#: How deep (m) something may start inside the environment (round-off, not a tolerance).
START_TOLERANCE = 1e-6
_SAMPLE = 0.002


def finger_points(hand: HandModel, q: np.ndarray, finger: int) -> np.ndarray:
    """Points (M, 3) along finger ``finger``'s links (hand frame): every joint origin and the
    fingertip centre, the segments between them sampled every 2 mm."""
    pin.forwardKinematics(hand.model, hand.data, q)
    chain = [hand.data.oMi[j].translation.copy() for j in hand.joint_ids[finger]]
    tip, _ = hand.tip_poses_from_data([finger])
    chain.append(tip[0])
    points = [chain[0]]
    for a, b in itertools.pairwise(chain):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / _SAMPLE)))
        points.extend(a + (b - a) * (np.arange(1, n + 1) / n)[:, None])
    return np.array(points)


def _depths(part: TablePlane | HoleBlock, points: np.ndarray) -> np.ndarray:
    """Penetration (M,) of points into a part (m, <= 0 outside)."""
    if isinstance(part, TablePlane):
        return (part.point - points) @ part.normal
    local = (points - part.pose.position) @ part.pose.rotation
    return -hole_block_signed_distance(part, local)[0]


def check_grasp_against_environment(
    hand: HandModel, world: World, state: KinematicState, grasp: GraspDef, *, object_too: bool
) -> None:
    """Raise :class:`PhysicsError` (at the grasp) when the object (``object_too``), a fingertip or
    a finger link of the grasp starts inside an environment part."""
    if object_too:
        depth = world.penetration(state.object_position[None], state.object_rotation[None])[0]
        if depth > START_TOLERANCE:
            part = world.deepest_part(state.object_position, state.object_rotation)
            raise PhysicsError(
                f"the object starts inside '{part}'",
                span=world.object.span or grasp.span,
                hint=f"place the object at least {Physical(depth, 'length')} higher (or away from '{part}')",
                part=part,
                penetration=Physical(depth, "length"),
            )
    for k, finger in enumerate(state.contact_fingers):
        points = finger_points(hand, state.q, finger)
        radius = float(hand.tip_radius[finger])
        for part in world.parts:
            link = _depths(part, points)
            tip = _depths(part, points[-1:])[0] + radius
            depth = max(float(link.max()), tip)
            if depth > START_TOLERANCE:
                what = "fingertip" if tip >= link.max() else "finger"
                raise PhysicsError(
                    f"the {what} of '{hand.finger_names[finger]}' starts inside '{part.name}' with this grasp",
                    span=grasp.contacts[k].span or grasp.span,
                    hint="choose a contact the finger reaches from outside the environment, or move the object",
                    finger=hand.finger_names[finger],
                    part=part.name,
                    penetration=Physical(depth, "length"),
                )

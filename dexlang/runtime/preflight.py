"""Checks before a grasp is used: nothing of the hand or the object starts inside the world, and
no two fingertips start inside each other.

Two levels: :func:`check_object_start` needs no hand model (``dex check`` runs it on every
program); :func:`check_grasp_against_environment` and :func:`initial_grasp_report` load the hand
(Pinocchio) and are run by ``dex run`` at every grasp and by ``dex check --kinematics`` for the
program's first grasp.

A grasp that puts the object, a fingertip or a finger link inside a table or a hole block is
physically impossible; the penalty contact model would push back with an enormous force (a ball
40 mm inside a table: 800 N) and the plan would go on as if nothing were wrong.  So it is an
error at the grasp, with its source line.

Decisions: the object is checked at its declared pose (the program's first grasp; a later grasp
may find it pressed against a part on purpose, after a guarded contact).  The hand is checked at
every grasp: each finger of the grasp as the segments through its joint origins to the fingertip
centre (sampled every 2 mm) and its fingertip sphere; a penetration deeper than
:data:`START_TOLERANCE` is an error.

Two fingertips of a grasp starting inside each other are an error at the later of the two
contacts (the decision and the geometry: :mod:`dexlang.kinematics.fingertips`).
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import numpy as np

from dexlang.compiled.ir import GraspDef, HoleBlock, Program, TablePlane
from dexlang.errors import PhysicsError, SourceSpan
from dexlang.quantities import Physical
from dexlang.runtime.world import World, hole_block_signed_distance

if TYPE_CHECKING:
    from dexlang.kinematics import HandModel, KinematicState

__all__ = [
    "START_TOLERANCE",
    "check_object_start",
    "check_grasp_against_environment",
    "check_fingertips_apart",
    "finger_points",
    "initial_grasp_report",
]

#: How deep (m) something may start inside the environment (round-off, not a tolerance).
START_TOLERANCE = 1e-6
_SAMPLE = 0.002


def finger_points(hand: HandModel, q: np.ndarray, finger: int) -> np.ndarray:
    """Points (M, 3) along finger ``finger``'s links (hand frame): every joint origin and the
    fingertip centre, the segments between them sampled every 2 mm."""
    import pinocchio as pin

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


def check_object_start(
    world: World, position: np.ndarray, rotation: np.ndarray, fallback: SourceSpan | None = None
) -> None:
    """Raise :class:`PhysicsError` (at the object's definition, else ``fallback``) when the object
    at this pose (hand frame) starts inside an environment part (the parts as they really are,
    the hole's ``error`` applied)."""
    depth = world.penetration(position[None], rotation[None])[0]
    if depth > START_TOLERANCE:
        part = world.deepest_part(position, rotation)
        raise PhysicsError(
            f"the object starts inside '{part}'",
            span=world.object.span or fallback,
            hint=f"place the object at least {Physical(depth, 'length')} higher (or away from '{part}')",
            part=part,
            penetration=Physical(depth, "length"),
        )


def check_grasp_against_environment(
    hand: HandModel, world: World, state: KinematicState, grasp: GraspDef, *, object_too: bool
) -> None:
    """Raise :class:`PhysicsError` (at the grasp) when the object (``object_too``), a fingertip or
    a finger link of the grasp starts inside an environment part."""
    if object_too:
        check_object_start(world, state.object_position, state.object_rotation, grasp.span)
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


def check_fingertips_apart(hand: HandModel, state: KinematicState, grasp: GraspDef) -> None:
    """Raise :class:`PhysicsError` (at the later contact) when two fingertips of the grasp start
    inside each other (:mod:`dexlang.kinematics.fingertips`)."""
    from dexlang.kinematics.fingertips import FingertipPairs

    fingers = state.contact_fingers
    worst = FingertipPairs(np.asarray(hand.tip_radius, dtype=float)[list(fingers)]).worst(state.tip_centers)
    if worst is not None:
        i, j, overlap = worst
        a, b = hand.finger_names[fingers[i]], hand.finger_names[fingers[j]]
        raise PhysicsError(
            f"the fingertips of '{a}' and '{b}' start inside each other with this grasp",
            span=grasp.contacts[j].span or grasp.span,
            hint=f"move the contacts of '{a}' and '{b}' apart: the fingertips overlap by "
            f"{Physical(overlap, 'length')}",
            fingers=f"{a}, {b}",
            overlap=Physical(overlap, "length"),
        )


def initial_grasp_report(hand: HandModel, program: Program) -> list[str]:
    """The kinematic pre-flight of ``dex check --kinematics``: the program's first grasp at the
    object's declared pose - every contact reached within the joint limits, nothing of the hand or
    the object inside the environment - and, per finger in contact, the joint closest to a limit.

    Raises the :class:`PhysicsError` the first ``dex run`` step would raise; returns one line per
    finger otherwise (angles in deg, lengths in mm, as a person reads them)."""
    from dexlang.kinematics import initial_state

    if not program.moves:
        return []
    grasp = program.grasp_of(program.moves[0])
    world, pose = World(program.environment, program.object), program.object.pose
    check_object_start(world, pose.position, pose.rotation, grasp.span)  # before the hand: it needs none
    state = initial_state(hand, program.object, pose, grasp)
    check_grasp_against_environment(hand, world, state, grasp, object_too=False)
    check_fingertips_apart(hand, state, grasp)
    lines = [f"grasp '{grasp.name}' at the object's declared pose: every contact reached"]
    for finger in state.contact_fingers:
        q = state.q[hand.joint_slices[finger]]
        lo, hi = hand.limits[finger][:, 0], hand.limits[finger][:, 1]
        margins = np.minimum(q - lo, hi - q)
        j = int(np.argmin(margins))
        lines.append(
            f"  {hand.finger_names[finger]}: closest joint limit {hand.joint_names[finger][j]} "
            f"{float(margins[j]):.4f} rad away"
        )
    return lines

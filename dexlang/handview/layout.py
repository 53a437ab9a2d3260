"""A hand's layout from its Pinocchio model: where each finger starts, which way it points.

Everything is read from :class:`~dexlang.kinematics.HandModel` (the model the planner uses, so
chain hands and URDF hands alike) at the *zero pose*, every joint angle 0 - the pose in which a
hand definition is written (report sec. 3.2: ``h r_f,h = h r_b,h + A_b,h b r_f,b(theta)`` at
``theta = 0``):

* a finger's **base** is the origin of its first joint frame in ``C_h`` (for a chain hand the
  ``base at`` position, the first joint having no offset of its own; for a URDF hand the origin
  of the first joint on the way from the root link to the fingertip frame);
* its **direction** is the unit vector from the base to the fingertip centre (the origin of
  ``C_f``), and its **length** that distance;
* each joint's **axis** is its rotation axis in ``C_h`` at the zero pose (the angular part of
  the joint's column of the Pinocchio Jacobian), its range and torque limits as the model has
  them (rad, N·m).

A zero pose outside a joint's range is still the reference pose of the definition; the layout
says which joints it leaves (:attr:`FingerLayout.zero_outside`).
"""

from __future__ import annotations

import numpy as np
from msgspec import Struct, field

from dexlang.kinematics import HandModel

__all__ = ["JointLayout", "FingerLayout", "HandLayout", "hand_layout"]


class JointLayout(Struct, frozen=True):
    """One revolute joint: ``axis`` unit (3,) in ``C_h`` at the zero pose, ``limits`` [lo, hi]
    rad, ``torque_limits`` [lo, hi] N·m, ``origin`` (3,) m in ``C_h`` at the zero pose."""

    name: str
    axis: np.ndarray
    origin: np.ndarray
    limits: tuple[float, float]
    torque_limits: tuple[float, float]


class FingerLayout(Struct, frozen=True):
    """One finger at the zero pose (hand frame ``C_h``, m).

    ``base`` (3,) the first joint's origin; ``tip`` (3,) the fingertip centre; ``direction``
    (3,) unit from base to tip; ``length`` m; ``tip_radius`` m; ``joints`` base first;
    ``chain`` (jno + 1, 3) the joint origins then the tip, the finger's polyline.
    """

    name: str
    base: np.ndarray
    tip: np.ndarray
    direction: np.ndarray
    length: float
    tip_radius: float
    joints: tuple[JointLayout, ...]

    @property
    def chain(self) -> np.ndarray:
        return np.vstack([*(j.origin for j in self.joints), self.tip])

    @property
    def zero_outside(self) -> tuple[str, ...]:
        """The joints whose range does not contain 0 rad."""
        return tuple(j.name for j in self.joints if not j.limits[0] <= 0.0 <= j.limits[1])


class HandLayout(Struct, frozen=True):
    """A hand's fingers at the zero pose; ``sources`` where the values of a URDF hand came from
    (:attr:`HandModel.sources <dexlang.kinematics.HandModel>`, empty for other hands)."""

    name: str
    fingers: tuple[FingerLayout, ...]
    sources: dict[str, str] = field(default_factory=dict)

    @property
    def joint_count(self) -> int:
        return sum(len(f.joints) for f in self.fingers)


def _finger(hand: HandModel, i: int, q0: np.ndarray) -> FingerLayout:
    tip, _ = hand.fingertip_pose(q0, i)  # forward kinematics at q0: hand.data holds oMi
    origins = [np.array(hand.data.oMi[j].translation) for j in hand.joint_ids[i]]
    axes = hand.point_jacobian(q0, i, tip)[3:]  # angular part: each joint's axis in C_h
    offset = tip - origins[0]
    length = float(np.linalg.norm(offset))
    direction = offset / length if length > 0.0 else np.zeros(3)
    joints = tuple(
        JointLayout(
            name,
            axes[:, k] / np.linalg.norm(axes[:, k]),
            origins[k],
            (float(hand.limits[i][k, 0]), float(hand.limits[i][k, 1])),
            (float(hand.torque_limits[i][k, 0]), float(hand.torque_limits[i][k, 1])),
        )
        for k, name in enumerate(hand.joint_names[i])
    )
    return FingerLayout(
        hand.finger_names[i], origins[0], tip, direction, length, float(hand.tip_radius[i]), joints
    )


def hand_layout(hand: HandModel) -> HandLayout:
    """The layout of ``hand`` at the zero pose (see the module's conventions)."""
    q0 = np.zeros(hand.nq)
    return HandLayout(hand.name, tuple(_finger(hand, i, q0) for i in range(hand.fno)), dict(hand.sources))

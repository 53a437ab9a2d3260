"""A finger's reachable workspace: fingertip-centre positions over its joint ranges.

Each finger's joint box ``[lo_1, hi_1] x ... x [lo_jno, hi_jno]`` (the model's limits, rad) is
sampled on a regular grid that includes the limits themselves, ``n`` values per joint with
``n = max(2, floor(samples ** (1 / jno)))`` (so about ``samples`` configurations per finger,
3375 for the default 4000 and three joints), and each configuration's fingertip centre (the
origin of ``C_f``, report sec. 3.2) is computed by Pinocchio's forward kinematics of the
planner's :class:`~dexlang.kinematics.HandModel`.  The other fingers stay at zero: fingers are
separate branches from ``C_h`` and do not move each other's tips.

The grid is deterministic (no random sampling), so a picture is the same every time and the
boundary of the joint box - where the workspace's outline usually lies - is always sampled.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from msgspec import Struct

from dexlang.handview import DEFAULT_SAMPLES
from dexlang.kinematics import HandModel

__all__ = ["FingerWorkspace", "grid_size", "finger_workspace", "hand_workspace"]


class FingerWorkspace(Struct, frozen=True):
    """``configurations`` (N, jno) rad and the fingertip centres they reach, ``points`` (N, 3)
    m in ``C_h``."""

    finger: str
    configurations: np.ndarray
    points: np.ndarray


def grid_size(jno: int, samples: int = DEFAULT_SAMPLES) -> int:
    """Values per joint for a finger of ``jno`` joints and about ``samples`` configurations."""
    n = int(np.floor(samples ** (1.0 / jno) + 1e-9))
    return max(2, n)


def finger_workspace(hand: HandModel, i: int, samples: int = DEFAULT_SAMPLES) -> FingerWorkspace:
    """Finger ``i``'s fingertip centres over its joint-range grid (see the module)."""
    limits = hand.limits[i]
    n = grid_size(hand.jno[i], samples)
    axes = [np.linspace(lo, hi, n) for lo, hi in limits]
    configurations = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, hand.jno[i])
    q = np.zeros(hand.nq)
    points = np.empty((len(configurations), 3))
    sl = hand.joint_slices[i]
    for k, angles in enumerate(configurations):
        q[sl] = angles
        pin.forwardKinematics(hand.model, hand.data, q)
        points[k] = hand.tip_poses_from_data([i])[0][0]
    return FingerWorkspace(hand.finger_names[i], configurations, points)


def hand_workspace(hand: HandModel, samples: int = DEFAULT_SAMPLES) -> tuple[FingerWorkspace, ...]:
    """Every finger's workspace, in the hand's finger order."""
    return tuple(finger_workspace(hand, i, samples) for i in range(hand.fno))

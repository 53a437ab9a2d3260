"""Rotations and the cross-product matrix: the one implementation every stage uses (issue 11).

The report writes a cross product with the skew-symmetric matrix ``S(r)`` (sec. 3.2),
``S(r) w = r x w``, and the rotation by ``phi`` about a unit axis ``r`` as ``R(a, phi)``
(sec. 3.1), whose component formulas (with the report's sign errors corrected, see
:mod:`dexlang.motion.screw`) are Rodrigues' formula

    ``R(r, phi) = cos(phi) I + sin(phi) S(r) + (1 - cos(phi)) r r^T``.

Everything here is vectorised over leading axes (fingers, steps, angles) and uses numpy only.
Decision: this is a foundation module, not a kinematics one, because the motion stage (screw
motions) and the semantics stage (``rotation 30 deg about (0, 0, 1)``) need it and may not import
kinematics, and ``dex check`` must not import pinocchio; Pinocchio's ``skew``/``exp3`` and scipy's
``Rotation`` take one vector per call (or pay a quaternion round trip), where the runtime
evaluates thousands of poses per chunk in one numpy expression.  Angles are in rad.
"""

from __future__ import annotations

import numpy as np

__all__ = ["skew", "axis_angle_matrix", "rotation_between"]

# S(p) flattened row-major as a linear map of p: S(p).ravel() = p @ _SKEW_MAP.
_SKEW_MAP = np.zeros((3, 9))
_SKEW_MAP[2, 1] = -1.0
_SKEW_MAP[1, 2] = 1.0
_SKEW_MAP[2, 3] = 1.0
_SKEW_MAP[0, 5] = -1.0
_SKEW_MAP[1, 6] = -1.0
_SKEW_MAP[0, 7] = 1.0

#: Below this ``|a x b|`` two unit vectors count as parallel (or antiparallel).
_PARALLEL = 1e-12


def skew(r: np.ndarray) -> np.ndarray:
    """The report's ``S(r)`` (sec. 3.2): (..., 3) -> (..., 3, 3) with ``S(r) w = r x w``.

    One matrix product for any number of vectors (units: those of ``r``)."""
    r = np.asarray(r, dtype=float)
    return (r @ _SKEW_MAP).reshape(r.shape[:-1] + (3, 3))


def axis_angle_matrix(axis: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """The report's ``R(a, phi)`` (sec. 3.1): the rotation by ``angle`` (rad) about the unit
    ``axis``, ``cos I + sin S(r) + (1 - cos) r r^T`` (Rodrigues).

    ``axis`` (..., 3) must be a unit vector (it is not normalised here); ``axis[..., 0]`` and
    ``angle`` (...) broadcast together, e.g. one axis and N angles give (N, 3, 3); a scalar angle
    and one axis give (3, 3)."""
    r = np.asarray(axis, dtype=float)
    phi = np.asarray(angle, dtype=float)
    s, c = np.sin(phi)[..., None, None], np.cos(phi)[..., None, None]
    return c * np.eye(3) + s * skew(r) + (1.0 - c) * (r[..., :, None] * r[..., None, :])


def rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation (3, 3) taking the unit vector ``a`` (3,) onto the unit vector ``b``.

    About ``k = a x b`` by the angle between them: Rodrigues with ``sin = |k|`` and
    ``cos = c = a . b``, ``R = c I + S(k) + (1 - c) / |k|^2 k k^T`` (no trigonometry, and no
    cancellation near ``b = -a``, where ``1 + c`` would lose digits).  For ``b = -a`` (no
    smallest rotation) half a turn about ``a x e_x`` (``a x e_y`` where ``a`` is near ``e_x``),
    e.g. about ``z`` for ``a = e_x``.  Written for one pair of vectors at a time: a few
    microseconds, a quarter of Pinocchio's ``exp3`` of the rotation vector."""
    ax, ay, az = np.asarray(a, dtype=float).tolist()
    bx, by, bz = np.asarray(b, dtype=float).tolist()
    k = np.array([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])
    c = ax * bx + ay * by + az * bz
    s2 = float(k @ k)
    if s2 < _PARALLEL**2:
        if c > 0:
            return np.eye(3)
        helper = np.array([1.0, 0.0, 0.0]) if abs(ax) < 0.9 else np.array([0.0, 1.0, 0.0])
        perp = np.cross([ax, ay, az], helper)
        return axis_angle_matrix(perp / np.linalg.norm(perp), np.pi)
    return c * np.eye(3) + skew(k) + ((1.0 - c) / s2) * (k[:, None] * k[None, :])

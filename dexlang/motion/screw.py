"""Screw motions of the object, report sec. 3.1.

A screw motion is a rotation by ``phi`` about the axis ``a: x = p + u r`` (unit direction
``r``, point ``p``, both in the object frame ``C_o`` at the motion's start) together with a
translation ``s`` along ``r``.  The report gives the new object location as

    h r'_o,h = h r_o,h + A_o,h t(a, phi) + A_o,h (s r),        A'_o,h = A_o,h R(a, phi)

with ``t`` and ``R`` written out component-wise (``s phi = sin phi``, ``c phi = cos phi``,
``v phi = 1 - cos phi``).  :func:`screw_translation` and :func:`screw_rotation` are those
formulas (``t`` component by component, ``R`` in the Rodrigues form its components expand to),
with three sign errors of the printed report corrected (decision, tested against an
independent axis-angle form in ``tests/motion``):

* ``R[0, 2]`` is ``r_y s phi + r_x r_z v phi`` and ``R[2, 0]`` is ``-r_y s phi + r_x r_z v phi``
  (the report prints ``- r_x r_z v phi`` in both, which is not a rotation: ``R R^T != I``);
* ``t_z`` is ``(r_y p_x - r_x p_y) s phi + (-r_y r_z p_y + r_y^2 p_z - r_x r_z p_x + r_x^2 p_z) v phi``
  (the report prints it with the opposite sign, inconsistent with its ``t_x`` and ``t_y``).

With these, ``R`` is Rodrigues' formula and ``t(a, phi) = (I - R(a, phi)) p``: the
displacement of the object origin by the rotation about an axis that does not pass through it.
All functions are vectorised over a leading axis of angles.
"""

from __future__ import annotations

import numpy as np

from dexlang.rotations import axis_angle_matrix

__all__ = ["screw_translation", "screw_rotation", "screw_pose"]


def screw_translation(point: np.ndarray, direction: np.ndarray, phi: np.ndarray | float) -> np.ndarray:
    """``t(a, phi)`` of report sec. 3.1: (N, 3) for N angles (or (3,) for a scalar angle), m."""
    px, py, pz = point
    rx, ry, rz = direction
    phi_arr = np.asarray(phi, dtype=float)
    s, v = np.sin(phi_arr), 1.0 - np.cos(phi_arr)
    t = np.stack(
        [
            (rz * py - ry * pz) * s - (rx * rz * pz - rz**2 * px + rx * ry * py - ry**2 * px) * v,
            (rx * pz - rz * px) * s - (ry * rz * pz - rz**2 * py + rx * ry * px - rx**2 * py) * v,
            (ry * px - rx * py) * s + (-ry * rz * py + ry**2 * pz - rx * rz * px + rx**2 * pz) * v,
        ],
        axis=-1,
    )
    return t


def screw_rotation(direction: np.ndarray, phi: np.ndarray | float) -> np.ndarray:
    """``R(a, phi)`` of report sec. 3.1: (N, 3, 3) for N angles (or (3, 3) for a scalar).

    The corrected component formulas are ``c phi I + s phi [r]x + v phi r r^T`` (Rodrigues):
    :func:`dexlang.rotations.axis_angle_matrix`, the one implementation of it.
    """
    return axis_angle_matrix(direction, phi)


def screw_pose(
    start_position: np.ndarray,
    start_rotation: np.ndarray,
    point: np.ndarray,
    direction: np.ndarray,
    phi: np.ndarray | float,
    s: np.ndarray | float,
) -> tuple[np.ndarray, np.ndarray]:
    """The object pose ``(h r'_o,h, A'_o,h)`` after the screw motion (report sec. 3.1).

    ``point`` and ``direction`` are in the object frame at the start; ``phi`` (rad) and ``s``
    (m) broadcast together.  Returns positions (..., 3) and rotations (..., 3, 3).
    """
    phi_arr, s_arr = np.broadcast_arrays(np.asarray(phi, float), np.asarray(s, float))
    t = screw_translation(point, direction, phi_arr)
    local = t + s_arr[..., None] * direction
    positions = start_position + local @ start_rotation.T
    rotations = start_rotation @ screw_rotation(direction, phi_arr)
    return positions, rotations

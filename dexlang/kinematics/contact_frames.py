"""Contact frames ``C_o_i`` / ``C_t_i`` and the contact angle ``gamma_i`` (report sec. 3.3, 3.4).

Sec. 3.3: the contact frame on a surface is the rotation that takes ``z = (0, 0, 1)`` to the
outward unit normal ``n`` about the axis ``d = (z x n) / sin(delta)`` by ``delta = acos(z . n)``:
``A = R(d, delta)``.  Its columns are the frame's x, y, z axes, z being the normal.  Where
``n = -z`` the axis is undefined; there the rotation by pi about x is taken (the limit along
the ``x`` meridian).

Sec. 3.4: ``gamma_i`` is the angle between the x axes of ``C_t_i`` and ``C_o_i`` and
``A_o,t = [[cos g, sin g, 0], [sin g, -cos g, 0], [0, 0, -1]]``.  The report writes
``gamma = acos(x_t . x_o)``, which loses the sign; here ``gamma = atan2(x_o . y_t, x_o . x_t)``
in (-pi, pi], so that ``A_o,t`` is exactly ``A_t,h^T A_o,h`` when the normals are antiparallel
(its columns are the axes of ``C_o_i`` in ``C_t_i``) and ``|gamma|`` is the report's value.
"""

from __future__ import annotations

import numpy as np

__all__ = ["normal_frames", "contact_angles", "contact_rotation_ot"]

_ANTIPODE = 1e-280


_FLIP_Z = np.array([1.0, 1.0, -1.0])
_EZ = np.array([0.0, 0.0, 1.0])
_D = np.diag(_FLIP_Z)
_D_FLIP = np.diag([1.0, -1.0, -1.0])
# A_o,t (row-major) = cos g * _OT_MAP[0] + sin g * _OT_MAP[1] + _OT_CONST.
_PHASE = np.array([0.0, np.pi / 2])
_OT_MAP = np.array([[1.0, 0, 0, 0, -1.0, 0, 0, 0, 0], [0, 1.0, 0, 1.0, 0, 0, 0, 0, 0]])
_OT_CONST = np.array([0, 0, 0, 0, 0, 0, 0, 0, -1.0])


def normal_frames(n: np.ndarray) -> np.ndarray:
    """``R(d, delta)`` taking z to each unit normal: (m, 3) -> (m, 3, 3) (report sec. 3.3).

    Rodrigues' formula with ``k = z x n``, ``c = z . n``: ``R = I + S(k) + S(k)^2 / (1 + c)``,
    evaluated as the product of two reflections ``R = D - v (D v)^T / (1 + c)`` with
    ``v = z + n`` and ``D = diag(1, 1, -1)`` (same matrix, fewer operations).  Only ``n = -z``
    itself (``1 + c`` below 1e-280) takes the pi-about-x fallback.
    """
    n = np.asarray(n, dtype=float)
    v = n + _EZ
    nz = n[:, 2]
    # 1 + c without cancellation near n = -z: 1 + c = (nx^2 + ny^2) / (1 - c) for c < 0.
    c1 = np.where(nz >= 0.0, v[:, 2], (n[:, 0] ** 2 + n[:, 1] ** 2) / (1.0 - np.minimum(nz, 0.0)))
    v[:, 2] = c1
    flip = c1 < _ANTIPODE
    if flip.any():
        c1 = np.where(flip, 1.0, c1)
    out = _D - (v / c1[:, None])[:, :, None] * (v * _FLIP_Z)[:, None, :]
    if flip.any():
        out[flip] = _D_FLIP
    return out


def contact_angles(x_t: np.ndarray, y_t: np.ndarray, x_o: np.ndarray) -> np.ndarray:
    """Signed ``gamma_i`` (m,) from the hand-frame axes ``x_t``, ``y_t`` of ``C_t`` and ``x_o`` of ``C_o``."""
    return np.arctan2((x_o * y_t).sum(axis=1), (x_o * x_t).sum(axis=1))


def contact_rotation_ot(gamma: np.ndarray) -> np.ndarray:
    """The report's ``A_o,t`` (m, 3, 3) for contact angles ``gamma`` (m,) (sec. 3.4)."""
    g = np.asarray(gamma, dtype=float)
    cs = np.cos(g[:, None] - _PHASE)  # (cos g, sin g)
    return (cs @ _OT_MAP + _OT_CONST).reshape(-1, 3, 3)

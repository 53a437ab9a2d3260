"""Wrench transforms ``T_a,b`` and ``T~_a,b`` of report sec. 4.2.

A wrench ``(f, m)`` known in frame ``a`` (moment about ``a``'s origin) is re-expressed in
frame ``b`` (moment about ``b``'s origin) by

    ``T_a,b = [[A_a,b, 0], [S(b r_a,b) A_a,b, A_a,b]]``         (6 x 6)

where ``A_a,b`` rotates ``a`` components into ``b`` components and ``b r_a,b`` is the origin of
``a`` seen from ``b``.  ``S(r)`` is the cross-product matrix, ``S(r) v = r x v``
(:func:`dexlang.rotations.skew`).  With a contact matrix ``Q_i`` the reduced transform is
``T~_a,b = T_a,b Q_i`` (6 x cmod_i).
All functions broadcast over leading axes (fingers, steps).
"""

from __future__ import annotations

import numpy as np

from dexlang.rotations import skew

__all__ = ["wrench_transform", "reduced_wrench_transform", "rotate_wrench"]


def wrench_transform(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """``T_a,b`` (..., 6, 6) from ``A_a,b`` (..., 3, 3) and ``b r_a,b`` (..., 3)."""
    a = np.asarray(rotation, dtype=float)
    t = np.zeros(a.shape[:-2] + (6, 6))
    t[..., :3, :3] = a
    t[..., 3:, 3:] = a
    t[..., 3:, :3] = skew(translation) @ a
    return t


def reduced_wrench_transform(rotation: np.ndarray, translation: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``T~_a,b = T_a,b Q`` (..., 6, cmod) for a contact matrix ``Q`` (6, cmod)."""
    return wrench_transform(rotation, translation) @ q


def rotate_wrench(rotation: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """Rotate wrenches (..., 6) by ``A`` (..., 3, 3) without moving the moment's reference point."""
    w = np.asarray(wrench, dtype=float)
    a = np.asarray(rotation, dtype=float)
    f = np.einsum("...ij,...j->...i", a, w[..., :3])
    m = np.einsum("...ij,...j->...i", a, w[..., 3:])
    return np.concatenate([f, m], axis=-1)

"""Small batched spatial-algebra helpers used throughout the kinematic core.

The report writes cross products with the skew-symmetric operator ``S(r)`` (sec. 3.2):
``S(r) w = r x w``.  Everything here is vectorised over leading axes so that all fingers of a
hand are handled by one numpy call.
"""

from __future__ import annotations

import numpy as np

__all__ = ["skew", "skew_batch", "axis_angle_matrix"]

# S(p) flattened row-major as a linear map of p: S(p).ravel() = p @ _SKEW_MAP.
_SKEW_MAP = np.zeros((3, 9))
_SKEW_MAP[2, 1] = -1.0
_SKEW_MAP[1, 2] = 1.0
_SKEW_MAP[2, 3] = 1.0
_SKEW_MAP[0, 5] = -1.0
_SKEW_MAP[1, 6] = -1.0
_SKEW_MAP[0, 7] = 1.0


def skew(r: np.ndarray) -> np.ndarray:
    """The report's ``S(r)`` (sec. 3.2) of one vector (3,): a (3, 3) matrix with ``S(r) w = r x w``."""
    return (np.asarray(r, dtype=float) @ _SKEW_MAP).reshape(3, 3)


def skew_batch(r: np.ndarray) -> np.ndarray:
    """``S(r)`` of many vectors: (..., 3) -> (..., 3, 3), one matrix product."""
    r = np.asarray(r, dtype=float)
    return (r @ _SKEW_MAP).reshape(r.shape[:-1] + (3, 3))


def axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """The report's ``R(a, phi)`` (sec. 3.1) for a unit axis: Rodrigues' rotation matrix."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    s = skew(a)
    return np.eye(3) + np.sin(angle) * s + (1.0 - np.cos(angle)) * (s @ s)

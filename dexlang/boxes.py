"""The corners of axis-aligned boxes: the one enumeration every stage uses (issue 11).

A force area given as a wrench box ``[lo, hi]`` (fx, fy, fz, mx, my, mz in
N and N·m) is the convex hull of its corners (report sec. 5, the task polyeder ``EA``; sec. 7:
``2^6 = 64`` or ``2^3 = 8`` vectors), and the insertion sweeps of sec. 7 start from
the corners of an error box (m, rad).  A box with ``k`` axes of non-zero width has ``2^k``
distinct corners; which axes count is the caller's choice (each stage has its own tolerance),
so :func:`box_corners` takes the axes and :func:`wide_axes` finds them.

Decision: the corners are ordered as ``itertools.product((0, 1), repeat=k)`` over the axes in
the order given, the first axis varying slowest, ``lo`` before ``hi`` (for ascending axes and
``lo < hi`` this is the rows' lexicographic order, as ``np.unique`` sorts them); a corner's
coordinate is ``lo + 1 * (hi - lo)``, as the compiler and the runtime have always computed it
(it may differ from ``hi`` in the last bit; the plans' bindings at tied margins follow that
bit, so the exact ``hi`` would relabel some of them).  A foundation module (numpy only): the
compiler, the forces, the insertion sweeps and the runtime need it, and the compiler is the
lowest of them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["box_corners", "wide_axes"]


def wide_axes(lo: ArrayLike, hi: ArrayLike, tol: float = 0.0) -> np.ndarray:
    """The axes (ascending ints) on which ``hi - lo > tol`` for any of the boxes ``[lo, hi]``
    (..., n); ``tol`` in the boxes' units."""
    width = np.asarray(hi, dtype=float) - np.asarray(lo, dtype=float)
    return np.flatnonzero((width.reshape(-1, width.shape[-1]) > tol).any(axis=0))


def box_corners(lo: ArrayLike, hi: ArrayLike, axes: Sequence[int] | np.ndarray | None = None) -> np.ndarray:
    """The ``2^k`` corners (..., 2^k, n) of the boxes ``[lo, hi]`` (..., n, broadcast together)
    over the ``k`` given ``axes`` (all ``n`` when None), every other axis at ``lo``.

    Corner ``j`` takes ``hi`` on ``axes[i]`` where bit ``k - 1 - i`` of ``j`` is set."""
    lo, hi = np.broadcast_arrays(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float))
    picked = np.arange(lo.shape[-1]) if axes is None else np.asarray(axes, dtype=int).reshape(-1)
    k = picked.size
    bits = ((np.arange(2**k)[:, None] >> np.arange(k - 1, -1, -1)) & 1).astype(bool)  # (2^k, k)
    corners = np.repeat(lo[..., None, :], 2**k, axis=-2)
    corners[..., picked] = lo[..., None, picked] + bits * (hi - lo)[..., None, picked]
    return corners

"""Fingertips against each other: two fingertip spheres of a grasp must not overlap.

The report's fingertips are hemispheres (sec. 3.2) and it does not consider fingers touching
each other.  dexlang decides: two fingertips are spheres of their tip radii about their centres
(the back half lies inside the finger's last link anyway), and a grasp whose fingertips overlap
by more than :data:`TIP_OVERLAP_TOL` is physically impossible - at its start (two contacts at
one point, or side by side closer than their radii: :func:`dexlang.runtime.preflight.check_fingertips_apart`)
and at any step of a move as the fingertips roll
(:class:`~dexlang.kinematics.rolling.RollingIntegrator`'s per-step checks).
"""

from __future__ import annotations

import numpy as np

__all__ = ["TIP_OVERLAP_TOL", "FingertipPairs"]

#: How far (m) two fingertips may overlap: round-off, not a tolerance.
TIP_OVERLAP_TOL = 1e-6


class FingertipPairs:
    """Every pair ``(first[p], second[p])`` of ``n`` fingertips of radii ``radii`` (m)."""

    def __init__(self, radii: np.ndarray) -> None:
        radii = np.asarray(radii, dtype=float)
        self.first, self.second = np.triu_indices(len(radii), 1)
        self._reach = radii[self.first] + radii[self.second]

    def overlaps(self, centres: np.ndarray) -> np.ndarray:
        """(..., P) how far (m) each pair of fingertips overlaps (negative: apart), from the
        centres (..., n, 3), hand frame."""
        gaps = np.linalg.norm(centres[..., self.first, :] - centres[..., self.second, :], axis=-1)
        return self._reach - gaps

    def collide(self, centres: np.ndarray) -> np.ndarray:
        """(...) whether any two fingertips overlap by more than :data:`TIP_OVERLAP_TOL`."""
        return np.asarray((self.overlaps(centres) > TIP_OVERLAP_TOL).any(axis=-1))

    def worst(self, centres: np.ndarray) -> tuple[int, int, float] | None:
        """The two fingertips ``(i, j)`` of one configuration (centres (n, 3)) that overlap the
        most and by how much (m), when that is more than :data:`TIP_OVERLAP_TOL`; else None."""
        overlaps = self.overlaps(centres)
        if not overlaps.size or overlaps.max() <= TIP_OVERLAP_TOL:
            return None
        k = int(np.argmax(overlaps))
        return int(self.first[k]), int(self.second[k]), float(overlaps[k])

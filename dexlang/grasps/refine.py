"""Local refinement of a promising candidate: a Hooke-Jeeves pattern search on its ranges.

The report maximises the grasp's margin over the internal forces with the Hooke-Jeeves pattern
search (sec. 6.3); the same search, one level up, moves the contacts: it maximises a
candidate's task margin over the coordinates of the ranges its grasps use (each range scaled
to [0, 1], so that one step means the same share of every range), from the candidate, with
exploratory moves of ``h`` along each coordinate, pattern moves while they gain, and ``h``
halved down to ``h_min`` (:func:`dexlang.forces.methods.hooke_jeeves.hooke_jeeves`).  Points
outside the ranges are never taken; a candidate the objective rejects counts as ``-inf``.
The choices (``grasp best of``) stay as the candidate has them.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from dexlang.forces.methods.hooke_jeeves import hooke_jeeves
from dexlang.grasps.space import Candidate, GraspSpace

__all__ = ["refine", "REFINE_STEP", "REFINE_MIN_STEP", "REFINE_EVALUATIONS"]

#: The first step (share of each range), the last, and the most objective evaluations per seed.
REFINE_STEP = 1.0 / 8.0
REFINE_MIN_STEP = 1.0 / 64.0
REFINE_EVALUATIONS = 48


def refine(
    space: GraspSpace,
    seed: Candidate,
    objective: Callable[[Candidate], float],
    *,
    h0: float = REFINE_STEP,
    h_min: float = REFINE_MIN_STEP,
    max_evals: int = REFINE_EVALUATIONS,
) -> tuple[Candidate, float, int]:
    """The best candidate the pattern search finds from ``seed`` for ``objective`` (to be
    maximised; ``-inf`` for a rejected candidate), its value and the evaluations used."""
    active = space.active(seed)
    if not active:
        return seed, objective(seed), 1
    full = space.coordinates(seed)

    def at(x: np.ndarray) -> Candidate:
        point = full.copy()
        point[active] = x
        return space.with_coordinates(seed, point)

    def value(x: np.ndarray) -> float:
        if np.any(x < -1e-12) or np.any(x > 1.0 + 1e-12):
            return -np.inf
        return objective(at(x))

    x, best, evaluations = hooke_jeeves(value, full[active], h0, h_min, max_evals=max_evals)
    return at(x), float(best), evaluations

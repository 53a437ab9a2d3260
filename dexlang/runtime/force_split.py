"""The split of each contact force into manipulation and grasp parts, report sec. 4.3.

``f = f_p + f_h`` with ``f_p = G* (-w_ext)`` (the manipulation force: compensates the external
wrench) and ``f_h = N lambda`` (the grasp force: internal, ``G f_h = 0``).  For display and
the plan both are given as hand-frame force vectors per contact.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from dexlang.forces import ContactSpec, ForceResult
from dexlang.forces.contact_models import force_selector
from dexlang.forces.grip import contact_to_hand, grip_matrix, right_inverse

__all__ = ["force_split_hand"]


def force_split_hand(
    state, result: ForceResult, wrench_object: np.ndarray, specs: Sequence[ContactSpec]
) -> tuple[np.ndarray, np.ndarray]:
    """``(f_p, f_h)``, each (n, 3) hand frame N, for one step of the kinematic ``state``."""
    positions = np.asarray(state.contact_points_object)[None]
    rotations = np.asarray(state.contact_rotations)[None]
    g_star, _ = right_inverse(grip_matrix(positions, rotations, specs))
    f_p = g_star[0] @ (-np.asarray(wrench_object))
    to_hand = contact_to_hand(rotations, np.asarray(state.object_rotation)[None])[0]
    manipulation = np.zeros((len(specs), 3))
    start = 0
    for i, spec in enumerate(specs):
        fi = f_p[start : start + spec.cmod]
        manipulation[i] = to_hand[i] @ force_selector(spec.model) @ fi
        start += spec.cmod
    return manipulation, np.asarray(result.forces_hand) - manipulation

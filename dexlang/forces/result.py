"""The result of a force computation for one motion step (typed; the plan's owner writes it)."""

from __future__ import annotations

from typing import Any

import numpy as np
from msgspec import Struct, field

__all__ = ["ForceResult", "Violation"]


class Violation(Struct, frozen=True):
    """A constraint the step's forces break: by how much, in its own unit.

    ``contact`` is the contact's index in the grasp (``-1``: none); ``constraint`` the row's
    name (``cone x+``, ``fmax``, ``tau_max j2``, ``cone`` for a true cone, ...); ``excess`` how
    far the value lies beyond the limit (> 0) in ``unit`` (``N`` or ``N*m``); ``vertex`` the
    force-area vertex where it is worst (the last vertex is the step's actual wrench).
    """

    contact: int
    constraint: str
    excess: float
    unit: str
    vertex: int


class ForceResult(Struct):
    """Forces, torques and the quality of one step's grasp (SI units).

    ``lambda_`` (ndim,) internal forces for the actual wrench in basis ``lambda_basis`` (see
    :mod:`dexlang.forces.internal_basis`); ``margin`` the sec. 6.3 measure ``d(lambda)`` over the
    whole force area (row-normalised, N; negative when infeasible); ``binding`` the constraint
    that attains it: ``{"finger", "row", "row_name", "vertex"}`` (``finger`` the contact's index,
    ``row`` within the contact's block of ``H``); ``forces_hand`` (n, 3) force exerted BY each
    finger ON the object for the actual wrench, hand frame, N; ``torque_normal`` (n,) the
    torsional moment about the outward normal (0 for models without torsion); ``joint_torques``
    per contact ``tau_i = D_i f_i`` N·m; ``external_wrench_hand`` (6,) the step's actual external
    wrench in hand-frame components, moment about the object origin; ``contact_forces`` per
    contact the contact-frame components ``f_i``; ``manipulation_forces`` the same for
    ``f_p = -G* w`` alone (sec. 4.3), so ``contact_forces - manipulation_forces`` is the grasp
    force ``f_h = N lambda``; ``manipulation_hand`` (n, 3) the force part of ``f_p`` in the
    hand frame (N), so ``forces_hand - manipulation_hand`` is the grasp force's; ``actual_margin``
    the same distance measure for the actual wrench
    only; ``equilibrium_residual`` ``|G f + w_ext|`` scaled (0 when the wrench can be balanced);
    ``violations`` what an infeasible step breaks (empty when feasible); ``details``
    method-specific numbers (iterations, stability interval, ...).

    ``margin`` always means the sec. 6.3 measure evaluated at the method's ``lambda``; for
    methods that judge by the true cones (``planning``, ``socp``) ``feasible`` is the method's
    own verdict and ``margin`` can then be slightly negative (the pyramid is inscribed in the
    cone); their own optimum is in ``details``.
    """

    method: str
    feasible: bool
    lambda_: np.ndarray
    lambda_basis: str
    margin: float
    binding: dict[str, Any]
    forces_hand: np.ndarray
    torque_normal: np.ndarray
    joint_torques: list[np.ndarray]
    external_wrench_hand: np.ndarray
    message: str
    contact_forces: list[np.ndarray] = field(default_factory=list)
    manipulation_forces: list[np.ndarray] = field(default_factory=list)
    manipulation_hand: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    actual_margin: float = float("nan")
    equilibrium_residual: float = 0.0
    violations: tuple[Violation, ...] = ()
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def ndim(self) -> int:
        return int(np.asarray(self.lambda_).size)

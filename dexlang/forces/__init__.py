"""The force core of dexlang: contact models, grip matrix, force areas and force planners.

Implements the report's sec. 4 (contact models, grip matrix ``G``, ``G*``, null matrix ``N``,
``D = J^T T~``), sec. 5 (grasp force planning over force areas), sec. 6 (linearised
constraints ``H f >= g``, the max-min optimisation of the internal force by Hooke-Jeeves) and,
beyond the report, the exact robust optimum as a linear programme (default) and the true
cones as a second-order cone programme.

Public API::

    from dexlang.forces import ContactSpec, StepGeometry, ForceResult, solve_step, solve_steps, METHODS

Conventions (details in each module): SI units; contact frames with z the object's OUTWARD
normal, finger forces push into the object (``f_z <= 0``); wrenches ``(f, m)`` with the moment
about the object origin; equilibrium ``G f + w_ext = 0``; ``lambda`` in the pairwise-squeeze
basis (N) for PF grasps of 2-4 fingers, orthonormal otherwise; margins are row-normalised
distances in ``lambda`` space.
"""

from dexlang.forces.contact_models import ContactSpec
from dexlang.forces.geometry import StepGeometry
from dexlang.forces.result import ForceResult
from dexlang.forces.solve import ALL_METHODS, METHODS, prepare, solve_step, solve_steps

__all__ = [
    "ContactSpec",
    "StepGeometry",
    "ForceResult",
    "solve_step",
    "solve_steps",
    "prepare",
    "METHODS",
    "ALL_METHODS",
]

"""The force core of dexlang: grip matrix, force areas, internal-force methods, advice.

Implements the report's sec. 4 (grip matrix ``G``, its right inverse ``G*``, null matrix ``N``,
``D = J^T T~``; contact models live in :mod:`dexlang.contacts`), sec. 5 (grasp force planning
over force areas), sec. 6 (linearised constraints ``H f >= g``, the max-min optimisation of the
internal force by Hooke-Jeeves) and, beyond the report, the exact robust optimum as a linear
programme (default), the true cones as a second-order cone programme and the best internal
force that follows the load linearly.  Methods: :mod:`dexlang.forces.methods`.

Public API (loaded on first use, so that listing the methods needs no numerics)::

    from dexlang.forces import ContactSpec, StepGeometry, ForceResult, solve_step, solve_steps

Conventions (details in each module): SI units; contact frames with z the object's OUTWARD
normal, finger forces push into the object (``f_z <= 0``); wrenches ``(f, m)`` with the moment
about the object origin; equilibrium ``G f + w_ext = 0``; ``lambda`` in the pairwise-squeeze
basis (N) for PF grasps of 2-4 fingers, else in a basis orthonormal in the contact-force
metric; margins are row-normalised distances of the grasp force, in newtons.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__all__ = [
    "ContactSpec",
    "StepGeometry",
    "StepBatch",
    "ForceResult",
    "Violation",
    "prepare",
    "solve_batch",
    "solve_step",
    "solve_steps",
    "advise",
    "Advice",
]

_HOME = {
    "ContactSpec": "dexlang.contacts",
    "StepGeometry": "dexlang.forces.geometry",
    "StepBatch": "dexlang.forces.batch",
    "prepare": "dexlang.forces.batch",
    "ForceResult": "dexlang.forces.result",
    "Violation": "dexlang.forces.result",
    "solve_batch": "dexlang.forces.solve",
    "solve_step": "dexlang.forces.solve",
    "solve_steps": "dexlang.forces.solve",
    "advise": "dexlang.forces.advice",
    "Advice": "dexlang.forces.advice",
}


def __getattr__(name: str) -> Any:
    if name in _HOME:
        return getattr(import_module(_HOME[name]), name)
    raise AttributeError(f"module 'dexlang.forces' has no attribute {name!r}")

"""The interface of an internal-force method (report sec. 5-6)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from msgspec import Struct

if TYPE_CHECKING:
    from dexlang.forces.batch import StepBatch

__all__ = ["ForceMethod", "MethodSolution"]


class MethodSolution(Struct):
    """What a method returns for a batch of ``S`` steps.

    ``lam`` (S, ndim): the internal force for each step's actual wrench.  ``lam_vertices``
    (S, K + 1, ndim): the internal force at each force-area vertex, for methods whose internal
    force follows the load (``None``: the same ``lam`` holds for every vertex, report sec. 5
    Rule 3).  ``verdict`` (S,): the method's own feasibility for methods that judge by the true
    cones rather than the linearised rows (``None``: the sign of the sec. 6.3 margin decides).
    ``details``: per step, method-specific numbers for the plan (iterations, intervals, ...).
    """

    lam: np.ndarray
    details: list[dict[str, Any]]
    lam_vertices: np.ndarray | None = None
    verdict: np.ndarray | None = None


class ForceMethod(ABC):
    """An internal-force method.  ``name`` is how users select it (``dex run --method``)."""

    name: str
    #: One line for help texts.
    summary: str
    #: Which constraint set the verdict uses: the linearised pyramid of sec. 6.1 or the true cones.
    cones: Literal["pyramid", "true"] = "pyramid"

    @abstractmethod
    def solve(self, batch: StepBatch, options: dict[str, Any]) -> MethodSolution:
        """Choose the internal forces of every step of ``batch``."""

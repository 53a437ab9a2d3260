"""The exact robust optimum of sec. 6.3 as a linear programme (batched dual simplex; default).

The report maximises ``d(lambda) = min_k d_k`` with a pattern search because ``d`` is neither
linear nor differentiable; in epigraph form (maximise ``t`` subject to ``a_r . lambda - t >=
b_r``, rows collapsed over the force area's vertices, :mod:`dexlang.forces.force_area`) it is
a plain LP in ``ndim + 1`` variables, solved exactly for every step at once by
:func:`dexlang.forces.robust_lp.solve_maxmin`.

Ties: the max-min optimum is often attained on a whole face; among the maximisers the method
picks the least total normal grip force ``sum_i |f_z,i|`` of ``f_h = N lambda`` (the report's
security idea: no more squeeze than needed) through a secondary objective of relative weight
``tie_break`` (default 1e-7), small enough that the margin itself is unchanged.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from dexlang.forces.methods.base import ForceMethod, MethodSolution
from dexlang.forces.robust_lp import solve_maxmin

if TYPE_CHECKING:
    from dexlang.forces.batch import StepBatch

__all__ = ["LPMethod", "METHOD", "least_force_objective"]


def least_force_objective(batch: StepBatch, eps: float) -> np.ndarray | None:
    """``c`` (S, ndim) of the tie-break: ``eps`` times the unit direction of ``sum_i N[f_z,i, :]``."""
    if not eps or batch.ndim == 0:
        return None
    lay = batch.layout
    rows = [lay.col[i].start + sp.kind.normal for i, sp in enumerate(lay.specs)]
    c = batch.n[:, rows, :].sum(axis=1)
    nrm = np.linalg.norm(c, axis=1, keepdims=True)
    return eps * c / np.where(nrm > 0, nrm, 1.0)


class LPMethod(ForceMethod):
    """The exact max-min LP."""

    name = "lp"
    summary = "the exact robust optimum of sec. 6.3 as a linear programme (default)"

    def solve(self, batch: StepBatch, options: dict[str, Any]) -> MethodSolution:
        sys = batch.system
        b = np.where(sys.finite, sys.b, -np.inf)
        sol = solve_maxmin(sys.a, b, c=least_force_objective(batch, options.get("tie_break", 1e-7)))
        details = [
            {"iterations": int(sol.iterations[k]), "unbounded": bool(sol.unbounded[k])}
            for k in range(batch.steps)
        ]
        return MethodSolution(sol.lam, details)


METHOD = LPMethod()

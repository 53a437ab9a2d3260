"""A test-only force method in one file: the max-min LP of sec. 6.3 solved per step by
``scipy.optimize.linprog`` (HiGHS) instead of the batched dual simplex.  Registering it proves the
method seam (docs/extending.md) and cross-checks the default method."""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import linprog

from dexlang.forces.batch import StepBatch
from dexlang.forces.methods.base import ForceMethod, MethodSolution


class HighsMethod(ForceMethod):
    """max t s.t. a_r . lambda - t >= b_r, one HiGHS LP per step."""

    name = "highs"
    summary = "the sec. 6.3 max-min LP by scipy's HiGHS, step by step (test method)"

    def solve(self, batch: StepBatch, options: dict[str, Any]) -> MethodSolution:
        sys = batch.system
        lams, details = [], []
        for k in range(batch.steps):
            fin = sys.finite[k]
            a, b = sys.a[k][fin], sys.b[k][fin]
            cost = np.zeros(batch.ndim + 1)
            cost[-1] = -1.0
            bound = 1e3 * max(1.0, float(np.abs(b).max(initial=0.0)))
            res = linprog(
                cost,
                A_ub=np.hstack([-a, np.ones((len(a), 1))]),
                b_ub=-b,
                bounds=[(-bound, bound)] * batch.ndim + [(None, None)],
                method="highs",
            )
            lams.append(res.x[:-1])
            details.append({"status": int(res.status)})
        return MethodSolution(np.array(lams).reshape(batch.steps, batch.ndim), details)


#: Registered by the tests that use it, only while they run (tests/forces/test_forces_method_registry.py).
METHOD = HighsMethod()

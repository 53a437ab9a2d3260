"""The true friction cones: the robust most-stable internal force as a second-order cone programme.

Beyond the report.  With the true cones of sec. 4.1 instead of the pyramids of sec. 6.1 the
robust problem is

    maximise t  over (lambda, t)  s.t. for every vertex k of EA and contact i, with
    f = f_p^k + N lambda:
        | (f_x, f_y) | <= mu_i |f_z| - sqrt(1 + mu_i^2) t      (distance to the cone side >= t)
        f_max,i - |f_z| >= t                                   (distance to the bottom face >= t)
        (|f_z| - |m_z| / mu_n,i) / sqrt(2) >= t                 (SF torsion, in newtons)
        (+-D_r f -+ tau_lim) / |D_r| >= t                       (joint torque rows)

i.e. ``t`` is the report's stability ``Psi`` (sec. 5) over the whole force area, maximised
exactly: the optimum is an upper bound for the sec. 5 planner's ``psi_max``.  Unlike the
linear constraints the cone constraints do not collapse over vertices (they are not affine),
so there is one 3-dimensional second-order cone per (vertex, contact).  Solved with clarabel
(interior point).  ``t >= 0`` means every vertex is held inside the true cones.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from msgspec import Struct

from dexlang.forces.force_area import manipulation_forces
from dexlang.forces.methods.base import ForceMethod, MethodSolution

if TYPE_CHECKING:
    from dexlang.forces.batch import StepBatch

__all__ = ["SOCPResult", "solve_true_cones", "SOCPMethod", "METHOD"]


class SOCPResult(Struct):
    """``lam`` the internal force, ``t`` the optimal true-cone stability (N), solver ``status``."""

    lam: np.ndarray
    t: float
    status: str


def solve_true_cones(batch: StepBatch, torques: bool = True, verbose: bool = False) -> SOCPResult:
    """Solve the true-cone robust problem for the single step in ``batch``."""
    import clarabel
    from scipy import sparse

    lay = batch.layout
    nd = batch.ndim
    nv = nd + 1
    f_p = manipulation_forces(batch.g_star, batch.vertices)[0]  # (K, m)
    nmat = batch.n[0]
    lin_a, lin_b = [], []
    soc_a, soc_b = [], []

    def row_of(coef_lam: np.ndarray, coef_t: float) -> np.ndarray:
        return np.concatenate([coef_lam, [coef_t]])

    for i, spec in enumerate(lay.specs):
        cs = lay.col[i]
        ni = nmat[cs]  # (cmod, nd)
        fpi = f_p[:, cs]  # (K, cmod)
        dist, dist_rhs = spec.kind.distance_rows(spec)  # distance rows  L f - l >= 0, in N
        for k in range(f_p.shape[0]):
            # in the s = b - A x >= 0 form:  L (f_p + N lam) - l - t >= 0
            for row, rhs in zip(dist, dist_rhs, strict=True):
                lin_a.append(row_of(-(row @ ni), 1.0))
                lin_b.append(row @ fpi[k] - rhs)
            for cone in spec.kind.cones(spec):
                nz, fz0 = ni[cone.normal], fpi[k, cone.normal]
                a, b = cone.tangent
                q = np.sqrt(1.0 + spec.mu**2)
                soc_a.append(np.vstack([row_of(spec.mu * nz, q), row_of(-ni[a], 0.0), row_of(-ni[b], 0.0)]))
                soc_b.append(np.array([-spec.mu * fz0, fpi[k, a], fpi[k, b]]))
            if torques and lay.jno[i]:
                d = batch.d_maps[i][0]
                r = lay.row[i]
                nf = r.stop - r.start - 2 * lay.jno[i]
                lo = batch.gvec[0, r.start + nf : r.start + nf + lay.jno[i]]
                hi = -batch.gvec[0, r.start + nf + lay.jno[i] : r.stop]
                tau0 = d @ fpi[k]
                dn = d @ ni
                for j in range(lay.jno[i]):
                    nrm = np.linalg.norm(d[j]) or 1.0
                    if np.isfinite(lo[j]):  # (tau - lo)/nrm - t >= 0
                        lin_a.append(row_of(-dn[j] / nrm, 1.0))
                        lin_b.append((tau0[j] - lo[j]) / nrm)
                    if np.isfinite(hi[j]):
                        lin_a.append(row_of(dn[j] / nrm, 1.0))
                        lin_b.append((hi[j] - tau0[j]) / nrm)
    a_rows = [np.array(lin_a).reshape(-1, nv)] + soc_a
    b_rows = [np.array(lin_b)] + soc_b
    a_matrix = sparse.csc_matrix(np.vstack(a_rows))
    b_vector = np.concatenate(b_rows)
    cones = [clarabel.NonnegativeConeT(len(lin_b))] + [clarabel.SecondOrderConeT(3)] * len(soc_a)
    q = np.zeros(nv)
    q[-1] = -1.0
    p = sparse.csc_matrix((nv, nv))
    settings = clarabel.DefaultSettings()
    settings.verbose = verbose
    solver = clarabel.DefaultSolver(p, q, a_matrix, b_vector, cones, settings)
    sol = solver.solve()
    x = np.array(sol.x)
    return SOCPResult(x[:nd], float(x[nd]), str(sol.status))


class SOCPMethod(ForceMethod):
    """The true-cone optimum, step by step (clarabel)."""

    name = "socp"
    summary = "the true friction cones as a second-order cone programme (beyond the report)"
    cones = "true"

    def solve(self, batch: StepBatch, options: dict[str, Any]) -> MethodSolution:
        lams, details, ok = [], [], []
        for k in range(batch.steps):
            r = solve_true_cones(batch.subset(np.array([k])), **options)
            lams.append(r.lam)
            details.append({"true_cone_margin": r.t, "status": r.status})
            ok.append(r.t >= 0)
        return MethodSolution(np.array(lams).reshape(batch.steps, batch.ndim), details, verdict=np.array(ok))


METHOD = SOCPMethod()

"""The exact best internal force that follows the load linearly, lambda(w) = lambda_0 + K w (beyond the report).

The report's Rule 3 asks for *one* internal force that compensates every wrench of the force
area (sec. 5), so the grip must be set for the worst case.  A hand whose controller adapts the
squeeze to the measured load (the object's F/T sensor or the contact forces) can do better: let
the internal force be an affine function of the external wrench,

    lambda(w) = lambda_0 + K c(w),      c(w) = coordinates of w in the force area's affine hull,

and choose ``lambda_0`` and the gain ``K`` (ndim x d, ``d`` the dimension of the area) to
maximise the least margin over the vertices.  Because the row distances of sec. 6.3 are affine
in ``lambda`` and ``lambda(w_k)`` is linear in ``(lambda_0, K)``, this is still an LP:

    maximise t  s.t.  a_r . (lambda_0 + K c_k) - t >= b_r,k   for every row r and vertex k,

in ``ndim (1 + d) + 1`` variables, solved exactly by the same batched dual simplex as ``lp``
(:func:`dexlang.forces.robust_lp.solve_maxmin`).  The rows no longer collapse over the vertices
(one row per row and vertex).  By convexity the margin at the vertices bounds it over the whole
area (``lambda(w)`` is affine, every row affine in ``w``).  ``K = 0`` is feasible, so the
optimum is never below ``lp``'s: the difference is what the grasp gains when the internal force
may follow the load.  The plan's ``lambda`` is ``lambda(w)`` for the step's actual wrench.

Coordinates: the vertices (moments divided by the grip's size ``L``, so that N and N·m are
commensurable) are centred and projected on the principal directions of their spread
(singular values above 1e-9 of the largest), each coordinate scaled to ``[-1, 1]`` over the
vertices; ``K`` is then in newtons per unit of that coordinate.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from dexlang.forces.methods.base import ForceMethod, MethodSolution
from dexlang.forces.robust_lp import solve_maxmin

if TYPE_CHECKING:
    from dexlang.forces.batch import StepBatch

__all__ = ["AdaptiveMethod", "METHOD", "adaptive_system", "area_coordinates"]

_RANK_TOL = 1e-9


def area_coordinates(vertices: np.ndarray, length: float) -> np.ndarray:
    """``c_k`` (K, d): the vertices' coordinates in their affine hull (see the module's docstring)."""
    scaled = np.array(vertices, dtype=float)
    scaled[:, 3:] /= length
    centred = scaled - scaled.mean(axis=0)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    d = int((s > _RANK_TOL * max(float(s[0]) if s.size else 0.0, 1e-300)).sum())
    coords = centred @ vt[:d].T
    return coords / np.maximum(np.abs(coords).max(axis=0), 1e-300)


def adaptive_system(
    batch: StepBatch, idx: np.ndarray, coords: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The LP of the steps ``idx`` (their area coordinates ``coords``, all of one dimension ``d``):
    rows ``a`` (S, R K, ndim (d + 1)) over ``(lambda_0, vec K)``, right-hand sides ``b`` (S, R K)
    (``-inf`` for rows without a bound) and ``ck`` (S, K, d + 1) = ``(1, c_k)`` per vertex."""
    sys = batch.system
    ck = np.concatenate([np.ones((len(idx), batch.vertices.shape[1], 1)), np.stack(coords)], axis=2)
    # rows (r, k): [a_r, a_r (x) c_k] . (lambda_0, vec K) - t >= b_r,k
    a = np.einsum("srn,skj->srknj", sys.a[idx], ck).reshape(len(idx), -1, batch.ndim * ck.shape[2])
    b = np.where(sys.finite[idx][..., None], sys.b_all[idx], -np.inf).reshape(len(idx), -1)
    return a, b, ck


class AdaptiveMethod(ForceMethod):
    """The best affine internal-force law over the force area (an LP)."""

    name = "adaptive"
    summary = "the exact best internal force that follows the load linearly (beyond the report)"

    def solve(self, batch: StepBatch, options: dict[str, Any]) -> MethodSolution:
        nd, k_count = batch.ndim, batch.vertices.shape[1]
        lam_vertices = np.zeros((batch.steps, k_count, nd))
        details: list[dict[str, Any]] = [{} for _ in range(batch.steps)]
        coords = [area_coordinates(batch.vertices[s], float(batch.length[s])) for s in range(batch.steps)]
        for d in sorted({c.shape[1] for c in coords}):
            idx = np.array([s for s in range(batch.steps) if coords[s].shape[1] == d])
            a, b, ck = adaptive_system(batch, idx, [coords[s] for s in idx])
            sol = solve_maxmin(a, b)
            gains = sol.lam.reshape(len(idx), nd, d + 1)  # column 0: lambda_0, then K
            lam_vertices[idx] = np.einsum("snj,skj->skn", gains, ck)
            for j, s in enumerate(idx):
                details[s] = {
                    "area_dimension": d,
                    "t": float(sol.t[j]),
                    "lambda_0": gains[j, :, 0].tolist(),
                    "gain": gains[j, :, 1:].tolist(),
                    "iterations": int(sol.iterations[j]),
                    "unbounded": bool(sol.unbounded[j]),
                }
        return MethodSolution(lam_vertices[:, -1].copy(), details, lam_vertices=lam_vertices)


METHOD = AdaptiveMethod()

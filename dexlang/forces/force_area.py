"""Force areas (report sec. 5) and the robust constraint system (sec. 6.3 with Rule 3).

* ``EA`` is the convex hull of the external wrench vertices ``w_k`` (object frame, moment about
  the object origin), ``ES = {-w_k}`` the compensating object forces, ``MS = G*(ES)`` the
  manipulation forces ``f_p^k = -G* w_k`` and ``MA = CH(MS)``.
* One internal force ``lambda`` must hold for every wrench of ``EA`` (Rule 3, range
  compensation).  For one wrench the linearised system is (sec. 6.3)
  ``H N lambda >= g + H G* w``.

Why the vertices suffice
------------------------
The right-hand side ``g + H G* w`` is affine in ``w``.  Any ``w`` in ``EA`` is a convex
combination ``sum_k theta_k w_k`` (``theta_k >= 0``, ``sum theta_k = 1``), so row by row
``(g + H G* w)_r = sum_k theta_k (g + H G* w_k)_r <= max_k (g + H G* w_k)_r``.  A ``lambda``
that satisfies every row at every vertex satisfies it everywhere in ``EA``; conversely the
vertices are in ``EA``.  (This is false for the true cones' margins only in the sense that they
are concave, not affine, in ``w``; feasibility over ``EA`` still follows from the vertices by
convexity of the cones.)  Hence the robust problem over all ``K`` vertices collapses, row by row,
to **one worst-case right-hand side** ``rhs_r = max_k (g + H G* w_k)_r`` and the robust LP has
only as many rows as the single-wrench one.

Row normalisation
-----------------
``d_k`` of sec. 6.3 is made a geometric distance, in newtons, of the grasp force
``f_h = N lambda``: each row ``r`` is divided by ``|(H N)_r|_M = sqrt(a_r M^-1 a_r^T)`` with
``M = N^T W N``, so ``d_r(lambda) = ((H N)_r lambda - rhs_r) / |(H N)_r|_M`` is the signed
distance from ``f_h`` to the row's hyperplane in contact-force space, measured with the
weights ``W`` (1 for force components, ``1/mu_n^2`` for an SF torsion, i.e. a torsion counted
by the normal force it needs).  It does not depend on the basis of the null space (squeeze or
orthonormal: the same margin and the same optimal grasp force).  Rows that ``lambda`` cannot
move (``|(H N)_r| ~ 0``) are divided by ``|H_r W^-1/2|`` instead (a distance in contact-force
space, measured with the same weights), or left as they are when that is zero too.
"""

from __future__ import annotations

import numpy as np
from msgspec import Struct

__all__ = [
    "manipulation_forces",
    "RobustSystem",
    "robust_system",
    "interior_points",
]


def manipulation_forces(g_star: np.ndarray, wrenches: np.ndarray) -> np.ndarray:
    """``f_p^k = G* (-w_k)`` (S, K, m) for ``G*`` (S, m, 6) and wrenches (S, K, 6) or (K, 6)."""
    w = np.asarray(wrenches, dtype=float)
    if w.ndim == 2:
        return -np.einsum("smj,kj->skm", g_star, w)
    return -np.einsum("smj,skj->skm", g_star, w)


class RobustSystem(Struct):
    """The normalised robust system ``A lambda - t >= b`` for a batch of steps.

    ``a`` (S, R, ndim) and ``b`` (S, R): normalised rows and worst-case right-hand sides;
    ``b_all`` (S, R, K) the per-vertex normalised right-hand sides; ``worst_vertex`` (S, R)
    the vertex giving each row's worst case; ``norms`` (S, R) the divisors; ``finite`` (S, R)
    rows with a finite right-hand side (infinite torque limits are ignored)."""

    a: np.ndarray
    b: np.ndarray
    b_all: np.ndarray
    worst_vertex: np.ndarray
    norms: np.ndarray
    finite: np.ndarray

    def margins(self, lam: np.ndarray) -> np.ndarray:
        """``d_r(lambda)`` (S, R) at the worst vertex (``+inf`` for ignored rows)."""
        return np.einsum("srn,sn->sr", self.a, lam) - self.b

    def objective(self, lam: np.ndarray) -> np.ndarray:
        """``d(lambda) = min_r min_k d_r,k(lambda)`` (S,)."""
        return self.margins(lam).min(axis=-1)

    def vertex_margins(self, lam_vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row margins (S, R) and the vertex attaining each (S, R) when the internal force
        depends on the wrench: ``lam_vertices`` (S, K, ndim) is the internal force at each
        vertex, ``d_r = min_k (a_r . lambda_k - b_r,k)`` (``+inf`` for ignored rows)."""
        per_vertex = np.einsum("srn,skn->srk", self.a, lam_vertices) - self.b_all
        worst = per_vertex.argmin(axis=-1)
        margins = np.take_along_axis(per_vertex, worst[..., None], axis=-1)[..., 0]
        return np.where(self.finite, margins, np.inf), worst


def _metric_inverse(n: np.ndarray, metric: np.ndarray | None) -> np.ndarray | None:
    """``(N^T W N)^-1`` (S, ndim, ndim) for the contact-space weights ``W = diag(metric)``:
    lengths of internal forces are measured as ``|N lambda|_W`` whatever basis ``N`` is."""
    if metric is None or n.shape[-1] == 0:
        return None
    nw = n * np.asarray(metric, dtype=float)[:, None]
    gram = np.swapaxes(n, -1, -2) @ nw
    try:  # the basis has full column rank: a plain inverse (cheap for ndim x ndim)
        return np.linalg.inv(gram)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(gram, hermitian=True)


def _row_norms(hn: np.ndarray, minv: np.ndarray | None) -> np.ndarray:
    """``|(H N)_r|`` in the dual metric: ``sqrt(a_r M^-1 a_r^T)`` (plain Euclidean without one)."""
    if minv is None:
        return np.sqrt(np.einsum("...rn,...rn->...r", hn, hn))
    return np.sqrt(np.maximum(np.einsum("...rn,...nk,...rk->...r", hn, minv, hn), 0.0))


def _contact_row_norms(h: np.ndarray, metric: np.ndarray | None) -> np.ndarray:
    """``|H_r|`` in the dual of the contact-force metric, ``|H_r W^-1/2|`` (plain without one):
    the divisor of rows that ``lambda`` cannot move, a distance in newtons again."""
    if metric is None:
        return np.linalg.norm(h, axis=-1)
    return np.linalg.norm(h / np.sqrt(np.asarray(metric, dtype=float)), axis=-1)


def robust_system(
    h: np.ndarray,
    g: np.ndarray,
    n: np.ndarray,
    g_star: np.ndarray,
    wrenches: np.ndarray,
    tiny: float = 1e-12,
    metric: np.ndarray | None = None,
) -> RobustSystem:
    """Build :class:`RobustSystem` from ``H`` (S,R,m), ``g`` (S,R), ``N`` (S,m,ndim),
    ``G*`` (S,m,6) and the vertices ``w_k`` ((K,6) shared or (S,K,6) per step).

    ``metric`` (m,): weights of the contact-force components in the length of an internal
    force (see :attr:`~dexlang.forces.grip.ContactLayout.metric`); with it the row distances
    are distances of the grasp force ``f_h = N lambda`` in newtons, independent of the basis."""
    w = np.asarray(wrenches, dtype=float)
    if h.shape[0] == 1:
        return _robust_system_one(h[0], g[0], n[0], g_star[0], w[0] if w.ndim == 3 else w, tiny, metric)
    hn = h @ n
    hg = h @ g_star
    hgw = hg @ w.T if w.ndim == 2 else hg @ np.swapaxes(w, -1, -2)
    rhs = g[..., None] + hgw
    nrm = _row_norms(hn, _metric_inverse(n, metric))
    hnrm = _contact_row_norms(h, metric)
    scale = np.maximum(np.abs(hn).max(axis=(-1, -2), keepdims=True, initial=0.0), 1e-300)[..., 0]
    div = np.where(nrm > tiny * scale, nrm, np.where(hnrm > 0, hnrm, 1.0))
    finite = np.isfinite(g)
    b_all = rhs / div[..., None]
    worst = b_all.argmax(axis=-1)
    b = np.take_along_axis(b_all, worst[..., None], axis=-1)[..., 0]
    return RobustSystem(a=hn / div[..., None], b=b, b_all=b_all, worst_vertex=worst, norms=div, finite=finite)


def _robust_system_one(
    h: np.ndarray,
    g: np.ndarray,
    n: np.ndarray,
    g_star: np.ndarray,
    w: np.ndarray,
    tiny: float,
    metric: np.ndarray | None = None,
) -> RobustSystem:
    """:func:`robust_system` for a single step with 2-D arrays (same result, less overhead)."""
    hn = h @ n
    rhs = (h @ g_star) @ w.T
    rhs += g[:, None]
    nrm = _row_norms(hn, _metric_inverse(n, metric))
    small = nrm <= tiny * max(float(np.abs(hn).max()) if hn.size else 0.0, 1e-300)
    if small.any():
        hnrm = _contact_row_norms(h, metric)
        nrm = np.where(small, np.where(hnrm > 0, hnrm, 1.0), nrm)
    b_all = rhs / nrm[:, None]
    worst = b_all.argmax(axis=1)
    b = b_all[np.arange(b_all.shape[0]), worst]
    return RobustSystem(
        a=(hn / nrm[:, None])[None],
        b=b[None],
        b_all=b_all[None],
        worst_vertex=worst[None],
        norms=nrm[None],
        finite=np.isfinite(g)[None],
    )


def interior_points(vertices: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` random points (count, 6) strictly inside the convex hull of ``vertices``
    (random Dirichlet convex combinations)."""
    theta = rng.dirichlet(np.ones(len(vertices)), size=count)
    return theta @ np.asarray(vertices, dtype=float)

"""The report's Hooke-Jeeves pattern search for the internal force (sec. 6.3, refs. [17], [23], [24]).

Maximises ``d(lambda) = min_r (a_r . lambda - b_r)`` (rows normalised and collapsed over the
force-area vertices, see :mod:`dexlang.forces.force_area`), a continuous, piecewise linear,
non-differentiable function, from an arbitrary start point (which need not be feasible).

The classic method: *exploratory moves* along each search direction in turn (+h, then -h,
keeping any improvement), then *pattern moves* ``x_p = x + (x - x_base)`` for as long as the
exploration around ``x_p`` keeps improving; when the exploration around the base fails the step
``h`` is halved, down to ``h_min``.

On a max-min function plain coordinate search stalls on *ridges* (several active rows meet
along a line no search direction follows: every move lowers one of them); on the 6-dimensional
null space of a four-finger grasp it stopped at a negative margin where the optimum is +0.145 N.
Two documented extensions keep the method a pattern search and remove the stall:

1. *continuation on a smoothed objective*: first maximise ``softmin_tau(z) = -tau log sum
   exp(-z/tau)`` (smooth, concave, ``min z - tau log R <= softmin_tau <= min z``) for
   ``tau = h0/10, h0/100, ...``, each level warm-started from the previous one;
2. *rotated restarts*: after the final classic run on ``d`` itself, restart from the end point
   with the direction set rotated (a fixed sequence of random orthonormal frames) and step
   ``h0 / 4``; stop after ``restarts`` consecutive restarts that gain less than ``h_min``.

Each evaluation of ``d`` is vectorised over all rows (and so all force-area vertices).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from msgspec import Struct

from dexlang.forces.methods.base import ForceMethod, MethodSolution

if TYPE_CHECKING:
    from dexlang.forces.batch import StepBatch

__all__ = ["HJResult", "hooke_jeeves", "softmin", "maximise_min_distance", "HookeJeevesMethod", "METHOD"]


class HJResult(Struct):
    """``x`` the best point, ``value`` its objective, ``evaluations`` and ``restarts`` used."""

    x: np.ndarray
    value: float
    evaluations: int
    restarts: int


def hooke_jeeves(
    fun,
    x0: np.ndarray,
    h0: float,
    h_min: float,
    directions: np.ndarray | None = None,
    max_evals: int = 100_000,
) -> tuple[np.ndarray, float, int]:
    """Maximise ``fun`` from ``x0``: classic Hooke-Jeeves with direction set ``directions``
    (rows; default the coordinate axes).  Returns ``(x, f(x), evaluations)``."""
    x0 = np.asarray(x0, dtype=float)
    dirs = np.eye(x0.size) if directions is None else np.asarray(directions, dtype=float)
    evals = 0

    def f(x: np.ndarray) -> float:
        nonlocal evals
        evals += 1
        return float(fun(x))

    def explore(x: np.ndarray, fx: float, h: float) -> tuple[np.ndarray, float]:
        x = x.copy()
        for d in dirs:
            for sgn in (1.0, -1.0):
                xt = x + sgn * h * d
                ft = f(xt)
                if ft > fx:
                    x, fx = xt, ft
                    break
        return x, fx

    base, fb = x0.copy(), f(x0)
    h = float(h0)
    while h >= h_min and evals < max_evals:
        x, fx = explore(base, fb, h)
        if fx > fb:
            while evals < max_evals:  # pattern moves
                xp = x + (x - base)
                base, fb = x, fx
                x, fx = explore(xp, f(xp), h)
                if fx <= fb:
                    break
        else:
            h *= 0.5
    return base, fb, evals


def softmin(z: np.ndarray, tau: float) -> float:
    """``-tau log sum exp(-z / tau)``: a smooth concave lower bound of ``min z`` within
    ``tau log len(z)``."""
    m = z.min()
    return float(m - tau * np.log(np.exp(-(z - m) / tau).sum()))


def maximise_min_distance(
    a: np.ndarray,
    b: np.ndarray,
    x0: np.ndarray | None = None,
    h0: float | None = None,
    h_min: float | None = None,
    restarts: int = 6,
    seed: int = 0,
    smoothing_levels: int = 6,
    max_evals: int = 400_000,
) -> HJResult:
    """Maximise ``min_r (a_r . x - b_r)`` for ``a`` (R, n), ``b`` (R,) by Hooke-Jeeves.

    ``h0`` defaults to ``max |b|`` (the problem's force scale), ``h_min`` to ``1e-9 h0``; the
    start point to the origin (no internal force).

    Ridges: besides the rotated restarts (module docstring), the search is first run on the
    smoothed objective ``softmin_tau`` for ``tau = h0 10^-1 ... 10^-smoothing_levels`` (warm
    started from level to level; a smooth concave function has no ridge on which coordinate
    search can stall), then on the true ``d`` itself."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    n = a.shape[1]
    if n == 0:
        return HJResult(np.zeros(0), float(np.min(-b)) if b.size else np.inf, 0, 0)
    scale = float(np.max(np.abs(b))) if b.size else 1.0
    scale = scale if scale > 0 else 1.0
    h0 = scale if h0 is None else float(h0)
    h_min = 1e-9 * h0 if h_min is None else float(h_min)
    fun = lambda x: np.min(a @ x - b)  # noqa: E731
    x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
    evals = 0
    h = h0
    for level in range(1, smoothing_levels + 1):
        tau = h0 * 10.0 ** (-level)
        x, _, e = hooke_jeeves(
            lambda z, tau=tau: softmin(a @ z - b, tau),
            x,
            h,
            max(h_min, 1e-3 * tau),
            max_evals=max_evals - evals,
        )
        evals += e
        h = max(10 * tau, h_min)
    x, fx, e = hooke_jeeves(fun, x, h, h_min, max_evals=max_evals - evals)
    evals += e
    rng = np.random.default_rng(seed)
    quiet = 0
    used = 0
    while quiet < restarts and evals < max_evals:
        q, _ = np.linalg.qr(rng.normal(size=(n, n)))
        xn, fn, e = hooke_jeeves(fun, x, h0 / 4, h_min, directions=q.T, max_evals=max_evals - evals)
        evals += e
        used += 1
        if fn > fx + h_min:
            x, fx, quiet = xn, fn, 0
        else:
            quiet += 1
    return HJResult(x, fx, evals, used)


def _whitening(n: np.ndarray, metric: np.ndarray) -> np.ndarray:
    """``L^-T`` with ``L L^T = N^T W N``: ``lambda = L^-T mu`` makes ``|N lambda|_W = |mu|``."""
    if n.shape[-1] == 0:
        return np.zeros((0, 0))
    chol = np.linalg.cholesky(np.einsum("mi,m,mj->ij", n, metric, n))
    return np.linalg.inv(chol).T


class HookeJeevesMethod(ForceMethod):
    """The report's sec. 6.3 method, step by step."""

    name = "hooke-jeeves"
    summary = "the report's Hooke-Jeeves pattern search (sec. 6.3)"

    def solve(self, batch: StepBatch, options: dict[str, Any]) -> MethodSolution:
        sys = batch.system
        lams, details = [], []
        for k in range(batch.steps):
            fin = sys.finite[k]
            # search in coordinates where the margin's metric is Euclidean (mu = L^T lambda,
            # L L^T = N^T W N), so the pattern steps are isotropic; map the result back
            whiten = _whitening(batch.n[k], batch.layout.metric)
            r = maximise_min_distance(sys.a[k][fin] @ whiten, sys.b[k][fin], **options)
            lams.append(whiten @ r.x)
            details.append({"evaluations": r.evaluations, "restarts": r.restarts})
        return MethodSolution(np.array(lams).reshape(batch.steps, batch.ndim), details)


METHOD = HookeJeevesMethod()

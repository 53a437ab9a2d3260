"""The exact robust optimum: sec. 6.3's max-min problem as a linear programme (epigraph form).

Problem, per step (rows already normalised and collapsed over the force-area vertices, see
:mod:`dexlang.forces.force_area`)::

    maximise t   over (lambda, t)   subject to   a_r . lambda - t >= b_r,   r = 1..R

Its optimum ``t*`` is ``max_lambda d(lambda)`` of sec. 6.3 over the whole force area.  The
report judged the problem out of reach of the simplex method because ``d`` is neither linear
nor differentiable; in epigraph form it is a plain LP in ``ndim + 1`` variables.

Solver: a **batched dual simplex** (all steps advance together as numpy arrays).  The LP dual
is ``min -b^T y  s.t.  A^T y = 0, sum y = 1, y >= 0``: a basis is ``ndim + 1`` rows whose
multipliers ``y`` are a convex combination of their normals ``a_r`` that sums to zero.  Adding
``ndim + 1`` artificial rows whose normals are a regular simplex (``e_1..e_n`` and
``-(e_1+..+e_n)/sqrt(n)``) with right-hand side ``-L`` (``L`` huge, never binding) gives a dual
feasible starting basis, so no phase 1 is needed.  Each iteration solves the ``(n+1) x (n+1)``
active system for the vertex ``x = (lambda, t)``, lets the most violated row enter (Dantzig)
and the ratio test choose the leaving row; after ``4 R`` iterations a step switches to
Bland's rule, which cannot cycle.  At termination every row is satisfied by ``x`` (primal
feasibility) and ``y >= 0`` (dual feasibility): ``x`` is optimal, exactly (a basic solution),
not to a search tolerance.  A final artificial row with ``y > 0`` means the internal force is
unbounded in some direction (no finite constraint limits it).

Ties: the max-min optimum is often attained on a whole face (several ``lambda`` give the same
margin).  :func:`dexlang.forces.solve.solve_steps` adds a tiny secondary objective ``c . lambda``
(least total normal grip force, relative weight 1e-7) so that the answer is the least squeeze
among the maximisers; only the dual start weights change, and ``t`` is unchanged.

:func:`linprog_stacked` is the reference: ``scipy.optimize.linprog`` (HiGHS) on the *stacked*
problem with one row per (constraint, vertex), ``R K`` rows, as a direct transcription would be.
"""

from __future__ import annotations

import numpy as np
from msgspec import Struct

__all__ = ["LPSolution", "solve_maxmin", "linprog_stacked"]


class LPSolution(Struct):
    """Batched LP result: ``lam`` (S, ndim), ``t`` (S,), ``basis`` (S, ndim+1) row indices
    (``>= R`` are artificial), ``y`` (S, ndim+1) dual weights, ``iterations`` (S,),
    ``unbounded`` (S,) bool, ``converged`` (S,) bool."""

    lam: np.ndarray
    t: np.ndarray
    basis: np.ndarray
    y: np.ndarray
    iterations: np.ndarray
    unbounded: np.ndarray
    converged: np.ndarray


def _artificial(n: int) -> np.ndarray:
    art = np.zeros((n + 1, n))
    art[:n] = np.eye(n)
    art[n] = -1.0 / np.sqrt(n)
    return art


_ART_CACHE: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def _art_start(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Artificial rows ``[art, -1]`` (d, d), the inverse of that basis and its dual weights."""
    if n not in _ART_CACHE:
        mb = np.concatenate([_artificial(n), -np.ones((n + 1, 1))], axis=1)
        y = np.full(n + 1, 1.0 / (n + np.sqrt(n)))
        y[n] = np.sqrt(n) / (n + np.sqrt(n))
        _ART_CACHE[n] = (mb, np.linalg.inv(mb), y)
    return _ART_CACHE[n]


def _start_weights(n: int, c: np.ndarray | None) -> np.ndarray:
    """Dual weights of the artificial basis for the objective ``t + c . lam``: the solution of
    ``-art^T y = c``, ``sum y = 1`` (non-negative while ``c`` is small)."""
    mb0, _binv0, y0 = _art_start(n)
    if c is None:
        return y0.copy() if np.ndim(y0) == 1 else y0
    rhs = np.concatenate([-np.atleast_2d(c), np.ones((np.atleast_2d(c).shape[0], 1))], axis=1)
    # columns of mb0^T are the rows [art_r, -1]; equations art^T y = -c and -1^T y = -1
    y = np.linalg.solve(np.concatenate([mb0[:, :n].T, np.ones((1, n + 1))]), rhs.T).T
    if (y < 0).any():
        raise ValueError("secondary objective too large for the artificial start basis")
    return y[0] if np.ndim(c) == 1 else y


def _solve_one(
    a: np.ndarray, b: np.ndarray, tol: float, big: float, max_iter: int | None, c: np.ndarray | None = None
) -> LPSolution:
    """The same dual simplex for ONE step, with the basis inverse kept by rank-one updates
    (row ``l`` of the basis replaced by row ``j``: ``B^-1 <- B^-1 - B^-1 e_l (w - e_l)^T / w_l``
    with ``w = B^-T m_j``), refactorised every 25 pivots."""
    r_count, n = a.shape
    fin = np.isfinite(b)
    scale = float(np.abs(b[fin]).max()) if fin.any() else 1.0
    scale = scale if scale > 0 else 1.0
    all_fin = bool(fin.all())
    keep = np.arange(r_count) if all_fin else np.nonzero(fin)[0]
    d = n + 1
    m = np.empty((keep.size, d))
    m[:, :n] = a if all_fin else a[keep]
    m[:, n] = -1.0
    bs = (b if all_fin else b[keep]) / scale
    mb0, binv0, _ = _art_start(n)
    basis = np.arange(keep.size, keep.size + d)
    binv = binv0.copy()
    y = _start_weights(n, c)
    total = keep.size + d
    bland_after = 4 * total
    max_iter = max_iter or 50 * total
    it = 0
    bb = np.full(d, -big)
    yl = y.tolist()
    rng_d = range(d)
    inf = float("inf")
    while it < max_iter:
        x = binv @ bb
        slack = m @ x
        slack -= bs
        if it < bland_after:
            j = int(slack.argmin()) if slack.size else 0
            if not slack.size or slack[j] >= -tol:
                break
        else:
            viol = np.nonzero(slack < -tol)[0]
            if viol.size == 0:
                break
            j = int(viol[0])
        w = m[j] @ binv
        wl_ = w.tolist()
        ratio = [yl[i] / wl_[i] if wl_[i] > 1e-12 else inf for i in rng_d]
        theta = min(ratio)
        if theta == inf:
            break
        if it < bland_after:
            lv = ratio.index(theta)
        else:
            ties = [i for i in rng_d if ratio[i] <= theta * (1 + 1e-12) + 1e-300]
            lv = min(ties, key=lambda i: basis[i])
        yl = [max(yl[i] - theta * wl_[i], 0.0) for i in rng_d]
        yl[lv] = theta
        basis[lv] = j
        bb[lv] = bs[j]
        it += 1
        if it % 25 == 0:
            binv = np.linalg.inv(np.concatenate([m, mb0])[basis])
        else:
            wl = wl_[lv]
            w[lv] -= 1.0
            w /= wl
            binv -= np.outer(binv[:, lv], w)
    y = np.array(yl)
    x = binv @ bb
    converged = it < max_iter
    unbounded = bool((y[basis >= keep.size] > 1e-9).any())
    full_basis = basis.copy()
    inner = basis < keep.size
    full_basis[inner] = keep[basis[inner]]
    full_basis[~inner] += r_count - keep.size
    x *= scale
    return LPSolution(
        x[None, :n],
        x[None, n],
        full_basis[None],
        y[None],
        np.array([it]),
        np.array([unbounded]),
        np.array([converged]),
    )


def solve_maxmin(
    a: np.ndarray,
    b: np.ndarray,
    *,
    tol: float = 1e-11,
    big: float = 1e7,
    max_iter: int | None = None,
    c: np.ndarray | None = None,
) -> LPSolution:
    """Solve ``max t s.t. a_r . lam - t >= b_r`` for a batch: ``a`` (S, R, n), ``b`` (S, R).

    Rows with ``b = -inf`` are ignored.  ``tol`` and ``big`` are relative to the scale
    ``max |b|`` of each step (the problem is solved scaled to unit size and scaled back).
    A single step (``S == 1``) takes a leaner path with rank-one basis-inverse updates.

    ``c`` (S, n), optional, adds ``c . lam`` to the objective (in the scaled problem, i.e. per
    unit of ``max |b|``).  A tiny ``c`` selects, among the maximisers of ``t``, the one best for
    ``c`` (for small enough ``c`` the optimal basis is also optimal for ``t`` alone, so ``t``
    is unchanged); only the dual start weights depend on it."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    s_count, _r_count, n = a.shape
    if s_count == 1 and n > 0:
        c0 = None if c is None else np.asarray(c, float)[0]
        try:
            solution = _solve_one(a[0], b[0], tol, big, max_iter, c0)
        except np.linalg.LinAlgError:  # a numerically singular basis on a degenerate problem
            return _solve_highs(a[0], b[0], big)
        # out of iterations (cycling on a degenerate problem): not an optimum, ask HiGHS
        return solution if solution.converged[0] else _solve_highs(a[0], b[0], big)
    batched: LPSolution | None
    try:
        batched = _solve_batch(a, b, tol, big, max_iter, c)
    except np.linalg.LinAlgError:
        batched = None
    if batched is not None and batched.converged.all():
        return batched
    # a singular basis or a step out of iterations: solve the steps one by one (each falls
    # back to HiGHS where it must)
    parts = [
        solve_maxmin(
            a[k : k + 1],
            b[k : k + 1],
            tol=tol,
            big=big,
            max_iter=max_iter,
            c=None if c is None else np.asarray(c, float)[k : k + 1],
        )
        for k in range(s_count)
    ]
    return LPSolution(*(np.concatenate([getattr(p, f) for p in parts]) for f in LPSolution.__struct_fields__))


def _solve_highs(a: np.ndarray, b: np.ndarray, big: float) -> LPSolution:
    """The same max-min LP for one step with ``scipy.optimize.linprog`` (HiGHS): the fallback
    when the dual simplex meets a numerically singular basis.  ``|lambda| <= big`` (scaled)
    plays the artificial rows' part; no basis or dual weights are reported (-1, NaN), and the
    least-squeeze tie-break ``c`` is not applied (the margin ``t`` is the same)."""
    from scipy.optimize import linprog

    _r_count, n = a.shape
    fin = np.isfinite(b)
    scale = float(np.abs(b[fin]).max()) if fin.any() else 1.0
    scale = scale if scale > 0 else 1.0
    a_ub = np.concatenate([-a[fin], np.ones((int(fin.sum()), 1))], axis=1)
    cost = np.zeros(n + 1)
    cost[-1] = -1.0
    res = linprog(
        cost, A_ub=a_ub, b_ub=-b[fin] / scale, bounds=[(-big, big)] * n + [(None, big)], method="highs"
    )
    if res.status != 0:
        raise np.linalg.LinAlgError(f"robust LP failed in the dual simplex and in HiGHS: {res.message}")
    x = res.x * scale
    unbounded = bool(np.any(np.abs(res.x[:n]) >= 0.999 * big))
    return LPSolution(
        x[None, :n],
        x[None, n],
        np.full((1, n + 1), -1),
        np.full((1, n + 1), np.nan),
        np.array([int(res.nit)]),
        np.array([unbounded]),
        np.array([True]),
    )


def _solve_batch(
    a: np.ndarray, b: np.ndarray, tol: float, big: float, max_iter: int | None, c: np.ndarray | None
) -> LPSolution:
    """The batched dual simplex of :func:`solve_maxmin` (``S`` steps advancing together)."""
    s_count, r_count, n = a.shape
    fin = np.isfinite(b)
    scale = np.where(fin, np.abs(b), 0.0).max(axis=1) if r_count else np.zeros(s_count)
    scale = np.where(scale > 0, scale, 1.0)
    bs = np.where(fin, b / scale[:, None], -np.inf)
    if n == 0:
        t = np.where(fin, -bs, np.inf).min(axis=1) if r_count else np.full(s_count, np.inf)
        return LPSolution(
            np.zeros((s_count, 0)),
            t * scale,
            np.zeros((s_count, 1), int),
            np.ones((s_count, 1)),
            np.zeros(s_count, int),
            ~np.isfinite(t),
            np.ones(s_count, bool),
        )
    d = n + 1
    art = _artificial(n)
    a_full = np.concatenate([a, np.broadcast_to(art, (s_count, d, n))], axis=1)
    m_full = np.concatenate([a_full, -np.ones((s_count, r_count + d, 1))], axis=2)  # rows of M = [a, -1]
    b_full = np.concatenate([bs, np.full((s_count, d), -big)], axis=1)
    total = r_count + d
    basis = np.broadcast_to(np.arange(r_count, total), (s_count, d)).copy()
    y = (
        np.broadcast_to(_start_weights(n, None), (s_count, d)).copy()
        if c is None
        else _start_weights(n, np.asarray(c, float).reshape(s_count, n))
    )
    active = np.ones(s_count, bool)
    iters = np.zeros(s_count, int)
    bland_after = 4 * total
    max_iter = max_iter or 50 * total
    idx = np.arange(s_count)
    x = np.zeros((s_count, d))
    for it in range(max_iter):
        act = np.nonzero(active)[0]
        if act.size == 0:
            break
        bas = basis[act]
        mb = m_full[act[:, None], bas]  # (s, d, d)
        xb = np.linalg.solve(mb, b_full[act[:, None], bas][..., None])[..., 0]
        x[act] = xb
        slack = np.einsum("srd,sd->sr", m_full[act], xb) - b_full[act]
        slack[:, r_count:] = np.maximum(slack[:, r_count:], 0.0)  # artificial rows never enter
        if it < bland_after:
            enter = slack.argmin(axis=1)
        else:
            viol = slack < -tol
            enter = np.where(viol.any(axis=1), viol.argmax(axis=1), slack.argmin(axis=1))
        smin = slack[np.arange(act.size), enter]
        done = smin >= -tol
        if done.any():
            active[act[done]] = False
            keep = ~done
            act, bas, mb, enter = act[keep], bas[keep], mb[keep], enter[keep]
            if act.size == 0:
                break
        col = m_full[act, enter]  # (s, d)
        w = np.linalg.solve(np.swapaxes(mb, 1, 2), col[..., None])[..., 0]
        ya = y[act]
        pos = w > 1e-12
        ratio = np.where(pos, ya / np.where(pos, w, 1.0), np.inf)
        if it < bland_after:
            leave = ratio.argmin(axis=1)
        else:
            rmin = ratio.min(axis=1, keepdims=True)
            ties = ratio <= rmin * (1 + 1e-12) + 1e-300
            leave = np.where(ties, bas, np.iinfo(np.int64).max).argmin(axis=1)
        theta = ratio[np.arange(act.size), leave]
        bad = ~np.isfinite(theta)
        if bad.any():  # dual unbounded: cannot happen (the primal is always feasible); stop those
            active[act[bad]] = False
        ok = ~bad
        act, leave, theta, w, ya = act[ok], leave[ok], theta[ok], w[ok], ya[ok]
        ya = ya - theta[:, None] * w
        ya[np.arange(act.size), leave] = theta
        y[act] = np.maximum(ya, 0.0)
        basis[act, leave] = enter[ok]
        iters[act] += 1
    converged = ~active
    unbounded = ((basis >= r_count) & (y > 1e-9)).any(axis=1)
    lam = x[:, :n] * scale[:, None]
    t = x[:, n] * scale
    del idx
    return LPSolution(lam, t, basis, y, iters, unbounded, converged)


def linprog_stacked(a: np.ndarray, b_all: np.ndarray) -> tuple[np.ndarray, float]:
    """Reference solve of ONE step with ``scipy.optimize.linprog`` (HiGHS) on the stacked problem.

    ``a`` (R, n) normalised rows, ``b_all`` (R, K) per-vertex normalised right-hand sides: one
    inequality ``a_r . lam - t >= b_rk`` per (row, vertex).  Returns ``(lam, t)``."""
    from scipy.optimize import linprog

    _r_count, n = a.shape
    k = b_all.shape[1]
    keep = np.isfinite(b_all[:, 0])
    a = a[keep]
    b_all = b_all[keep]
    a_ub = np.concatenate([-np.repeat(a, k, axis=0), np.ones((a.shape[0] * k, 1))], axis=1)
    b_ub = -b_all.reshape(-1)
    c = np.zeros(n + 1)
    c[-1] = -1.0
    res = linprog(c, A_ub=a_ub, b_ub=b_ub, bounds=[(None, None)] * (n + 1), method="highs")
    if res.status != 0:
        raise RuntimeError(f"linprog failed: {res.message}")
    return res.x[:n], float(res.x[n])

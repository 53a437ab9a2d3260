"""The report's grasp force planning (sec. 5), for any fno, cmod_i and ndim, vectorised.

Quantities (all in newtons):

* manipulation forces ``f_p^k = G* (-w_k)`` for the vertices ``w_k`` of ``EA`` (``MS = G*(ES)``);
* grasp forces ``f_h = N lambda``; Rule 1: *applicable* grasp forces lie in the friction cones
  (truncated at ``f_max``) themselves;
* stability ``Psi(f) = min_i Psi_i(f_i)``, ``Psi_i`` the distance of the contact force to the
  side and bottom faces of its truncated cone, 0 outside (:func:`~.contact_models.cone_distance`);
  a step's torque limits are honoured too (``Psi = 0`` where a joint torque is exceeded);
* security ``Omega(f_h) = Omega_max - sum_i |f_h,i|``, ``Omega_max = sum_i sqrt((mu_i f_max,i)^2
  + f_max,i^2)`` (smaller grasp forces are more secure).

Rule 1's enumeration.  The report nests loops: an ``alpha`` interval, per ``alpha0`` the
``beta`` and ``gamma_1`` intervals, per ``beta0`` the ``gamma_2`` interval, intersected.  Here
the candidates are a tensor grid over the bounding box of the applicable set (box from small
LPs over the circumscribed pyramid, which contains the cone) and *one boolean mask* keeps the
applicable ones.  Because the applicable set is convex, for every ``alpha0`` the kept ``beta``
values form one interval, and for every ``(alpha0, beta0)`` the kept ``gamma`` values form the
intersection ``[gamma_S, gamma_E]`` of the report: the mask enumerates exactly the report's
nested intervals, at once.  ``grid`` points per axis (default: as many as fit in
``max_candidates``).

Searches (Rules 2-5), vectorised over candidates x vertices on the matrix
``Psi[c, k] = Psi(f_p^k + f_h^c)``:

* *stability search with minimum security* ``omega0``: per vertex the candidate with the largest
  ``Psi`` among those with ``Omega > omega0``;
* *security search with minimum stability* ``psi0``: per vertex the candidate with the largest
  ``Omega`` among those with ``Psi > psi0``;
* *most stable / most secure grasp force w.r.t. MA*: the mean ``sigma`` of the per-vertex
  choices, a success when ``Psi(f_p^k + sigma) > 0`` (resp. ``> psi0``) for every vertex;
* *interval search*: stability interval ``[psi_min, psi_max]`` with ``psi_max`` the stability
  over ``MA`` of the most stable grasp force (``omega0 = 0``); bisection with the most secure
  search: success moves ``psi_max`` down (keep that force), failure moves ``psi_min`` up, until
  the interval is shorter than ``eps0 * psi_max`` (``eps0 = 0.01`` relative by default; pass
  ``eps0_abs`` in newtons for an absolute accuracy).  As in the report's sec. 7, when the most
  stable force itself fails, the interval search still runs, with ``psi_max = min_k max_c
  Psi[c, k]`` (no range-compensating force can be more stable);
* ``lambda_opt = N* f_h,opt``.

Decision: the lower end of the stability interval (Rule 4)
----------------------------------------------------------
The report starts the interval search at ``psi_min = 0`` ("the lower bound is normally zero").
Its bisection then finds the *least* stability at which the mean of the per-vertex most secure
forces still compensates every vertex: how far that is from 0 comes only from the spread of the
force area (Rule 5's "tolerances of the force areas").  For a degenerate area - a single
wrench, as in a free move carrying only the weight - every ``psi0`` succeeds and the search
drives ``psi0`` to 0: the least grip that holds at all (0.38 N of squeeze against the LP's
3.3 N margin on the sec. 7 peg), which the next disturbance breaks.  Rule 4 asks for "a certain
stability factor relating to rolling and slipping" independent of the area; dexlang takes it as
a fraction of the attainable stability, ``psi_min = MIN_STABILITY * psi_max`` (0.5, option
``min_stability``): the answer is the most secure force that keeps at least half the stability
the grasp can reach.  Areas wide enough to need more are unchanged (the search ends above it);
a degenerate area now gives a grip with ``Psi >= psi_max / 2``.
* ``lambda_opt = N* f_h,opt``.

Sec. 7 comparison (peg-in-hole, :func:`dexlang.forces.examples.peg_grasp`)
--------------------------------------------------------------------------
Parameters (the report gives none of them): three PF contacts at 90/210/330 deg on a 10 mm
radius peg, ``mu = 0.4``, ``f_max = 10 N``, contact plane through the object origin; force area
``fx in [0, 0.55] N, fz in [0, 0.32] N, my in [-0.033, 0] N m``.  This planner gives the
stability interval ``[0, 1033] mN`` (report ``[0, 1100]``; searched from ``psi_max / 2``) and, after 6 bisections at
``eps0 = 0.01``, ``lambda = (4464, 4464, 4558) mN`` for the squeezes of the pairs (1,2), (1,3),
(2,3) (report ``(5400, 6300, 5200) mN``); with the 64-vertex area with small extra ranges
``(4452, 4481, 4552) mN``, ``psi_max = 1004 mN``.  Same size because ``my`` on a 10 mm grip
radius needs ~3.3 N of axial friction, i.e. ~3.3 N / mu of squeeze; the differences come from the
unstated parameters and from the report's most stable search failing (ours succeeds, and every
bisection step then fails, so ``f_h,opt`` is the most stable force).  The full table and the
reasoning are in ``tests/forces/test_forces_sec7_peg.py``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from msgspec import Struct, field

from dexlang.contacts import omega_max
from dexlang.forces.force_area import manipulation_forces
from dexlang.forces.methods.base import ForceMethod, MethodSolution

if TYPE_CHECKING:
    from dexlang.forces.batch import StepBatch

__all__ = [
    "MIN_STABILITY",
    "PlanningMethod",
    "METHOD",
    "PlanningResult",
    "PlannerTables",
    "distinct_vertices",
    "applicable_box",
    "applicable_candidates",
    "stability",
    "security",
    "planner_tables",
    "stability_search",
    "security_search",
    "plan_grasp_force",
]

#: Rule 4's stability factor, as a fraction of ``psi_max``: the interval search's lower end.
MIN_STABILITY = 0.5


class PlanningResult(Struct):
    """Outcome of the sec. 5 planner for one step."""

    success: bool
    lambda_opt: np.ndarray
    f_h_opt: np.ndarray
    psi_max: float
    psi_interval: tuple[float, float]
    most_stable_success: bool
    psi_opt: float
    omega_opt: float
    iterations: int
    candidates: int
    box: np.ndarray
    extra: dict[str, Any] = field(default_factory=dict)

    def details(self) -> dict[str, Any]:
        return {
            "stability_interval": [0.0, self.psi_max],
            "final_interval": list(self.psi_interval),
            "most_stable_success": self.most_stable_success,
            "stability": self.psi_opt,
            "security": self.omega_opt,
            "bisections": self.iterations,
            "candidates": self.candidates,
            "lambda_box": self.box.tolist(),
            **self.extra,
        }


def distinct_vertices(batch: StepBatch) -> np.ndarray:
    """The distinct wrenches of the single step's force area and actual wrench (1, K', 6): the
    spectrum ``ES`` as a set, so that repeated vertices do not weigh more in the means."""
    return np.unique(batch.vertices[0], axis=0)[None]


def applicable_box(batch: StepBatch) -> np.ndarray:
    """Bounding box (ndim, 2) of ``{lambda : N_i lambda in the circumscribed pyramid of contact
    i, |f_z| <= f_max}`` (contains the applicable set of Rule 1), from ``2 ndim`` small LPs."""
    from scipy.optimize import linprog

    lay = batch.layout
    n = batch.n[0]
    rows, rhs = [], []
    for i, spec in enumerate(lay.specs):
        fm, c = spec.kind.pyramid_rows(spec, pyramid_mu=spec.mu)
        rows.append(-(fm @ n[lay.col[i]]))
        rhs.append(-c)
    a_ub = np.vstack(rows)
    b_ub = np.concatenate(rhs)
    box = np.zeros((batch.ndim, 2))
    for j in range(batch.ndim):
        for side, sgn in ((0, 1.0), (1, -1.0)):
            c = np.zeros(batch.ndim)
            c[j] = sgn
            res = linprog(c, A_ub=a_ub, b_ub=b_ub, bounds=[(None, None)] * batch.ndim, method="highs")
            if res.status != 0:
                raise RuntimeError(f"applicable-box LP failed: {res.message}")
            box[j, side] = res.x[j]
    return box


def _contact_psi(batch: StepBatch, f: np.ndarray, cone: str, torques: bool) -> np.ndarray:
    """``Psi`` of contact forces ``f (..., m)``: min over fingers, 0 where a torque limit fails."""
    lay = batch.layout
    psi = np.full(f.shape[:-1], np.inf)
    for i, spec in enumerate(lay.specs):
        fi = f[..., lay.col[i]]
        dist = spec.kind.true_distance(spec, fi) if cone == "true" else spec.kind.pyramid_distance(spec, fi)
        psi = np.minimum(psi, dist)
        if torques and lay.jno[i]:
            r = lay.row[i]
            nf = r.stop - r.start - 2 * lay.jno[i]
            lo = batch.gvec[0, r.start + nf : r.start + nf + lay.jno[i]]
            hi = -batch.gvec[0, r.start + nf + lay.jno[i] : r.stop]
            tau = fi @ batch.d_maps[i][0].T
            slack = 1e-12 * max(1.0, spec.f_max)
            ok = ((tau >= lo - slack) & (tau <= hi + slack)).all(axis=-1)
            psi = np.where(ok, psi, 0.0)
    return psi


def stability(batch: StepBatch, f: np.ndarray, cone: str = "true", torques: bool = True) -> np.ndarray:
    """``Psi(f)`` for contact forces ``f (..., m)`` (sec. 5)."""
    return _contact_psi(batch, f, cone, torques)


def security(batch: StepBatch, f_h: np.ndarray) -> np.ndarray:
    """``Omega(f_h) = Omega_max - sum_i |f_h,i|`` for grasp forces ``f_h (..., m)`` (sec. 5)."""
    lay = batch.layout
    total = np.zeros(f_h.shape[:-1])
    for i, spec in enumerate(lay.specs):
        fi = f_h[..., lay.col[i]]
        total = total + spec.kind.grasp_force_length(spec, fi)
    return omega_max(lay.specs) - total


def applicable_candidates(
    batch: StepBatch, grid: int | None = None, max_candidates: int = 20000, cone: str = "true"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rule 1: ``(lambdas (C, ndim), f_h (C, m), box)`` of the applicable grasp forces on the grid."""
    box = applicable_box(batch)
    nd = batch.ndim
    p = grid if grid is not None else max(3, int(np.floor(max_candidates ** (1.0 / nd))))
    axes = [np.linspace(lo, hi, p) if hi - lo > 1e-12 else np.array([0.5 * (lo + hi)]) for lo, hi in box]
    lam = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, nd)
    f_h = lam @ batch.n[0].T
    lay = batch.layout
    ok = np.ones(len(lam), bool)
    for i, spec in enumerate(lay.specs):
        fi = f_h[:, lay.col[i]]
        if cone == "true":
            ok &= spec.kind.in_true_cone(spec, fi, tol=1e-12 * spec.f_max)
        else:
            fm, c = spec.kind.pyramid_rows(spec)
            ok &= (fi @ fm.T >= c - 1e-12 * spec.f_max).all(axis=-1)
    return lam[ok], f_h[ok], box


class PlannerTables(Struct):
    """Candidates and their scores for one step: ``lam`` (C, ndim), ``f_h`` (C, m), ``f_p``
    (K, m), ``psi`` (C, K) = ``Psi(f_p^k + f_h^c)``, ``omega`` (C,) = ``Omega(f_h^c)``."""

    lam: np.ndarray
    f_h: np.ndarray
    f_p: np.ndarray
    psi: np.ndarray
    omega: np.ndarray
    box: np.ndarray


def planner_tables(
    batch: StepBatch,
    grid: int | None = None,
    max_candidates: int = 20000,
    cone: str = "true",
    torques: bool = True,
    chunk: int = 2048,
) -> PlannerTables:
    """Enumerate the applicable grasp forces (Rule 1) and score them against every vertex."""
    f_p = manipulation_forces(batch.g_star, distinct_vertices(batch))[0]  # (K, m)
    lam, f_h, box = applicable_candidates(batch, grid, max_candidates, cone)
    psi_m = np.empty((len(lam), f_p.shape[0]))
    for s0 in range(0, len(lam), chunk):
        blk = f_h[s0 : s0 + chunk, None, :] + f_p[None, :, :]
        psi_m[s0 : s0 + chunk] = stability(batch, blk, cone, torques)
    return PlannerTables(lam, f_h, f_p, psi_m, security(batch, f_h), box)


def stability_search(tables: PlannerTables, omega0: float) -> np.ndarray:
    """*Stability search with minimum security* for every vertex at once: index (K,) of the most
    stable compensating grasp force with ``Omega > omega0`` and ``Psi > 0``; -1 where none."""
    allowed = (tables.omega[:, None] > omega0) & (tables.psi > 0.0)
    s = np.where(allowed, tables.psi, -np.inf)
    best = s.argmax(axis=0)
    return np.where(np.isfinite(s[best, np.arange(s.shape[1])]), best, -1)


def security_search(tables: PlannerTables, psi0: float) -> np.ndarray:
    """*Security search with minimum stability* for every vertex at once: index (K,) of the most
    secure compensating grasp force with ``Psi > psi0``; -1 where none."""
    s = np.where(tables.psi > psi0, tables.omega[:, None], -np.inf)
    best = s.argmax(axis=0)
    return np.where(np.isfinite(s[best, np.arange(s.shape[1])]), best, -1)


def plan_grasp_force(
    batch: StepBatch,
    *,
    grid: int | None = None,
    max_candidates: int = 20000,
    eps0: float = 0.01,
    eps0_abs: float | None = None,
    cone: str = "true",
    torques: bool = True,
    chunk: int = 2048,
    min_stability: float = MIN_STABILITY,
) -> PlanningResult:
    """The sec. 5 "optimal internal force with respect to EA" for the single step in ``batch``.

    ``min_stability``: Rule 4's stability factor as a fraction of ``psi_max``, the lower end
    of the interval search (see the module's docstring)."""
    if cone not in ("true", "pyramid"):
        raise ValueError("cone must be 'true' or 'pyramid'")
    nd = batch.ndim
    if nd == 0:
        f_p = manipulation_forces(batch.g_star, distinct_vertices(batch))[0]
        psi = stability(batch, f_p, cone, torques)
        ok = bool((psi > 0).all())
        return PlanningResult(
            ok,
            np.zeros(0),
            np.zeros(f_p.shape[1]),
            float(psi.min()),
            (0.0, 0.0),
            ok,
            float(psi.min()),
            float(security(batch, np.zeros(f_p.shape[1]))),
            0,
            1,
            np.zeros((0, 2)),
        )
    tb = planner_tables(batch, grid, max_candidates, cone, torques, chunk)
    f_p, f_h = tb.f_p, tb.f_h
    c_count = len(tb.lam)

    def range_stability(fh: np.ndarray) -> float:
        return float(stability(batch, f_p + fh[None, :], cone, torques).min())

    def mean_of(idx: np.ndarray) -> tuple[np.ndarray | None, bool]:
        found = idx >= 0
        if not found.any():
            return None, False
        return f_h[idx[found]].mean(axis=0), bool(found.all())

    # most stable grasp force w.r.t. MA with minimum security 0
    fh_best, all_found = mean_of(stability_search(tb, 0.0)) if c_count else (None, False)
    fh_opt: np.ndarray | None
    most_stable_ok = fh_best is not None and all_found and range_stability(fh_best) > 0.0
    if fh_best is not None and most_stable_ok:
        psi_max = range_stability(fh_best)
        fh_opt = fh_best
    else:
        psi_max = float(tb.psi.max(axis=0).min()) if c_count else 0.0
        fh_opt = None
    lo, hi = min_stability * psi_max, psi_max
    acc = eps0_abs if eps0_abs is not None else eps0 * psi_max
    iters = 0
    while acc > 0 and hi - lo >= acc and iters < 200:
        psi0 = 0.5 * (lo + hi)
        cand, all_found = mean_of(security_search(tb, psi0))
        if cand is not None and all_found and range_stability(cand) > psi0:
            hi, fh_opt = psi0, cand
        else:
            lo = psi0
        iters += 1
    success = fh_opt is not None
    fh_final = fh_opt if fh_opt is not None else (fh_best if fh_best is not None else np.zeros(f_h.shape[1]))
    lam_opt = batch.n_star[0] @ fh_final
    return PlanningResult(
        success,
        lam_opt,
        fh_final,
        psi_max,
        (lo, hi),
        bool(most_stable_ok),
        range_stability(fh_final),
        float(security(batch, fh_final)),
        iters,
        c_count,
        tb.box,
        {"cone": cone},
    )


class PlanningMethod(ForceMethod):
    """The report's sec. 5 planner, step by step."""

    name = "planning"
    summary = "the report's grasp force planning (sec. 5: stability and security searches)"
    cones = "true"

    def solve(self, batch: StepBatch, options: dict[str, Any]) -> MethodSolution:
        lams, details, ok = [], [], []
        for k in range(batch.steps):
            p = plan_grasp_force(batch.subset(np.array([k])), **options)
            lams.append(p.lambda_opt)
            details.append(p.details())
            ok.append(p.success)
        return MethodSolution(np.array(lams).reshape(batch.steps, batch.ndim), details, verdict=np.array(ok))


METHOD = PlanningMethod()

"""Force computation for motion steps: the public entry points ``solve_step`` and ``solve_steps``.

Pipeline (vectorised over steps, fingers and force-area vertices):
geometry -> ``G``, ``G*``, ``N`` (sec. 4.2-4.3) -> ``D``, ``H``, ``g`` (sec. 6.1-6.2) ->
robust row system over the vertices of ``EA`` (sec. 5 Rule 3, sec. 6.3) -> one of the planners ->
contact forces ``f = -G* w + N lambda``, hand-frame forces, joint torques ``tau = D f``.

Methods (``METHODS``): ``"lp"`` the exact robust optimum (default, :mod:`.robust_lp`),
``"hooke-jeeves"`` the report's sec. 6.3 pattern search (:mod:`.hooke_jeeves`), ``"planning"``
the report's sec. 5 grasp force planner (:mod:`.planner`).  ``"socp"`` (true cones, clarabel,
:mod:`.socp`) is accepted too (``ALL_METHODS``).

Infeasibility is a result: ``feasible=False`` with a message naming the worst vertex, finger and
constraint, the best margin reached and what would fix it (factors on friction, on ``f_max``
and on the size of the force area found by bisection on the robust LP).  Pass
``raise_on_infeasible=True`` to get a :class:`dexlang.errors.PhysicsError` instead.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from dexlang.errors import PhysicsError
from dexlang.forces.contact_models import ContactSpec, force_selector
from dexlang.forces.force_area import RobustSystem, robust_system
from dexlang.forces.geometry import StepGeometry, stack_geometries
from dexlang.forces.grip import (
    ContactLayout,
    constraint_system,
    contact_to_hand,
    grip_matrix,
    right_inverse,
    torque_maps,
)
from dexlang.forces.internal_basis import basis_pseudo_inverse, internal_basis
from dexlang.forces.result import ForceResult
from dexlang.forces.robust_lp import solve_maxmin
from dexlang.forces.transforms import rotate_wrench

__all__ = ["METHODS", "ALL_METHODS", "StepBatch", "prepare", "solve_step", "solve_steps"]

METHODS: tuple[str, ...] = ("lp", "hooke-jeeves", "planning")
#: Relative equilibrium residual ``|G G* w - w| / |w|`` above which a wrench cannot be held.
RESIDUAL_TOL = 1e-9
ALL_METHODS: tuple[str, ...] = METHODS + ("socp",)


@dataclass
class StepBatch:
    """Everything the planners need for a batch of steps with one layout and one ``ndim``."""

    layout: ContactLayout
    g: np.ndarray  # (S, 6, m) grip matrix
    g_star: np.ndarray  # (S, m, 6)
    rank: np.ndarray  # (S,)
    n: np.ndarray  # (S, m, ndim)
    n_star: np.ndarray  # (S, ndim, m)
    basis: str
    ndim: int
    d_maps: list[np.ndarray]  # per finger (S, jno_i, cmod_i)
    h: np.ndarray  # (S, R, m)
    gvec: np.ndarray  # (S, R)
    r_hand: np.ndarray  # (S, n, 3, 3) contact -> hand
    object_rotation: np.ndarray  # (S, 3, 3)
    vertices: np.ndarray  # (S, K, 6)
    system: RobustSystem

    @property
    def steps(self) -> int:
        return self.g.shape[0]

    def subset(self, idx: np.ndarray) -> StepBatch:
        sys = self.system
        return StepBatch(
            self.layout,
            self.g[idx],
            self.g_star[idx],
            self.rank[idx],
            self.n[idx],
            self.n_star[idx],
            self.basis,
            self.ndim,
            [d[idx] for d in self.d_maps],
            self.h[idx],
            self.gvec[idx],
            self.r_hand[idx],
            self.object_rotation[idx],
            self.vertices[idx],
            RobustSystem(
                sys.a[idx], sys.b[idx], sys.b_all[idx], sys.worst_vertex[idx], sys.norms[idx], sys.finite[idx]
            ),
        )


def _vertices_array(wrench_vertices: Any, steps: int) -> np.ndarray:
    if isinstance(wrench_vertices, np.ndarray) and wrench_vertices.ndim == 2:
        return np.broadcast_to(wrench_vertices.astype(float), (steps,) + wrench_vertices.shape)
    if isinstance(wrench_vertices, np.ndarray) and wrench_vertices.ndim == 3:
        return wrench_vertices.astype(float)
    vs = [np.asarray(v, dtype=float).reshape(-1, 6) for v in wrench_vertices]
    if len(vs) != steps:
        raise ValueError(f"{len(vs)} vertex sets for {steps} steps")
    k = max(len(v) for v in vs)
    # pad by repeating a vertex: duplicates do not change the convex hull
    return np.stack([np.concatenate([v, np.repeat(v[-1:], k - len(v), axis=0)]) for v in vs])


def prepare(
    geoms: Sequence[StepGeometry],
    contacts: Sequence[ContactSpec],
    wrench_vertices: Any,
    basis: str = "pairwise-squeeze",
) -> StepBatch:
    """Build the batched grip, null space, constraint and robust row systems for ``geoms``."""
    st = stack_geometries(geoms)
    specs = tuple(contacts)
    if len(specs) != geoms[0].fno:
        raise ValueError(f"{len(specs)} contact specs for {geoms[0].fno} contacts")
    layout = ContactLayout.build(specs, st["jno"])
    pos, rot, aoh = st["positions"], st["rotations"], st["object_rotation"]
    g = grip_matrix(pos, rot, specs)
    g_star, rank = right_inverse(g)
    n, basis_name, ndim = internal_basis(g, pos, rot, layout, prefer=basis)
    n_star = basis_pseudo_inverse(n) if ndim else np.zeros((len(geoms), 0, layout.ncomp))
    d_maps = torque_maps(rot, aoh, st["jacobians"], specs)
    h, gvec = constraint_system(layout, d_maps, st["torque_limits"])
    verts = _vertices_array(wrench_vertices, len(geoms))
    system = robust_system(h, gvec, n, g_star, verts, metric=layout.metric)
    return StepBatch(
        layout,
        g,
        g_star,
        rank,
        n,
        n_star,
        basis_name,
        ndim,
        d_maps,
        h,
        gvec,
        contact_to_hand(rot, aoh),
        aoh,
        verts,
        system,
    )


def _h_g_with_specs(batch: StepBatch, specs: Sequence[ContactSpec]) -> tuple[np.ndarray, np.ndarray]:
    """``H`` and ``g`` of ``batch`` rebuilt with other contact specs (same torque limits)."""
    layout = ContactLayout.build(specs, batch.layout.jno)
    tl = []
    for i in range(len(specs)):
        r = layout.row[i]
        j = layout.jno[i]
        f_rows = r.stop - r.start - 2 * j
        lo = batch.gvec[:, r.start + f_rows : r.start + f_rows + j]
        hi = -batch.gvec[:, r.start + f_rows + j : r.stop]
        tl.append(np.stack([lo, hi], axis=-1))
    return constraint_system(layout, batch.d_maps, tl)


def _bisect_factor(batch: StepBatch, make, lo: float, hi: float, iters: int = 24) -> np.ndarray:
    """Smallest (or largest) factor in [lo, hi] for which the robust LP is feasible, per step;
    nan when even the far end is infeasible.  ``make(factor_array)`` returns a RobustSystem."""
    s = batch.steps
    far = hi
    sysf = make(np.full(s, far))
    ok_far = solve_maxmin(sysf.a, np.where(sysf.finite, sysf.b, -np.inf)).t >= 0
    a = np.full(s, lo)
    b = np.full(s, far)
    for _ in range(iters):
        mid = 0.5 * (a + b)
        sm = make(mid)
        ok = solve_maxmin(sm.a, np.where(sm.finite, sm.b, -np.inf)).t >= 0
        b = np.where(ok, mid, b)
        a = np.where(ok, a, mid)
    return np.where(ok_far, b, np.nan)


def _diagnose(batch: StepBatch) -> dict[str, np.ndarray]:
    """Factors that would make each (infeasible) step feasible, all else unchanged:
    ``mu_factor`` on every mu and mu_n (up to 20x), ``fmax_factor`` on every f_max (up to 20x),
    and ``area_factor``: the scale of the force area about its centroid (0..1) that still holds.

    ``H`` is affine in the friction coefficients and ``g`` in ``f_max``, so the systems for any
    factor are interpolated from two evaluations and every bisection step is one batched LP."""
    specs = batch.layout.specs
    verts = batch.vertices
    centre = verts.mean(axis=1, keepdims=True)
    h2, _ = _h_g_with_specs(batch, [replace(s, mu=2 * s.mu, mu_n=2 * s.mu_n) for s in specs])
    dh = h2 - batch.h
    _, g2 = _h_g_with_specs(batch, [replace(s, f_max=2 * s.f_max) for s in specs])
    dg = np.subtract(g2, batch.gvec, out=np.zeros_like(g2), where=np.isfinite(batch.gvec))

    def make_mu(fac: np.ndarray) -> RobustSystem:
        return robust_system(
            batch.h + (fac - 1.0)[:, None, None] * dh,
            batch.gvec,
            batch.n,
            batch.g_star,
            verts,
            metric=batch.layout.metric,
        )

    def make_fmax(fac: np.ndarray) -> RobustSystem:
        return robust_system(
            batch.h,
            batch.gvec + (fac - 1.0)[:, None] * dg,
            batch.n,
            batch.g_star,
            verts,
            metric=batch.layout.metric,
        )

    def make_shrink(fac: np.ndarray) -> RobustSystem:
        v = centre + (1.0 - fac)[:, None, None] * (verts - centre)
        return robust_system(batch.h, batch.gvec, batch.n, batch.g_star, v, metric=batch.layout.metric)

    mu_f = _bisect_factor(batch, make_mu, 1.0, 20.0)
    fm_f = _bisect_factor(batch, make_fmax, 1.0, 20.0)
    shrink = _bisect_factor(batch, make_shrink, 0.0, 1.0)
    return {"mu_factor": mu_f, "fmax_factor": fm_f, "area_factor": 1.0 - shrink}


def _binding(batch: StepBatch, k: int, margins_k: np.ndarray) -> dict[str, Any]:
    r = int(np.argmin(np.where(batch.system.finite[k], margins_k, np.inf)))
    lay = batch.layout
    return {
        "finger": int(lay.row_finger[r]),
        "row": int(lay.row_local[r]),
        "row_name": lay.row_names[r],
        "vertex": int(batch.system.worst_vertex[k, r]),
    }


def _message(
    feasible: bool,
    margin: float,
    binding: dict[str, Any],
    vertex: np.ndarray,
    diag: dict[str, float] | None,
    residual: float,
    method: str,
    no_friction: bool = False,
    specs: Sequence[ContactSpec] = (),
) -> str:
    w = ", ".join(f"{x:.4g}" for x in vertex)
    i = binding["finger"]
    finger = f"'{specs[i].finger}'" if i < len(specs) and specs[i].finger else str(i)
    where = (
        f"finger {finger} constraint '{binding['row_name']}' at force-area vertex "
        f"{binding['vertex']} (w_ext = [{w}])"
    )
    if residual > 0.0:  # the same threshold as feasibility (RESIDUAL_TOL)
        return (
            f"infeasible: the grip cannot balance the external wrench at all (equilibrium residual "
            f"{residual:.3g} of its size): the contacts cannot resist it; add or move contacts "
            f"(e.g. soft-finger contacts) or remove that wrench component"
        )
    if feasible:
        return f"feasible ({method}): margin {margin:.4g} N, closest {where}"
    fixes = []
    if diag is not None:
        mf, ff, af = diag["mu_factor"], diag["fmax_factor"], diag["area_factor"]
        if np.isfinite(mf):
            fixes.append(f"more friction (mu x{mf:.3g})")
        elif no_friction:
            fixes.append("friction (the contacts have mu = 0: give them friction)")
        else:
            fixes.append("more friction alone does not suffice (x20)")
        fixes.append(
            f"more force (f_max x{ff:.3g})" if np.isfinite(ff) else "more force alone does not suffice (x20)"
        )
        fixes.append(
            f"a smaller force area (x{af:.3g} about its centre)"
            if np.isfinite(af) and af > 0
            else "a smaller force area does not suffice (even its centre cannot be held)"
        )
    else:
        fixes.append("more friction, more force (f_max) or a smaller force area")
    if binding["row_name"].startswith("tau"):
        fixes.append(f"or a higher torque limit on finger {finger} {binding['row_name'].split()[-1]}")
    return (
        f"infeasible ({method}): no internal force keeps every contact in its cone for every "
        f"force-area vertex; worst: {where}; best margin {margin:.4g} N; would fix it: " + "; ".join(fixes)
    )


def _least_force_objective(batch: StepBatch, eps: float) -> np.ndarray | None:
    """``c`` (S, ndim) for the LP's tie-break: among the internal forces with the optimal margin
    pick the one with the least total normal grip force ``sum_i |f_z,i|`` of ``f_h = N lambda``
    (the report's security idea: no more squeeze than needed).  ``c = eps sum_i N[fz_i, :]``,
    normalised to length ``eps``; small enough that the margin itself is unchanged."""
    if not eps or batch.ndim == 0:
        return None
    lay = batch.layout
    rows = [lay.col[i].start + (0 if sp.model == "P" else 2) for i, sp in enumerate(lay.specs)]
    c = batch.n[:, rows, :].sum(axis=1)
    nrm = np.linalg.norm(c, axis=1, keepdims=True)
    return eps * c / np.where(nrm > 0, nrm, 1.0)


def _whitening(n: np.ndarray, metric: np.ndarray) -> np.ndarray:
    """``L^-T`` with ``L L^T = N^T W N``: ``lambda = L^-T mu`` makes ``|N lambda|_W = |mu|``."""
    if n.shape[-1] == 0:
        return np.zeros((0, 0))
    chol = np.linalg.cholesky(np.einsum("mi,m,mj->ij", n, metric, n))
    return np.linalg.inv(chol).T


def _solve_lambda(
    batch: StepBatch, method: str, options: dict[str, Any]
) -> tuple[np.ndarray, list[dict], np.ndarray | None]:
    """``(lambda (S, ndim), per-step details, planner feasibility or None)``."""
    sys = batch.system
    b = np.where(sys.finite, sys.b, -np.inf)
    if method == "lp":
        sol = solve_maxmin(sys.a, b, c=_least_force_objective(batch, options.get("tie_break", 1e-7)))
        det = [
            {"iterations": int(sol.iterations[k]), "unbounded": bool(sol.unbounded[k])}
            for k in range(batch.steps)
        ]
        return sol.lam, det, None
    if method == "hooke-jeeves":
        from dexlang.forces.hooke_jeeves import maximise_min_distance

        lams, det = [], []
        for k in range(batch.steps):
            fin = sys.finite[k]
            # search in coordinates where the margin's metric is Euclidean (mu = L^T lambda,
            # L L^T = N^T W N), so the pattern steps are isotropic; map the result back
            whiten = _whitening(batch.n[k], batch.layout.metric)
            r = maximise_min_distance(sys.a[k][fin] @ whiten, sys.b[k][fin], **options)
            lams.append(whiten @ r.x)
            det.append({"evaluations": r.evaluations, "restarts": r.restarts})
        return np.array(lams).reshape(batch.steps, batch.ndim), det, None
    if method == "planning":
        from dexlang.forces.planner import plan_grasp_force

        lams, det, ok = [], [], []
        for k in range(batch.steps):
            p = plan_grasp_force(batch.subset(np.array([k])), **options)
            lams.append(p.lambda_opt)
            det.append(p.details())
            ok.append(p.success)
        return np.array(lams).reshape(batch.steps, batch.ndim), det, np.array(ok)
    if method == "socp":
        from dexlang.forces.socp import solve_true_cones

        lams, det, ok = [], [], []
        for k in range(batch.steps):
            r = solve_true_cones(batch.subset(np.array([k])), **options)
            lams.append(r.lam)
            det.append({"true_cone_margin": r.t, "status": r.status})
            ok.append(r.t >= 0)
        return np.array(lams).reshape(batch.steps, batch.ndim), det, np.array(ok)
    raise ValueError(f"unknown method {method!r}; expected one of {ALL_METHODS}")


def _solve_batch(
    batch: StepBatch, actual: np.ndarray, method: str, options: dict[str, Any], diagnose: bool
) -> list[ForceResult]:
    lay = batch.layout
    s_count = batch.steps
    lam, details, own_ok = _solve_lambda(batch, method, options)
    sys = batch.system
    margins = sys.margins(lam)
    margins = np.where(sys.finite, margins, np.inf)
    margin = margins.min(axis=1) if margins.shape[1] else np.full(s_count, np.inf)
    # equilibrium: can every wrench (vertices and actual) be balanced by G?
    allw = np.concatenate([batch.vertices, actual[:, None, :]], axis=1)
    resid_vec = allw - np.einsum("sij,sjk,swk->swi", batch.g, batch.g_star, allw)
    wscale = np.maximum(np.abs(allw).max(axis=(1, 2)), 1e-12)
    residual = np.abs(resid_vec).max(axis=(1, 2)) / wscale
    residual = np.where(residual < RESIDUAL_TOL, 0.0, residual)
    tol = 1e-9 * max(s.f_max for s in lay.specs)
    feasible = (margin >= -tol) & (residual == 0.0)
    if own_ok is not None:
        feasible = own_ok & (residual == 0.0)
    # forces for the actual wrench
    f = -np.einsum("smj,sj->sm", batch.g_star, actual) + np.einsum("smn,sn->sm", batch.n, lam)
    act_rhs = (batch.gvec + np.einsum("srm,smj,sj->sr", batch.h, batch.g_star, actual)) / sys.norms
    act_m = np.einsum("srn,sn->sr", sys.a, lam) - act_rhs
    act_m = np.where(sys.finite, act_m, np.inf).min(axis=1)
    forces_hand = np.zeros((s_count, len(lay.specs), 3))
    torque_n = np.zeros((s_count, len(lay.specs)))
    taus: list[np.ndarray] = []
    for i, spec in enumerate(lay.specs):
        fi = f[:, lay.col[i]]
        forces_hand[:, i] = np.einsum("sab,bc,sc->sa", batch.r_hand[:, i], force_selector(spec.model), fi)
        if spec.model == "SF":
            torque_n[:, i] = fi[:, 3]
        taus.append(np.einsum("sjc,sc->sj", batch.d_maps[i], fi))
    ext_hand = rotate_wrench(batch.object_rotation, actual)
    diag = None
    bad = np.nonzero(~feasible & (residual == 0.0))[0]
    if diagnose and bad.size:
        dd = _diagnose(batch.subset(bad))
        diag = {int(k): {key: float(v[j]) for key, v in dd.items()} for j, k in enumerate(bad)}
    out = []
    for k in range(s_count):
        binding = _binding(batch, k, margins[k])
        d = dict(details[k])
        if diag is not None and k in diag:
            d["fix"] = diag[k]
        msg = _message(
            bool(feasible[k]),
            float(margin[k]),
            binding,
            batch.vertices[k, binding["vertex"]],
            d.get("fix"),
            float(residual[k]),
            method,
            no_friction=all(sp.mu == 0 for sp in lay.specs),
            specs=lay.specs,
        )
        out.append(
            ForceResult(
                method=method,
                feasible=bool(feasible[k]),
                lambda_=lam[k].copy(),
                lambda_basis=batch.basis,
                margin=float(margin[k]),
                binding=binding,
                forces_hand=forces_hand[k],
                torque_normal=torque_n[k],
                joint_torques=[t[k] for t in taus],
                external_wrench_hand=ext_hand[k],
                message=msg,
                contact_forces=[f[k, lay.col[i]] for i in range(len(lay.specs))],
                actual_margin=float(act_m[k]),
                equilibrium_residual=float(residual[k]),
                details=d,
            )
        )
    return out


def solve_steps(
    geoms: Sequence[StepGeometry],
    contacts: Sequence[ContactSpec],
    wrench_vertices: np.ndarray | Sequence[np.ndarray],
    actual_wrenches: np.ndarray,
    method: str = "lp",
    *,
    basis: str = "pairwise-squeeze",
    diagnose: bool = True,
    raise_on_infeasible: bool = False,
    **options: Any,
) -> list[ForceResult]:
    """Solve every step; vectorised across steps (and vertices) for ``"lp"``.

    ``wrench_vertices``: (K, 6) shared by all steps, or one (K_s, 6) array per step (object
    frame, external wrenches); ``actual_wrenches`` (S, 6).  Steps whose grip rank differs are
    solved in groups.  ``options`` go to the planner (see each method's module)."""
    if method not in ALL_METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {ALL_METHODS}")
    geoms = list(geoms)
    s_count = len(geoms)
    if s_count == 0:
        return []
    actual = np.asarray(actual_wrenches, dtype=float).reshape(s_count, 6)
    verts = _vertices_array(wrench_vertices, s_count)
    specs = tuple(contacts)
    st = stack_geometries(geoms)
    g = grip_matrix(st["positions"], st["rotations"], specs)
    _, rank = right_inverse(g)
    results: list[ForceResult | None] = [None] * s_count
    for r in np.unique(rank):
        idx = np.nonzero(rank == r)[0]
        batch = prepare([geoms[i] for i in idx], specs, verts[idx], basis=basis)
        for i, res in zip(idx, _solve_batch(batch, actual[idx], method, dict(options), diagnose)):
            results[i] = res
    if raise_on_infeasible:
        for k, res in enumerate(results):
            assert res is not None
            if not res.feasible:
                raise PhysicsError(
                    res.message,
                    step=k,
                    finger=res.binding["finger"],
                    constraint=res.binding["row_name"],
                    vertex=res.binding["vertex"],
                    margin=res.margin,
                )
    return [r for r in results if r is not None]


def solve_step(
    geom: StepGeometry,
    contacts: Sequence[ContactSpec],
    wrench_vertices: np.ndarray,
    actual_wrench: np.ndarray,
    method: str = "lp",
    **options: Any,
) -> ForceResult:
    """Solve one step: internal forces robust over the force area spanned by ``wrench_vertices``
    (K, 6), contact forces and joint torques for ``actual_wrench`` (6,).  See :func:`solve_steps`."""
    return solve_steps(
        [geom],
        contacts,
        np.asarray(wrench_vertices, dtype=float),
        np.asarray(actual_wrench, dtype=float)[None],
        method,
        **options,
    )[0]

"""Force computation for motion steps: the public entry points ``solve_step`` and ``solve_steps``.

Pipeline (vectorised over steps, fingers and force-area vertices):
geometry -> ``G``, unit-consistent ``G*``, ``N`` (sec. 4.2-4.3) -> ``D``, ``H``, ``g``
(sec. 6.1-6.2) -> robust row system over the vertices of ``EA`` and the actual wrench (sec. 5
Rule 3, sec. 6.3; :mod:`dexlang.forces.batch`) -> one of the methods
(:mod:`dexlang.forces.methods`) -> contact forces ``f = -G* w + N lambda``, hand-frame
forces, joint torques ``tau = D f``.

Infeasibility is a result, not an exception: ``feasible=False``, the least-violating forces
(the method's best internal force), a message naming the worst vertex, contact and constraint,
and the violated constraints with how far each is exceeded (:class:`~.result.Violation`).  What
would fix a whole move is :mod:`dexlang.forces.advice`'s business.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from dexlang.contacts import ContactSpec
from dexlang.forces.batch import StepBatch, prepare, vertices_array
from dexlang.forces.geometry import StepGeometry, stack_geometries
from dexlang.forces.grip import grip_length, grip_matrix, right_inverse
from dexlang.forces.methods import get_method
from dexlang.forces.methods.base import ForceMethod
from dexlang.forces.result import ForceResult, Violation
from dexlang.forces.transforms import rotate_wrench

__all__ = ["RESIDUAL_TOL", "solve_step", "solve_steps", "solve_batch", "equilibrium_residual"]

#: Relative equilibrium residual ``|G G* w - w| / |w|`` above which a wrench cannot be held.
RESIDUAL_TOL = 1e-9


def _where(binding: dict[str, Any], vertex: np.ndarray, specs: Sequence[ContactSpec]) -> str:
    i = binding["finger"]
    finger = f"'{specs[i].finger}'" if i < len(specs) and specs[i].finger else str(i)
    w = ", ".join(f"{x:.4g}" for x in vertex)
    return (
        f"finger {finger} constraint '{binding['row_name']}' at force-area vertex {binding['vertex']} "
        f"(w_ext = [{w}])"
    )


def _message(feasible: bool, margin: float, where: str, residual: float, method: str) -> str:
    if residual > 0.0:  # the same threshold as feasibility (RESIDUAL_TOL)
        return (
            f"infeasible: the grip cannot balance the external wrench at all (equilibrium residual "
            f"{residual:.3g} of its size): the contacts cannot resist it; add or move contacts "
            f"(e.g. soft-finger contacts) or remove that wrench component"
        )
    if feasible:
        return f"feasible ({method}): margin {margin:.4g} N, closest {where}"
    return (
        f"infeasible ({method}): no internal force keeps every contact within its limits for every "
        f"force-area vertex; worst: {where}; best margin {margin:.4g} N"
    )


def _row_violations(
    batch: StepBatch, k: int, margins: np.ndarray, worst: np.ndarray, tol: float
) -> list[Violation]:
    """The linearised rows (sec. 6.1-6.2) with a negative margin, exceeded by
    ``-margin x norm`` in the row's own unit (torsion rows back in N·m, torque rows N·m)."""
    lay = batch.layout
    out = []
    for r in np.nonzero(margins < -tol)[0]:
        i, local = int(lay.row_finger[r]), int(lay.row_local[r])
        spec = lay.specs[i]
        names = spec.kind.row_names()
        if local < len(names):
            unit, scale = spec.kind.row_units()[local], float(spec.kind.row_scale(spec)[local])
        else:  # a joint-torque row
            unit, scale = "N*m", 1.0
        excess = float(-margins[r] * batch.system.norms[k, r] * scale)
        out.append(Violation(i, lay.row_names[r], excess, unit, int(worst[r])))
    return out


def _true_violations(batch: StepBatch, k: int, f_vertices: np.ndarray, tol: float) -> list[Violation]:
    """The true constraints (sec. 4.1) that the contact forces ``f_vertices`` (K + 1, m) break:
    distance rows in their units, each cone by ``|f_t| - mu |f_z|`` (N)."""
    lay = batch.layout
    out = []
    for i, spec in enumerate(lay.specs):
        fi = f_vertices[:, lay.col[i]]
        rows, rhs = spec.kind.distance_rows(spec)
        values = fi @ rows.T - rhs  # (K + 1, rows), N
        for r, (name, (unit, scale)) in enumerate(
            zip(spec.kind.distance_row_names(), spec.kind.distance_row_units(spec), strict=True)
        ):
            v = int(np.argmin(values[:, r]))
            if values[v, r] < -tol:
                out.append(Violation(i, name, float(-values[v, r] * scale), unit, v))
        for cone in spec.kind.cones(spec):
            excess = np.hypot(fi[:, cone.tangent[0]], fi[:, cone.tangent[1]]) + spec.mu * fi[:, cone.normal]
            v = int(np.argmax(excess))
            if excess[v] > tol:
                out.append(Violation(i, "cone", float(excess[v]), "N", v))
    return out


def solve_batch(batch: StepBatch, method: str | ForceMethod = "lp", **options: Any) -> list[ForceResult]:
    """Solve every step of a prepared batch with ``method`` (a name or a method)."""
    solver = get_method(method) if isinstance(method, str) else method
    lay = batch.layout
    s_count = batch.steps
    sol = solver.solve(batch, dict(options))
    lam = sol.lam
    lam_v = (
        sol.lam_vertices
        if sol.lam_vertices is not None
        else np.broadcast_to(lam[:, None, :], (s_count, batch.vertices.shape[1], batch.ndim))
    )
    margins, worst = batch.system.vertex_margins(lam_v)
    margin = margins.min(axis=1) if margins.shape[1] else np.full(s_count, np.inf)
    allw = batch.vertices
    residual = equilibrium_residual(batch)
    tol = 1e-9 * max(s.f_max for s in lay.specs)
    feasible = (margin >= -tol) & (residual == 0.0)
    if sol.verdict is not None:
        feasible = sol.verdict & (residual == 0.0)
    actual = batch.actual
    f_p = -np.einsum("smj,sj->sm", batch.g_star, actual)
    f = f_p + np.einsum("smn,sn->sm", batch.n, lam)
    act_m = np.where(batch.system.finite, margins_at_actual(batch, lam), np.inf).min(axis=1)
    forces_hand = np.zeros((s_count, len(lay.specs), 3))
    manipulation_hand = np.zeros((s_count, len(lay.specs), 3))
    torque_n = np.zeros((s_count, len(lay.specs)))
    taus: list[np.ndarray] = []
    for i, spec in enumerate(lay.specs):
        fi = f[:, lay.col[i]]
        to_hand = batch.r_hand[:, i] @ spec.kind.force_rows()
        forces_hand[:, i] = np.einsum("sac,sc->sa", to_hand, fi)
        manipulation_hand[:, i] = np.einsum("sac,sc->sa", to_hand, f_p[:, lay.col[i]])
        if spec.kind.torsion is not None:
            torque_n[:, i] = fi[:, spec.kind.torsion]
        taus.append(np.einsum("sjc,sc->sj", batch.d_maps[i], fi))
    ext_hand = rotate_wrench(batch.object_rotation, actual)
    out = []
    for k in range(s_count):
        finite = np.where(batch.system.finite[k], margins[k], np.inf)
        r = int(np.argmin(finite))
        binding = {
            "finger": int(lay.row_finger[r]),
            "row": int(lay.row_local[r]),
            "row_name": lay.row_names[r],
            "vertex": int(worst[k, r]),
        }
        violations: list[Violation] = []
        if not feasible[k]:
            if solver.cones == "true":
                f_vertices = -np.einsum("mj,kj->km", batch.g_star[k], allw[k]) + lam_v[k] @ batch.n[k].T
                violations = _true_violations(batch, k, f_vertices, tol)
                violations += [
                    v
                    for v in _row_violations(batch, k, margins[k], worst[k], tol)
                    if v.constraint.startswith("tau")
                ]
            else:
                violations = _row_violations(batch, k, margins[k], worst[k], tol)
        where = _where(binding, batch.vertices[k, binding["vertex"]], lay.specs)
        out.append(
            ForceResult(
                method=solver.name,
                feasible=bool(feasible[k]),
                lambda_=lam[k].copy(),
                lambda_basis=batch.basis,
                margin=float(margin[k]),
                binding=binding,
                forces_hand=forces_hand[k],
                torque_normal=torque_n[k],
                joint_torques=[t[k] for t in taus],
                external_wrench_hand=ext_hand[k],
                message=_message(bool(feasible[k]), float(margin[k]), where, float(residual[k]), solver.name),
                contact_forces=[f[k, lay.col[i]] for i in range(len(lay.specs))],
                manipulation_forces=[f_p[k, lay.col[i]] for i in range(len(lay.specs))],
                manipulation_hand=manipulation_hand[k],
                actual_margin=float(act_m[k]),
                equilibrium_residual=float(residual[k]),
                violations=tuple(violations),
                details=dict(sol.details[k]),
            )
        )
    return out


def equilibrium_residual(batch: StepBatch) -> np.ndarray:
    """(S,) ``max_k |S (w_k - G G* w_k)| / max_k |S w_k|`` over the vertices and the actual
    wrench, moments measured against the grip's size (``S``: moments divided by ``L``), so it does
    not depend on the unit of length; 0 when every wrench can be balanced (below
    :data:`RESIDUAL_TOL`)."""
    w = batch.vertices
    scale = np.ones((batch.steps, 1, 6))
    scale[:, :, 3:] = 1.0 / batch.length[:, None, None]
    resid = scale * (w - np.einsum("sij,sjk,swk->swi", batch.g, batch.g_star, w))
    size = np.maximum(np.abs(scale * w).max(axis=(1, 2)), 1e-12)
    residual = np.abs(resid).max(axis=(1, 2)) / size
    return np.where(residual < RESIDUAL_TOL, 0.0, residual)


def margins_at_actual(batch: StepBatch, lam: np.ndarray) -> np.ndarray:
    """Row margins (S, R) of the internal forces ``lam`` (S, ndim) for the actual wrench alone."""
    return np.einsum("srn,sn->sr", batch.system.a, lam) - batch.system.b_all[:, :, -1]


def solve_steps(
    geoms: Sequence[StepGeometry],
    contacts: Sequence[ContactSpec],
    area_vertices: np.ndarray | Sequence[np.ndarray],
    actual_wrenches: np.ndarray,
    method: str = "lp",
    *,
    basis: str = "pairwise-squeeze",
    **options: Any,
) -> list[ForceResult]:
    """Solve every step; vectorised across steps (and vertices).

    ``area_vertices``: the force area, (K, 6) shared by all steps or one (K_s, 6) array per step
    (object frame, external wrenches); ``actual_wrenches`` (S, 6), always held as well.  Steps
    whose grip rank differs are solved in groups.  ``options`` go to the method (see each
    method's module)."""
    solver = get_method(method)
    geoms = list(geoms)
    s_count = len(geoms)
    if s_count == 0:
        return []
    actual = np.asarray(actual_wrenches, dtype=float).reshape(s_count, 6)
    verts = vertices_array(area_vertices, s_count)
    specs = tuple(contacts)
    st = stack_geometries(geoms)
    g = grip_matrix(st["positions"], st["rotations"], specs)
    column_scale = np.concatenate([s.kind.column_scale(s) for s in specs])
    _, rank = right_inverse(g, column_scale=column_scale, length=grip_length(st["positions"]))
    results: list[ForceResult | None] = [None] * s_count
    for r in np.unique(rank):
        idx = np.nonzero(rank == r)[0]
        batch = prepare([geoms[i] for i in idx], specs, verts[idx], actual[idx], basis=basis)
        for i, res in zip(idx, solve_batch(batch, solver, **options), strict=True):
            results[i] = res
    return [r for r in results if r is not None]


def solve_step(
    geom: StepGeometry,
    contacts: Sequence[ContactSpec],
    area_vertices: np.ndarray,
    actual_wrench: np.ndarray,
    method: str = "lp",
    **options: Any,
) -> ForceResult:
    """Solve one step: internal forces robust over the force area spanned by ``area_vertices``
    (K, 6) and ``actual_wrench`` (6,); contact forces and joint torques for ``actual_wrench``.
    See :func:`solve_steps`."""
    return solve_steps(
        [geom],
        contacts,
        np.asarray(area_vertices, dtype=float),
        np.asarray(actual_wrench, dtype=float)[None],
        method,
        **options,
    )[0]

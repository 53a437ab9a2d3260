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
from msgspec import Struct

from dexlang.contacts import ContactSpec
from dexlang.forces.batch import StepBatch, prepare_by_rank
from dexlang.forces.geometry import StepGeometries, StepGeometry, as_stacked
from dexlang.forces.grip import ContactLayout
from dexlang.forces.methods import get_method
from dexlang.forces.methods.base import ForceMethod
from dexlang.forces.result import ForceResult, Violation
from dexlang.forces.transforms import rotate_wrench

__all__ = [
    "RESIDUAL_TOL",
    "StepForces",
    "solve_step",
    "solve_steps",
    "solve_forces",
    "solve_batch",
    "solve_prepared",
    "equilibrium_residual",
]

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


class StepForces(Struct):
    """The force core's results for ``S`` steps as arrays (what :class:`ForceResult` holds per
    step, with the steps first), and :meth:`result` for one step as a :class:`ForceResult`.

    ``lam`` (S, L) with ``lam_size`` (S,): a step's internal forces are the first ``lam_size``
    entries of its row (steps solved in groups of different grip rank have different sizes);
    ``basis`` (S,) the basis of each step's ``lambda``; ``binding_finger``, ``binding_row``,
    ``binding_vertex`` (S,) and ``binding_name`` (S,) the constraint attaining the margin;
    ``contact`` (S, m) the contact-frame forces for the actual wrench (``layout.col[i]`` the
    columns of contact ``i``) and ``manipulation`` (S, m) the part ``-G* w``; ``joint_torques``
    per contact (S, jno_i); ``vertices`` (S, K + 1, 6) the force area's vertices and the actual
    wrench (for the messages); ``violations``: step -> what it breaks (infeasible steps only)."""

    method: str
    layout: ContactLayout
    lam: np.ndarray
    lam_size: np.ndarray
    basis: np.ndarray
    margin: np.ndarray
    feasible: np.ndarray
    binding_finger: np.ndarray
    binding_row: np.ndarray
    binding_vertex: np.ndarray
    binding_name: np.ndarray
    forces_hand: np.ndarray
    manipulation_hand: np.ndarray
    torque_normal: np.ndarray
    joint_torques: list[np.ndarray]
    external_wrench_hand: np.ndarray
    contact: np.ndarray
    manipulation: np.ndarray
    actual_margin: np.ndarray
    equilibrium_residual: np.ndarray
    vertices: np.ndarray
    violations: dict[int, tuple[Violation, ...]]
    details: list[dict[str, Any]]

    def __len__(self) -> int:
        return len(self.margin)

    def binding(self, k: int) -> dict[str, Any]:
        """Step ``k``'s binding constraint ``{finger, row, row_name, vertex}``."""
        return {
            "finger": int(self.binding_finger[k]),
            "row": int(self.binding_row[k]),
            "row_name": str(self.binding_name[k]),
            "vertex": int(self.binding_vertex[k]),
        }

    def message(self, k: int) -> str:
        """Step ``k``'s verdict in words (:func:`_message`)."""
        binding = self.binding(k)
        where = _where(binding, self.vertices[k, binding["vertex"]], self.layout.specs)
        return _message(
            bool(self.feasible[k]),
            float(self.margin[k]),
            where,
            float(self.equilibrium_residual[k]),
            self.method,
        )

    def result(self, k: int) -> ForceResult:
        """Step ``k`` as a :class:`ForceResult`."""
        cols = self.layout.col
        return ForceResult(
            method=self.method,
            feasible=bool(self.feasible[k]),
            lambda_=self.lam[k, : self.lam_size[k]].copy(),
            lambda_basis=str(self.basis[k]),
            margin=float(self.margin[k]),
            binding=self.binding(k),
            forces_hand=self.forces_hand[k],
            torque_normal=self.torque_normal[k],
            joint_torques=[t[k] for t in self.joint_torques],
            external_wrench_hand=self.external_wrench_hand[k],
            message=self.message(k),
            contact_forces=[self.contact[k, c] for c in cols],
            manipulation_forces=[self.manipulation[k, c] for c in cols],
            manipulation_hand=self.manipulation_hand[k],
            actual_margin=float(self.actual_margin[k]),
            equilibrium_residual=float(self.equilibrium_residual[k]),
            violations=self.violations.get(k, ()),
            details=dict(self.details[k]),
        )

    def results(self) -> list[ForceResult]:
        return [self.result(k) for k in range(len(self))]

    @staticmethod
    def join(parts: Sequence[tuple[np.ndarray, StepForces]], s_count: int) -> StepForces:
        """The results of groups of steps (``(rows, results)``, rows into ``S`` steps) as one."""
        if len(parts) == 1 and np.array_equal(parts[0][0], np.arange(s_count)):
            return parts[0][1]
        first = parts[0][1]
        width = max(p.lam.shape[1] for _, p in parts)
        out: dict[str, Any] = {}
        for name in StepForces.__struct_fields__:
            value = getattr(first, name)
            if name == "lam":
                out[name] = np.zeros((s_count, width))
            elif name == "vertices":
                out[name] = np.zeros((s_count, *value.shape[1:]))
            elif isinstance(value, np.ndarray):
                out[name] = np.empty((s_count, *value.shape[1:]), dtype=value.dtype)
            elif name == "joint_torques":
                out[name] = [np.empty((s_count, *t.shape[1:])) for t in value]
            else:
                out[name] = value
        details: list[dict[str, Any]] = [{}] * s_count
        out["violations"] = {}
        for rows, p in parts:
            for name in StepForces.__struct_fields__:
                value = getattr(p, name)
                if name == "lam":
                    out["lam"][rows, : value.shape[1]] = value
                elif isinstance(value, np.ndarray):
                    out[name][rows] = value
                elif name == "joint_torques":
                    for target, t in zip(out[name], value, strict=True):
                        target[rows] = t
            out["violations"].update({int(rows[k]): v for k, v in p.violations.items()})
            for k, d in zip(rows, p.details, strict=True):
                details[int(k)] = d
        out["details"] = details
        return StepForces(**out)


def solve_batch(batch: StepBatch, method: str | ForceMethod = "lp", **options: Any) -> list[ForceResult]:
    """Solve every step of a prepared batch with ``method`` (a name or a method)."""
    return solve_prepared(batch, method, **options).results()


def solve_prepared(batch: StepBatch, method: str | ForceMethod = "lp", **options: Any) -> StepForces:
    """Solve every step of a prepared batch with ``method``, the results as arrays."""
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
    finite = np.where(batch.system.finite, margins, np.inf)
    rows = np.argmin(finite, axis=1) if finite.shape[1] else np.zeros(s_count, int)
    violations: dict[int, tuple[Violation, ...]] = {}
    for k in map(int, np.flatnonzero(~feasible)):
        found: list[Violation]
        if solver.cones == "true":
            f_vertices = -np.einsum("mj,kj->km", batch.g_star[k], allw[k]) + lam_v[k] @ batch.n[k].T
            found = _true_violations(batch, k, f_vertices, tol)
            found += [
                v
                for v in _row_violations(batch, k, margins[k], worst[k], tol)
                if v.constraint.startswith("tau")
            ]
        else:
            found = _row_violations(batch, k, margins[k], worst[k], tol)
        violations[k] = tuple(found)
    return StepForces(
        method=solver.name,
        layout=lay,
        lam=lam,
        lam_size=np.full(s_count, lam.shape[1]),
        basis=np.full(s_count, batch.basis, dtype=object),
        margin=margin,
        feasible=feasible,
        binding_finger=lay.row_finger[rows].astype(int),
        binding_row=lay.row_local[rows].astype(int),
        binding_name=np.array(lay.row_names, dtype=object)[rows],
        binding_vertex=np.take_along_axis(worst, rows[:, None], axis=1)[:, 0] if worst.shape[1] else rows,
        forces_hand=forces_hand,
        manipulation_hand=manipulation_hand,
        torque_normal=torque_n,
        joint_torques=taus,
        external_wrench_hand=rotate_wrench(batch.object_rotation, actual),
        contact=f,
        manipulation=f_p,
        actual_margin=act_m,
        equilibrium_residual=residual,
        vertices=batch.vertices,
        violations=violations,
        details=list(sol.details),
    )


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
    geoms: Sequence[StepGeometry] | StepGeometries,
    contacts: Sequence[ContactSpec],
    area_vertices: np.ndarray | Sequence[np.ndarray],
    actual_wrenches: np.ndarray,
    method: str = "lp",
    *,
    basis: str = "pairwise-squeeze",
    **options: Any,
) -> list[ForceResult]:
    """Solve every step; vectorised across steps (and vertices).

    ``geoms``: the steps (or the steps stacked); ``area_vertices``: the force area, (K, 6)
    shared by all steps or one (K_s, 6) array per step (object frame, external wrenches);
    ``actual_wrenches`` (S, 6), always held as well.  Steps whose grip rank differs are solved
    in groups.  ``options`` go to the method (see each method's module)."""
    return solve_forces(
        geoms, contacts, area_vertices, actual_wrenches, method, basis=basis, **options
    ).results()


def solve_forces(
    geoms: Sequence[StepGeometry] | StepGeometries,
    contacts: Sequence[ContactSpec],
    area_vertices: np.ndarray | Sequence[np.ndarray],
    actual_wrenches: np.ndarray,
    method: str = "lp",
    *,
    basis: str = "pairwise-squeeze",
    **options: Any,
) -> StepForces:
    """:func:`solve_steps` with the results as arrays (:class:`StepForces`), for many steps
    (the runtime's chunks), solved in groups of equal grip rank
    (:func:`~dexlang.forces.batch.prepare_by_rank`)."""
    solver = get_method(method)
    st = as_stacked(geoms)
    if st.steps == 0:
        raise ValueError("no steps to solve")
    groups = prepare_by_rank(st, contacts, area_vertices, actual_wrenches, basis)
    parts = [(rows, solve_prepared(batch, solver, **options)) for rows, batch in groups]
    return StepForces.join(parts, st.steps)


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

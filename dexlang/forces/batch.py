"""A batch of motion steps prepared for the internal-force methods (report sec. 4.2-6.3).

:func:`prepare` stacks the steps' geometry and builds, vectorised over steps, fingers and
force-area vertices: the grip matrix ``G``, its unit-consistent right inverse ``G*`` and the
null matrix ``N`` (:mod:`~dexlang.forces.grip`), the torque maps ``D_i``, the linearised
constraint system ``H f >= g`` (sec. 6.2) and the robust, row-normalised system over the
vertices (:mod:`~dexlang.forces.force_area`).

The vertices of a step are the force area's ``w_1 .. w_K`` **and the step's actual external
wrench, always last**: whatever the area, an internal force is only acceptable if it also holds
what really acts (vertex index ``K``; ``area_count = K``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from msgspec import Struct
from msgspec.structs import replace

from dexlang.contacts import ContactSpec
from dexlang.forces.force_area import RobustSystem, robust_system
from dexlang.forces.geometry import StepGeometries, StepGeometry, as_stacked
from dexlang.forces.grip import (
    ContactLayout,
    constraint_system,
    contact_to_hand,
    grip_length,
    grip_matrix,
    right_inverse,
    torque_maps,
)
from dexlang.forces.internal_basis import basis_pseudo_inverse, internal_basis

__all__ = ["StepBatch", "prepare", "prepare_by_rank", "vertices_array"]


class StepBatch(Struct):
    """Everything the methods need for a batch of steps with one layout and one ``ndim``."""

    layout: ContactLayout
    positions: np.ndarray  # (S, n, 3) contact points, object frame
    rotations: np.ndarray  # (S, n, 3, 3) contact frames A_oi,o
    basis_preference: str
    g: np.ndarray  # (S, 6, m) grip matrix
    g_star: np.ndarray  # (S, m, 6) unit-consistent right inverse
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
    vertices: np.ndarray  # (S, K + 1, 6): the area's K vertices, then the actual wrench
    area_count: int  # K
    length: np.ndarray  # (S,) the grip's size, m
    system: RobustSystem

    @property
    def steps(self) -> int:
        return self.g.shape[0]

    @property
    def actual(self) -> np.ndarray:
        """(S, 6) the steps' actual external wrenches (the last vertex)."""
        return self.vertices[:, -1]

    def subset(self, idx: np.ndarray) -> StepBatch:
        """The steps ``idx`` of this batch."""
        sys = self.system
        return replace(
            self,
            positions=self.positions[idx],
            rotations=self.rotations[idx],
            g=self.g[idx],
            g_star=self.g_star[idx],
            rank=self.rank[idx],
            n=self.n[idx],
            n_star=self.n_star[idx],
            d_maps=[d[idx] for d in self.d_maps],
            h=self.h[idx],
            gvec=self.gvec[idx],
            r_hand=self.r_hand[idx],
            object_rotation=self.object_rotation[idx],
            vertices=self.vertices[idx],
            length=self.length[idx],
            system=RobustSystem(
                sys.a[idx], sys.b[idx], sys.b_all[idx], sys.worst_vertex[idx], sys.norms[idx], sys.finite[idx]
            ),
        )

    def with_specs(self, specs: Sequence[ContactSpec]) -> StepBatch:
        """The same steps with other contact parameters (friction, ``f_max``): rows, metric,
        ``G*``, ``N`` and the robust system rebuilt; geometry, torque maps and limits kept."""
        layout = ContactLayout.build(specs, self.layout.jno)
        h, gvec = constraint_system(layout, self.d_maps, self.torque_limits())
        return _assemble(self, layout, h, gvec, self.vertices, self.area_count)

    def with_area(self, area_vertices: np.ndarray) -> StepBatch:
        """The same steps with another force area (S, K', 6); the actual wrenches are kept."""
        verts = np.concatenate([area_vertices, self.vertices[:, -1:]], axis=1)
        return _assemble(self, self.layout, self.h, self.gvec, verts, area_vertices.shape[1])

    def torque_limits(self) -> list[np.ndarray]:
        """Per finger (S, jno_i, 2) ``[tau_min, tau_max]``, read back from ``g``."""
        out = []
        for i, r in enumerate(self.layout.row):
            j = self.layout.jno[i]
            nf = r.stop - r.start - 2 * j
            lo = self.gvec[:, r.start + nf : r.start + nf + j]
            hi = -self.gvec[:, r.start + nf + j : r.stop]
            out.append(np.stack([lo, hi], axis=-1))
        return out


def vertices_array(wrench_vertices: Any, steps: int) -> np.ndarray:
    """The force-area vertices as (S, K, 6): one (K, 6) array shared by every step, an
    (S, K, 6) array, or one (K_s, 6) array per step (padded by repeating a vertex, which does
    not change the hull)."""
    if isinstance(wrench_vertices, np.ndarray) and wrench_vertices.ndim == 2:
        return np.broadcast_to(wrench_vertices.astype(float), (steps, *wrench_vertices.shape))
    if isinstance(wrench_vertices, np.ndarray) and wrench_vertices.ndim == 3:
        return wrench_vertices.astype(float)
    vs = [np.asarray(v, dtype=float).reshape(-1, 6) for v in wrench_vertices]
    if len(vs) != steps:
        raise ValueError(f"{len(vs)} vertex sets for {steps} steps")
    k = max(len(v) for v in vs)
    return np.stack([np.concatenate([v, np.repeat(v[-1:], k - len(v), axis=0)]) for v in vs])


def _assemble(
    base: StepBatch,
    layout: ContactLayout,
    h: np.ndarray,
    gvec: np.ndarray,
    verts: np.ndarray,
    area_count: int,
    inverse: tuple[np.ndarray, np.ndarray] | None = None,
) -> StepBatch:
    """``base`` with the contact-dependent parts rebuilt for ``layout``, ``H``, ``g`` and vertices
    (``inverse``: ``(G*, rank)`` for this layout when known already)."""
    pos, rot = base.positions, base.rotations
    g_star, rank = inverse or right_inverse(base.g, column_scale=layout.column_scale, length=base.length)
    n, basis_name, ndim = internal_basis(base.g, pos, rot, layout, prefer=base.basis_preference, rank=rank)
    n_star = basis_pseudo_inverse(n, layout.metric) if ndim else np.zeros((base.steps, 0, layout.ncomp))
    system = robust_system(h, gvec, n, g_star, verts, metric=layout.metric)
    return replace(
        base,
        layout=layout,
        g_star=g_star,
        rank=rank,
        n=n,
        n_star=n_star,
        basis=basis_name,
        ndim=ndim,
        h=h,
        gvec=gvec,
        vertices=verts,
        area_count=area_count,
        system=system,
    )


def prepare(
    geoms: Sequence[StepGeometry] | StepGeometries,
    contacts: Sequence[ContactSpec],
    area_vertices: Any,
    actual: np.ndarray,
    basis: str = "pairwise-squeeze",
    *,
    grip: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> StepBatch:
    """Build the batched grip, null space, constraint and robust row systems for ``geoms``
    (steps, or steps already stacked).

    ``area_vertices``: the force area (see :func:`vertices_array`), object frame;
    ``actual`` (S, 6): each step's actual external wrench (appended as the last vertex);
    ``grip``: ``(G, G*, rank)`` of these steps and contacts when known already
    (:func:`~dexlang.forces.solve.solve_steps` has them from grouping the steps by rank)."""
    st = as_stacked(geoms)
    specs = tuple(contacts)
    if len(specs) != st.fno:
        raise ValueError(f"{len(specs)} contact specs for {st.fno} contacts")
    layout = ContactLayout.build(specs, st.jno)
    pos, rot, aoh = st.positions, st.rotations, st.object_rotation
    s_count = st.steps
    area = vertices_array(area_vertices, s_count)
    verts = np.concatenate([area, np.asarray(actual, dtype=float).reshape(s_count, 1, 6)], axis=1)
    d_maps = torque_maps(rot, aoh, st.jacobians, specs)
    h, gvec = constraint_system(layout, d_maps, st.torque_limits)
    g = grip_matrix(pos, rot, specs) if grip is None else grip[0]
    empty = np.zeros((s_count, 0, 0))
    shell = StepBatch(
        layout,
        pos,
        rot,
        basis,
        g,
        empty,
        np.zeros(s_count, int),
        empty,
        empty,
        basis,
        0,
        d_maps,
        h,
        gvec,
        contact_to_hand(rot, aoh),
        aoh,
        verts,
        area.shape[1],
        grip_length(pos),
        RobustSystem(empty, empty, empty, empty, empty, empty),
    )
    inverse = None if grip is None else (grip[1], grip[2])
    return _assemble(shell, layout, h, gvec, verts, area.shape[1], inverse)


def prepare_by_rank(
    geoms: Sequence[StepGeometry] | StepGeometries,
    contacts: Sequence[ContactSpec],
    area_vertices: Any,
    actual: np.ndarray,
    basis: str = "pairwise-squeeze",
) -> list[tuple[np.ndarray, StepBatch]]:
    """:func:`prepare` in groups of steps whose grip matrices have the same rank: ``(rows,
    batch)`` pairs, ``rows`` indexing the steps, in increasing rank.  A batch holds one null
    space dimension for all its steps, and the rank of ``G`` may change along a move (contacts
    that come to lie on one line, two contacts at one point); the grip matrix and its right
    inverse, which decide the rank, are computed once for all steps."""
    st = as_stacked(geoms)
    specs = tuple(contacts)
    s_count = st.steps
    verts = vertices_array(area_vertices, s_count)
    actual = np.asarray(actual, dtype=float).reshape(s_count, 6)
    g = grip_matrix(st.positions, st.rotations, specs)
    column_scale = np.concatenate([s.kind.column_scale(s) for s in specs])
    g_star, rank = right_inverse(g, column_scale=column_scale, length=grip_length(st.positions))
    groups = []
    for r in np.unique(rank):
        rows = np.nonzero(rank == r)[0]
        if len(rows) == s_count:
            groups.append((rows, prepare(st, specs, verts, actual, basis, grip=(g, g_star, rank))))
        else:
            grip = (g[rows], g_star[rows], rank[rows])
            groups.append(
                (rows, prepare(st.subset(rows), specs, verts[rows], actual[rows], basis, grip=grip))
            )
    return groups

"""Grip matrix, its generalised inverse, the null matrix and the torque map (report sec. 4.2-4.3, 6.1-6.2).

All functions take batched geometry: a leading step axis ``S`` (use ``S = 1`` for one step).

* ``G_i = T~_oi,o = T_oi,o Q_i`` (6 x cmod_i), ``G = (G_1 | ... | G_fno)`` (6 x sum cmod_i):
  ``(o f_o, o m_o) = G f`` is the wrench the contacts exert on the object, object frame,
  moment about the object origin.  Equilibrium with an external wrench: ``G f + w_ext = 0``.
* ``G*`` the right generalised inverse ``G^T (G G^T)^-1`` when ``G`` has full row rank 6,
  the Moore-Penrose inverse otherwise (then only wrenches in the range of ``G`` can be held).
* ``N`` spans the null space of the *whole* ``G`` (sec. 4.3): ``ndim = sum cmod_i - rank G``.
  Its basis is chosen in :mod:`dexlang.forces.internal_basis`.
* ``D_i = J_i^T T~_oi,h`` (jno_i x cmod_i), ``tau_i = D_i f_i`` (sec. 4.2).  The Jacobian
  ``J_i`` (6 x jno_i) is that of the finger body point *at the contact*, hand frame
  (Pinocchio LOCAL_WORLD_ALIGNED), so ``T~`` has no lever arm: it only rotates contact-frame
  components into the hand frame, ``R_i = A_o,h A_oi,o``.  ``tau = J^T w`` with ``w`` the wrench
  the finger exerts on the object (principle of virtual work).
* ``H_i = (F_i; D_i; -D_i)``, ``g_i = (c_i; tau_min; -tau_max)`` and ``H = diag(H_i)``, ``g``
  (sec. 6.2): ``H f >= g`` is every linearised contact and torque constraint.  Rows with an
  infinite torque limit are kept with ``g = -inf`` and ignored by the solvers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dexlang.forces.contact_models import (
    ContactSpec,
    contact_matrix,
    force_selector,
    friction_row_names,
    friction_rows,
    moment_selector,
)
from dexlang.forces.transforms import reduced_wrench_transform

__all__ = [
    "ContactLayout",
    "grip_submatrices",
    "grip_matrix",
    "right_inverse",
    "null_space",
    "contact_to_hand",
    "torque_maps",
    "constraint_system",
    "RCOND",
]


@dataclass(frozen=True)
class ContactLayout:
    """Where each finger's components and constraint rows sit in the stacked vectors.

    ``col[i]`` is the slice of finger ``i`` in ``f`` (length ``cmod_i``); ``row[i]`` its slice
    of rows in ``H``/``g``; ``row_names`` the name of every row of ``H``; ``row_finger`` and
    ``row_local`` the finger and within-finger index of every row.
    """

    specs: tuple[ContactSpec, ...]
    jno: tuple[int, ...]
    col: tuple[slice, ...]
    row: tuple[slice, ...]
    row_names: tuple[str, ...]
    row_finger: np.ndarray
    row_local: np.ndarray

    @property
    def ncomp(self) -> int:
        return self.col[-1].stop

    @property
    def metric(self) -> np.ndarray:
        """Weights (m,) of the contact components in the length of a contact force: 1 for
        forces (N), ``1/mu_n^2`` for an SF torsion (N m), so that a torsion counts as the
        normal force it needs and lengths are in newtons."""
        w = np.ones(self.ncomp)
        for spec, col in zip(self.specs, self.col, strict=True):
            if spec.model == "SF" and spec.mu_n > 0:
                w[col.stop - 1] = 1.0 / spec.mu_n**2
        return w

    @property
    def nrows(self) -> int:
        return self.row[-1].stop

    @classmethod
    def build(cls, specs: Sequence[ContactSpec], jno: Sequence[int]) -> ContactLayout:
        cols, rows, names, fingers, local = [], [], [], [], []
        c0 = r0 = 0
        for i, (s, j) in enumerate(zip(specs, jno)):
            cols.append(slice(c0, c0 + s.cmod))
            c0 += s.cmod
            nm = friction_row_names(s.model)
            nm += [f"tau_min j{k + 1}" for k in range(j)] + [f"tau_max j{k + 1}" for k in range(j)]
            rows.append(slice(r0, r0 + len(nm)))
            r0 += len(nm)
            names += nm
            fingers += [i] * len(nm)
            local += list(range(len(nm)))
        return cls(
            tuple(specs),
            tuple(int(j) for j in jno),
            tuple(cols),
            tuple(rows),
            tuple(names),
            np.array(fingers),
            np.array(local),
        )


def grip_submatrices(
    positions: np.ndarray, rotations: np.ndarray, specs: Sequence[ContactSpec]
) -> list[np.ndarray]:
    """``G_i = T_oi,o Q_i`` (S, 6, cmod_i) from contact points ``(S, n, 3)`` and ``A_oi,o (S, n, 3, 3)``."""
    return [
        reduced_wrench_transform(rotations[:, i], positions[:, i], contact_matrix(s.model))
        for i, s in enumerate(specs)
    ]


def grip_matrix(positions: np.ndarray, rotations: np.ndarray, specs: Sequence[ContactSpec]) -> np.ndarray:
    """``G = (G_1 | ... | G_fno)`` (S, 6, sum cmod_i), sec. 4.2."""
    return np.concatenate(grip_submatrices(positions, rotations, specs), axis=-1)


#: Singular values of ``G`` below this fraction of the largest count as zero.  A wrench that
#: the contacts can hold only through components this small relative to the strongest
#: direction (frictionless contacts whose normals are tilted 1e-6 out of the plane by the
#: rolling integration's drift, say) would need contact forces ~1/RCOND times the wrench: the
#: grip is treated as unable to hold it, and the plan reports the equilibrium residual instead
#: of gigantic forces.  Real grasps are far from it (their weakest direction is of the order of
#: the object's size relative to the grip, 1e-2 and more).
RCOND = 1e-4


def right_inverse(g: np.ndarray, rcond: float = RCOND) -> tuple[np.ndarray, np.ndarray]:
    """``(G*, rank)``: right generalised inverse (S, m, 6) and the rank of each ``G`` (S,).

    For full row rank, ``G* = G^T (G G^T)^-1`` (so ``G G* = I``); computed through the SVD,
    which equals the Moore-Penrose inverse and also covers rank-deficient grips."""
    u, s, vt = np.linalg.svd(g, full_matrices=False)
    cut = rcond * s[..., :1]
    rank = (s > cut).sum(axis=-1)
    sinv = np.where(s > cut, 1.0 / np.where(s > cut, s, 1.0), 0.0)
    ginv = np.einsum("...ji,...j,...kj->...ik", vt, sinv, u)
    return ginv, rank


def null_space(g: np.ndarray, rcond: float = RCOND) -> tuple[np.ndarray, int]:
    """Orthonormal null-space basis ``N`` (S, m, ndim) of the whole ``G`` and ``ndim`` (sec. 4.3).

    ``ndim`` must be the same for every step of the batch (else ``ValueError``)."""
    _, s, vt = np.linalg.svd(g, full_matrices=True)
    m = g.shape[-1]
    cut = rcond * s[..., :1]
    rank = (s > cut).sum(axis=-1)
    if rank.size and (rank != rank.flat[0]).any():
        raise ValueError("the grip matrix rank differs between steps; solve them in groups")
    r = int(rank.flat[0]) if rank.size else 0
    return np.swapaxes(vt[..., r:, :], -1, -2).copy(), m - r


def contact_to_hand(rotations: np.ndarray, object_rotation: np.ndarray) -> np.ndarray:
    """``R_i = A_o,h A_oi,o`` (S, n, 3, 3): contact-frame components to hand-frame components."""
    return np.einsum("sab,snbc->snac", object_rotation, rotations)


def torque_maps(
    rotations: np.ndarray,
    object_rotation: np.ndarray,
    jacobians: Sequence[np.ndarray],
    specs: Sequence[ContactSpec],
) -> list[np.ndarray]:
    """``D_i = J_i^T T~_oi,h`` (S, jno_i, cmod_i), sec. 4.2 (``tau_i = D_i f_i``).

    ``jacobians[i]`` is (S, 6, jno_i), rows 0-2 linear and 3-5 angular, hand frame, of the
    finger point at the contact."""
    r = contact_to_hand(rotations, object_rotation)
    out = []
    for i, s in enumerate(specs):
        tt = np.concatenate([r[:, i] @ force_selector(s.model), r[:, i] @ moment_selector(s.model)], axis=-2)
        out.append(np.swapaxes(jacobians[i], -1, -2) @ tt)
    return out


def constraint_system(
    layout: ContactLayout, d_maps: Sequence[np.ndarray], torque_limits: Sequence[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """``H`` (S, rows, sum cmod_i) and ``g`` (S, rows) of sec. 6.2, block diagonal by finger.

    ``torque_limits[i]`` is (S, jno_i, 2) with columns ``[tau_min, tau_max]`` (N m)."""
    s_count = d_maps[0].shape[0] if d_maps else 1
    h = np.zeros((s_count, layout.nrows, layout.ncomp))
    g = np.zeros((s_count, layout.nrows))
    for i, spec in enumerate(layout.specs):
        f, c = friction_rows(spec)
        rs, cs = layout.row, layout.col
        nf = f.shape[0]
        r0 = rs[i].start
        h[:, r0 : r0 + nf, cs[i]] = f
        g[:, r0 : r0 + nf] = c
        j = layout.jno[i]
        if j:
            h[:, r0 + nf : r0 + nf + j, cs[i]] = d_maps[i]
            h[:, r0 + nf + j : r0 + nf + 2 * j, cs[i]] = -d_maps[i]
            g[:, r0 + nf : r0 + nf + j] = torque_limits[i][..., 0]
            g[:, r0 + nf + j : r0 + nf + 2 * j] = -torque_limits[i][..., 1]
    return h, g

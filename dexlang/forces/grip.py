"""Grip matrix, its unit-consistent right inverse, the null matrix and the torque map (report
sec. 4.2-4.3, 6.1-6.2).

All functions take batched geometry: a leading step axis ``S`` (use ``S = 1`` for one step).

* ``G_i = T~_oi,o = T_oi,o Q_i`` (6 x cmod_i), ``G = (G_1 | ... | G_fno)`` (6 x sum cmod_i):
  ``(o f_o, o m_o) = G f`` is the wrench the contacts exert on the object, object frame,
  moment about the object origin.  Equilibrium with an external wrench: ``G f + w_ext = 0``.
* ``G*``, the right generalised inverse of sec. 4.3 (``f_p = G* w``).  The report leaves open
  which right inverse; the plain Moore-Penrose inverse minimises ``|f|`` with N and N·m summed
  as if they were the same unit, so its manipulation forces - and every verdict built on them -
  would change with the unit of length.  Decision: the **weighted minimum-norm** right inverse
  ``G* = C pinv(S G C) S``, where ``C = W^-1/2`` (:meth:`ContactLayout.column_scale`: 1 for
  force components, ``mu_n`` for a soft-finger torsion, so a torsion counts as the normal force
  it needs, the metric of the margins too) and ``S = diag(1, 1, 1, 1/L, 1/L, 1/L)`` with ``L``
  the grip's size (:func:`grip_length`).  For a full-rank grip ``G G* = I`` and ``f_p`` is the
  contact force of least ``|f|_W`` balancing ``w``, whatever the units; ``S`` makes the rank
  decision (singular values of the dimensionless ``S G C``) unit-independent as well.
* ``N`` spans the null space of the *whole* ``G`` (sec. 4.3): ``ndim = sum cmod_i - rank G``,
  from the same decomposition, orthonormal in the metric ``W`` (``N^T W N = I``).  The basis
  the planners use is chosen in :mod:`dexlang.forces.internal_basis`.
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

import numpy as np
from msgspec import Struct

from dexlang.contacts import ContactSpec
from dexlang.forces.transforms import reduced_wrench_transform

__all__ = [
    "ContactLayout",
    "grip_submatrices",
    "grip_matrix",
    "grip_length",
    "right_inverse",
    "null_space",
    "contact_to_hand",
    "torque_maps",
    "constraint_system",
    "RCOND",
]


class ContactLayout(Struct, frozen=True):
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
    def column_scale(self) -> np.ndarray:
        """``C = W^-1/2`` (m,): each component in newtons-equivalent per unit of its own (1 for
        forces, ``mu_n`` for a soft-finger torsion; see :meth:`ContactModel.column_scale`)."""
        return np.concatenate([s.kind.column_scale(s) for s in self.specs])

    @property
    def metric(self) -> np.ndarray:
        """``W`` (m,): the weights of the components in the length of a contact force,
        ``|f|_W^2 = sum_j W_j f_j^2`` in N^2 (1 for forces, ``1/mu_n^2`` for a torsion)."""
        return 1.0 / self.column_scale**2

    @property
    def nrows(self) -> int:
        return self.row[-1].stop

    @classmethod
    def build(cls, specs: Sequence[ContactSpec], jno: Sequence[int]) -> ContactLayout:
        cols, rows, names, fingers, local = [], [], [], [], []
        c0 = r0 = 0
        for i, (s, j) in enumerate(zip(specs, jno, strict=True)):
            cols.append(slice(c0, c0 + s.cmod))
            c0 += s.cmod
            nm = list(s.kind.row_names())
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
        reduced_wrench_transform(rotations[:, i], positions[:, i], s.kind.contact_matrix())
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


def grip_length(positions: np.ndarray) -> np.ndarray:
    """``L`` (S,): the grip's size, the root-mean-square distance of the contact points from
    the object origin (m); the length that makes moments commensurable with forces in the
    rank decision.  A grip with every contact at the origin gets 1 (it holds no moment)."""
    rms = np.sqrt(np.mean(np.sum(np.asarray(positions, dtype=float) ** 2, axis=-1), axis=-1))
    return np.where(rms > 0.0, rms, 1.0)


def _scaled_svd(
    g: np.ndarray, column_scale: np.ndarray | None, length: np.ndarray | None, full: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """SVD of ``S G C`` and the scales ``(u, s, vt, row_scale (S, 6), column_scale (m,))``."""
    g = np.asarray(g, dtype=float)
    cs = np.ones(g.shape[-1]) if column_scale is None else np.asarray(column_scale, dtype=float)
    rows = np.ones(g.shape[:-2] + (6,))
    if length is not None:
        rows[..., 3:] = 1.0 / np.asarray(length, dtype=float)[..., None]
    u, s, vt = np.linalg.svd(rows[..., :, None] * g * cs, full_matrices=full)
    return u, s, vt, rows, cs


def right_inverse(
    g: np.ndarray,
    rcond: float = RCOND,
    *,
    column_scale: np.ndarray | None = None,
    length: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``(G*, rank)``: the right generalised inverse (S, m, 6) and the rank of each ``G`` (S,).

    ``G* = C pinv(S G C) S`` (see the module's docstring; without ``column_scale`` and
    ``length`` the Moore-Penrose inverse).  For full row rank ``G G* = I``; singular values of
    ``S G C`` below ``rcond`` times the largest count as zero."""
    u, s, vt, rows, cs = _scaled_svd(g, column_scale, length, full=False)
    cut = rcond * s[..., :1]
    rank = (s > cut).sum(axis=-1)
    sinv = np.where(s > cut, 1.0 / np.where(s > cut, s, 1.0), 0.0)
    ginv = np.einsum("...ji,...j,...kj->...ik", vt, sinv, u)
    return cs[:, None] * ginv * rows[..., None, :], rank


def null_space(
    g: np.ndarray,
    rcond: float = RCOND,
    *,
    column_scale: np.ndarray | None = None,
    length: np.ndarray | None = None,
) -> tuple[np.ndarray, int]:
    """A basis ``N`` (S, m, ndim) of the null space of the whole ``G`` and ``ndim`` (sec. 4.3),
    orthonormal in the metric ``W = C^-2`` (``N^T W N = I``; plain orthonormal without scales).

    ``ndim`` must be the same for every step of the batch (else ``ValueError``)."""
    _, s, vt, _, cs = _scaled_svd(g, column_scale, length, full=True)
    m = np.asarray(g).shape[-1]
    cut = rcond * s[..., :1]
    rank = (s > cut).sum(axis=-1)
    if rank.size and (rank != rank.flat[0]).any():
        raise ValueError("the grip matrix rank differs between steps; solve them in groups")
    r = int(rank.flat[0]) if rank.size else 0
    return cs[:, None] * np.swapaxes(vt[..., r:, :], -1, -2), m - r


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
        tt = np.concatenate([r[:, i] @ s.kind.force_rows(), r[:, i] @ s.kind.moment_rows()], axis=-2)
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
        f, c = spec.kind.pyramid_rows(spec)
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

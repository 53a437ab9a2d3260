"""Bases of the internal (grasp) force space ``f_h = N lambda`` (report sec. 4.3).

Two bases, recorded in every result as ``lambda_basis``:

``"pairwise-squeeze"``
    Used when every contact is a point contact with friction (PF) and the squeezes between
    all pairs of contacts are a basis of the null space of ``G`` (fno = 2, 3, or 4 in general
    position: ``fno (fno - 1) / 2 == ndim``).  Column ``(i, j)``, ``i < j``, in pair order
    (0,1), (0,2), ..., (1,2), ...: finger ``i`` pushes with 1 N along ``e_ij`` (unit vector from
    contact ``i`` to contact ``j``) and finger ``j`` with 1 N along ``-e_ij``.  Forces cancel and,
    being collinear, so do their moments, hence ``G N = 0`` exactly.  ``lambda_ij`` is then the
    squeeze between the two contacts in **newtons**, positive = compressive (fingers pushing
    towards each other), as sec. 7's ``(lambda_1, lambda_2, lambda_3) = (5400, 6300, 5200) mN``.
``"orthonormal"``
    Otherwise (P or SF contacts, five or more fingers, degenerate placements): the null space of
    :func:`~dexlang.forces.grip.null_space`, orthonormal in the contact-force metric ``W``
    (``N^T W N = I``: a torsion counted as the normal force it needs), so ``lambda`` is in
    newtons whatever the contact models and the unit of length.

``N*`` (the right generalised inverse of the basis, sec. 5: ``lambda_opt = N* f_h,opt``) is
the inverse in the same metric, ``N* = (N^T W N)^-1 N^T W`` (``N* N = I``; the orthonormal
basis has ``N* = N^T W``).
"""

from __future__ import annotations

import numpy as np

from dexlang.forces.grip import ContactLayout, grip_length, null_space

__all__ = ["BASES", "pair_list", "squeeze_basis", "internal_basis", "basis_pseudo_inverse"]

BASES: tuple[str, ...] = ("pairwise-squeeze", "orthonormal")


def pair_list(fno: int) -> list[tuple[int, int]]:
    """The finger pairs ``(i, j)``, ``i < j``, in the column order of the squeeze basis."""
    return [(i, j) for i in range(fno) for j in range(i + 1, fno)]


def squeeze_basis(positions: np.ndarray, rotations: np.ndarray, layout: ContactLayout) -> np.ndarray:
    """Pairwise squeeze vectors (S, sum cmod, npairs) in contact-frame components (all PF)."""
    s, n = positions.shape[:2]
    pairs = pair_list(n)
    out = np.zeros((s, layout.ncomp, len(pairs)))
    for k, (i, j) in enumerate(pairs):
        e = positions[:, j] - positions[:, i]
        e = e / np.linalg.norm(e, axis=-1, keepdims=True)
        out[:, layout.col[i], k] = np.einsum("sba,sb->sa", rotations[:, i], e)
        out[:, layout.col[j], k] = -np.einsum("sba,sb->sa", rotations[:, j], e)
    return out


def internal_basis(
    g: np.ndarray,
    positions: np.ndarray,
    rotations: np.ndarray,
    layout: ContactLayout,
    prefer: str = "pairwise-squeeze",
    rank: np.ndarray | None = None,
) -> tuple[np.ndarray, str, int]:
    """``(N, basis_name, ndim)`` for a batch of grips ``G`` (S, 6, m).

    The squeeze basis is used when ``prefer == "pairwise-squeeze"``, every contact is PF, the
    number of pairs equals ``ndim`` and the squeezes have full rank ``ndim`` at every step;
    otherwise the orthonormal basis.  ``rank`` (S,): the grips' rank in the layout's scales
    when known already (:func:`~dexlang.forces.grip.right_inverse` gives it); then the null
    space's own decomposition is made only for the orthonormal basis."""

    def orthonormal() -> tuple[np.ndarray, int]:
        return null_space(g, column_scale=layout.column_scale, length=grip_length(positions))

    n_orth = None
    if rank is not None and rank.size and (rank == rank.flat[0]).all():
        ndim = np.asarray(g).shape[-1] - int(rank.flat[0])
    else:  # the null space's own rank (it refuses ranks that differ between steps)
        n_orth, ndim = orthonormal()
    specs = layout.specs
    fno = len(specs)
    if (
        prefer == "pairwise-squeeze"
        and all(sp.kind.squeeze_basis for sp in specs)
        and fno >= 2
        and fno * (fno - 1) // 2 == ndim
        and ndim > 0
    ):
        sq = squeeze_basis(positions, rotations, layout)
        sv = np.linalg.svd(sq, compute_uv=False)
        if np.all(sv[..., -1] > 1e-8 * sv[..., 0]):
            return sq, "pairwise-squeeze", ndim
    if n_orth is None:
        n_orth, ndim = orthonormal()
    return n_orth, "orthonormal", ndim


def basis_pseudo_inverse(n: np.ndarray, metric: np.ndarray) -> np.ndarray:
    """``N*`` (S, ndim, m) ``= (N^T W N)^-1 N^T W`` with ``W = diag(metric)`` (``N* N = I``)."""
    ntw = np.swapaxes(n, -1, -2) * metric
    return np.linalg.solve(ntw @ n, ntw)

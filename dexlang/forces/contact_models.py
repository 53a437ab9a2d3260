"""Contact models P, PF and SF (report sec. 4.1) and their linearisation (sec. 6.1).

Sign convention (decided here, used by the whole force core)
-------------------------------------------------------------
Every contact ``i`` has a contact frame ``C_oi`` on the object: origin at the contact point,
x and y axes spanning the tangent plane, **z along the object's OUTWARD surface normal**
(``A_oi,o`` has these axes as columns, in the object frame).  The contact force vector
``f_i`` (``cmod_i`` components, report ``o_i f_o_i``) is the force (and, for SF, the moment
about the normal) **exerted by the finger on the object**, in contact-frame components:

* P:  ``f_i = (f_z,)``
* PF: ``f_i = (f_x, f_y, f_z)``
* SF: ``f_i = (f_x, f_y, f_z, m_z)``  (``m_z`` torsional moment about the normal, N m)

A finger can only push, so it pushes *into* the object, i.e. against the outward normal:
``f_z <= 0`` (the report's "the force has to be negative").  ``|f_z| = -f_z`` is the normal
force magnitude.

True constraints (sec. 4.1), as implemented:

* unilateral and bounded: ``-f_max <= f_z <= 0``;
* friction cone (PF, SF): ``f_x^2 + f_y^2 <= mu^2 f_z^2``.  The report prints
  ``<= mu_t f_z^2`` (``mu`` not squared); that is dimensionally a typo, we read it as
  the Coulomb cone with half-angle ``atan(mu)``;
* torsion (SF): ``|m_z| <= mu_n |f_z| = -mu_n f_z``.  The report prints ``mu_n f_z``, which
  is negative under its own sign convention; we use the magnitude.  ``mu_n`` is a length (m).

Linearised constraints (sec. 6.1): ``F_i f_i >= c_i`` with ``2 cmod_i`` rows, the cone
replaced by the inscribed square pyramid ``|f_x|, |f_y| <= mu' |f_z|`` with
``mu' = mu / sqrt(2)`` (report Fig. 7): every force that satisfies the pyramid satisfies the
true cone, so the linear planner is conservative.  Row order (and names used in results):

* P  : ``unilateral``, ``fmax``
* PF : ``unilateral``, ``cone x+``, ``cone x-``, ``cone y+``, ``cone y-``, ``fmax``
* SF : ``unilateral``, ``cone x+``, ``cone x-``, ``cone y+``, ``cone y-``,
  ``torsion +``, ``torsion -``, ``fmax``

``cone x+`` is the face hit when ``f_x`` grows positive: ``-f_x - mu' f_z >= 0``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "MODELS",
    "CMOD",
    "ContactSpec",
    "contact_matrix",
    "force_selector",
    "moment_selector",
    "friction_rows",
    "friction_row_names",
    "linearised_mu",
    "in_true_cone",
    "cone_distance",
    "pyramid_distance",
    "omega_max",
]

MODELS: tuple[str, ...] = ("P", "PF", "SF")
CMOD: dict[str, int] = {"P": 1, "PF": 3, "SF": 4}


@dataclass(frozen=True)
class ContactSpec:
    """One finger contact (report sec. 4.1).

    ``model`` is ``"P"``, ``"PF"`` or ``"SF"``; ``mu`` the tangential Coulomb coefficient
    ``mu_t`` (true cone); ``mu_n`` (m) the SF torsion coefficient, ``|m_z| <= mu_n |f_z|``
    (ignored for P and PF); ``f_max`` (N) the largest normal force the finger may apply;
    ``finger`` the finger's name, for messages (empty: messages use the contact's index).
    """

    model: str
    mu: float
    mu_n: float
    f_max: float
    finger: str = ""

    def __post_init__(self) -> None:
        if self.model not in CMOD:
            raise ValueError(f"unknown contact model {self.model!r}; expected one of {MODELS}")
        if not (self.mu >= 0.0) or not np.isfinite(self.mu):
            raise ValueError(f"mu must be finite and >= 0, got {self.mu}")
        if not (self.mu_n >= 0.0) or not np.isfinite(self.mu_n):
            raise ValueError(f"mu_n must be finite and >= 0, got {self.mu_n}")
        if not (self.f_max > 0.0) or not np.isfinite(self.f_max):
            raise ValueError(f"f_max must be finite and > 0, got {self.f_max}")

    @property
    def cmod(self) -> int:
        """Number of transmitted force components ``cmod_i`` (1, 3 or 4)."""
        return CMOD[self.model]


def contact_matrix(model: str) -> np.ndarray:
    """The contact matrix ``Q_i`` (6 x cmod_i) of sec. 4.1: contact-frame wrench = ``Q_i f_i``."""
    c = CMOD[model]
    q = np.zeros((6, c))
    if model == "P":
        q[2, 0] = 1.0
    else:
        q[0, 0] = q[1, 1] = q[2, 2] = 1.0
        if model == "SF":
            q[5, 3] = 1.0
    return q


def force_selector(model: str) -> np.ndarray:
    """Rows 0-2 of ``Q_i``: the contact-frame force part (3 x cmod_i)."""
    return contact_matrix(model)[:3]


def moment_selector(model: str) -> np.ndarray:
    """Rows 3-5 of ``Q_i``: the contact-frame moment part (3 x cmod_i)."""
    return contact_matrix(model)[3:]


def linearised_mu(mu: float) -> float:
    """``mu' = mu / sqrt(2)``: the inscribed friction pyramid of sec. 6.1 (Fig. 7)."""
    return mu / np.sqrt(2.0)


def friction_row_names(model: str) -> list[str]:
    """Names of the rows of ``F_i`` in order (see module docstring)."""
    if model == "P":
        return ["unilateral", "fmax"]
    names = ["unilateral", "cone x+", "cone x-", "cone y+", "cone y-"]
    if model == "SF":
        names += ["torsion +", "torsion -"]
    return names + ["fmax"]


def friction_rows(spec: ContactSpec, pyramid_mu: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(F_i, c_i)`` of sec. 6.1 such that the linearised constraints read ``F_i f_i >= c_i``.

    ``pyramid_mu`` overrides the pyramid coefficient (default ``mu / sqrt(2)``, inscribed);
    pass ``spec.mu`` for the circumscribed pyramid, which contains the true cone.
    """
    m = linearised_mu(spec.mu) if pyramid_mu is None else float(pyramid_mu)
    if spec.model == "P":
        f = np.array([[-1.0], [1.0]])
        c = np.array([0.0, -spec.f_max])
        return f, c
    rows = [
        [0.0, 0.0, -1.0],  # unilateral: -f_z >= 0
        [-1.0, 0.0, -m],  # cone x+: f_x <= m |f_z|
        [1.0, 0.0, -m],  # cone x-: f_x >= -m |f_z|
        [0.0, -1.0, -m],  # cone y+
        [0.0, 1.0, -m],  # cone y-
    ]
    if spec.model == "SF":
        rows = [r + [0.0] for r in rows]
        # torsion |m_z| <= mu_n |f_z| written in newtons (divided by mu_n) like every other
        # row, so that the row-normalised distances of sec. 6.3 compare like with like
        inv = 1.0 / spec.mu_n if spec.mu_n > 0 else None
        rows += (
            [[0.0, 0.0, -1.0, -inv], [0.0, 0.0, -1.0, inv]]
            if inv is not None
            else [[0.0, 0.0, 0.0, -1.0], [0.0, 0.0, 0.0, 1.0]]
        )
        rows += [[0.0, 0.0, 1.0, 0.0]]
    else:
        rows += [[0.0, 0.0, 1.0]]
    f = np.array(rows)
    c = np.zeros(f.shape[0])
    c[-1] = -spec.f_max
    return f, c


def _split(model: str, f: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Normal component ``fz``, tangential magnitude and torsion of contact forces ``(..., cmod)``."""
    if model == "P":
        fz = f[..., 0]
        return fz, np.zeros_like(fz), np.zeros_like(fz)
    fz = f[..., 2]
    ft = np.hypot(f[..., 0], f[..., 1])
    mz = f[..., 3] if model == "SF" else np.zeros_like(fz)
    return fz, ft, mz


def in_true_cone(spec: ContactSpec, f: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Whether contact forces ``f (..., cmod)`` satisfy the true constraints of sec. 4.1.

    ``tol`` is an absolute slack in newtons (N m for torsion)."""
    fz, ft, mz = _split(spec.model, np.asarray(f, dtype=float))
    n = -fz
    ok = (n >= -tol) & (n <= spec.f_max + tol)
    if spec.model != "P":
        ok &= ft <= spec.mu * n + tol
    if spec.model == "SF":
        ok &= np.abs(mz) <= spec.mu_n * n + tol
    return ok


def cone_distance(spec: ContactSpec, f: np.ndarray) -> np.ndarray:
    """Stability ``Psi_i`` of sec. 5: distance of ``f (..., cmod)`` to the side and bottom faces.

    Inside the truncated cone: ``min(|f - Pi_s(f)|, |f - Pi_b(f)|)`` with the side distance
    ``(mu |f_z| - |f_t|) / sqrt(1 + mu^2)`` (Euclidean distance to the cone surface) and the
    bottom-face distance ``f_max - |f_z|``; for SF also the torsion margin in newtons
    ``(|f_z| - |m_z| / mu_n) / sqrt(2)`` (the torsion condition divided by ``mu_n``, so that
    it is commensurable with the force distances).  Outside: 0 (the report's definition).
    For P contacts the side is the normal line itself: distance to the two end points.
    """
    fz, ft, mz = _split(spec.model, np.asarray(f, dtype=float))
    n = -fz
    d = np.minimum(n, spec.f_max - n) if spec.model == "P" else spec.f_max - n
    if spec.model != "P":
        d = np.minimum(d, (spec.mu * n - ft) / np.sqrt(1.0 + spec.mu**2))
    if spec.model == "SF" and spec.mu_n > 0:  # in newtons, as the linear rows
        d = np.minimum(d, (n - np.abs(mz) / spec.mu_n) / np.sqrt(2.0))
    inside = in_true_cone(spec, f, tol=0.0)
    return np.where(inside, np.maximum(d, 0.0), 0.0)


def pyramid_distance(spec: ContactSpec, f: np.ndarray) -> np.ndarray:
    """As :func:`cone_distance` but for the linearised pyramid of sec. 6.1 (``mu' = mu/sqrt 2``):
    ``min_r (F_r f - c_r) / |F_r|`` clipped at 0."""
    fm, c = friction_rows(spec)
    norms = np.linalg.norm(fm, axis=1)
    d = (np.asarray(f, dtype=float) @ fm.T - c) / norms
    return np.maximum(d.min(axis=-1), 0.0)


def omega_max(specs: Sequence[ContactSpec]) -> float:
    """``Omega_max = sum_i sqrt((mu_i f_max,i)^2 + f_max,i^2)`` of sec. 5 (N)."""
    return float(sum(np.hypot(s.mu * s.f_max, s.f_max) for s in specs))

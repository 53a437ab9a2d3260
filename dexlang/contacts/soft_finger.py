"""SF: the soft-finger contact (report sec. 4.1, 6.1).

``Q_SF`` transmits the force and the torsional moment about the normal,
``f_i = (f_x, f_y, f_z, m_z)``; true constraints as PF plus ``|m_z| <= mu_n |f_z|`` (the report
prints ``mu_n f_z``, negative under its own sign convention; the magnitude is meant).  ``mu_n``
is a length (m).

Units: the torsion row is written in newtons, divided by ``mu_n``
(``-f_z -+ m_z / mu_n >= 0``), like every other row, so that the row-normalised distances of
sec. 6.3 compare like with like; its value is reported in N·m (times ``mu_n``).  In lengths of
contact forces a torsion ``m_z`` counts as ``m_z / mu_n`` newtons (:meth:`column_scale`), which
makes the manipulation force law and the margins independent of the unit of length.  Row order:
PF's five, then ``torsion +``, ``torsion -``, then ``fmax``.
"""

from __future__ import annotations

import numpy as np

from dexlang.contacts.model import Cone, ContactModel
from dexlang.contacts.point_friction import linearised_mu, pyramid_cone_rows
from dexlang.contacts.registry import register_contact_model
from dexlang.contacts.spec import ContactSpec

__all__ = ["SoftFingerContact", "SOFT_FINGER"]


class SoftFingerContact(ContactModel):
    """The soft-finger contact SF."""

    name = "SF"
    title = "soft-finger contact (a force in the cone and a torsion about the normal)"
    cmod = 4
    parameters = ("mu", "mu_n")
    normal = 2
    torsion = 3
    draws_cone = True

    def contact_matrix(self) -> np.ndarray:
        q = np.zeros((6, 4))
        q[:3, :3] = np.eye(3)
        q[5, 3] = 1.0
        return q

    def pyramid_rows(
        self, spec: ContactSpec, pyramid_mu: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        m = linearised_mu(spec.mu) if pyramid_mu is None else float(pyramid_mu)
        inv = 1.0 / spec.mu_n
        rows = pyramid_cone_rows(m, 4) + [[0.0, 0.0, -1.0, -inv], [0.0, 0.0, -1.0, inv], [0.0, 0.0, 1.0, 0.0]]
        rhs = np.zeros(len(rows))
        rhs[-1] = -spec.f_max
        return np.array(rows), rhs

    def row_names(self) -> tuple[str, ...]:
        return ("unilateral", "cone x+", "cone x-", "cone y+", "cone y-", "torsion +", "torsion -", "fmax")

    def row_units(self) -> tuple[str, ...]:
        return ("N",) * 5 + ("N*m", "N*m", "N")

    def row_scale(self, spec: ContactSpec) -> np.ndarray:
        scale = np.ones(8)
        scale[5:7] = spec.mu_n
        return scale

    def distance_rows(self, spec: ContactSpec) -> tuple[np.ndarray, np.ndarray]:
        rows, rhs = super().distance_rows(spec)
        torsion = np.array([[0.0, 0.0, -1.0, -1.0 / spec.mu_n], [0.0, 0.0, -1.0, 1.0 / spec.mu_n]]) / np.sqrt(
            2.0
        )
        return np.vstack([rows, torsion]), np.concatenate([rhs, [0.0, 0.0]])

    def distance_row_names(self) -> tuple[str, ...]:
        return ("unilateral", "fmax", "torsion +", "torsion -")

    def distance_row_units(self, spec: ContactSpec) -> tuple[tuple[str, float], ...]:
        torsion = ("N*m", float(np.sqrt(2.0) * spec.mu_n))  # (|m_z| - mu_n |f_z|) in N·m
        return (("N", 1.0), ("N", 1.0), torsion, torsion)

    def cones(self, spec: ContactSpec) -> tuple[Cone, ...]:
        return (Cone(2, (0, 1)),)

    def column_scale(self, spec: ContactSpec) -> np.ndarray:
        return np.array([1.0, 1.0, 1.0, spec.mu_n])

    def validate(self, spec: ContactSpec) -> None:
        super().validate(spec)
        if not spec.mu_n > 0.0:
            raise ValueError(f"an SF contact needs mu_n > 0, got {spec.mu_n}")


SOFT_FINGER = register_contact_model(SoftFingerContact())

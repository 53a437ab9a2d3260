"""PF: the point contact with friction (report sec. 4.1, 6.1).

``Q_PF = (I_3; 0)``, ``f_i = (f_x, f_y, f_z)``; true constraints ``-f_max <= f_z <= 0`` and
the Coulomb cone ``f_x^2 + f_y^2 <= mu^2 f_z^2`` (the report prints ``<= mu_t f_z^2``: a typo,
read as the cone of half-angle ``atan(mu)``).  Linearised (sec. 6.1, Fig. 7) by the inscribed
square pyramid ``|f_x|, |f_y| <= mu' |f_z|`` with ``mu' = mu / sqrt(2)``, so every force the
linear planner admits is inside the true cone.  Row order: ``unilateral``, ``cone x+``
(``f_x`` growing positive: ``-f_x - mu' f_z >= 0``), ``cone x-``, ``cone y+``, ``cone y-``,
``fmax``.
"""

from __future__ import annotations

import numpy as np

from dexlang.contacts.model import Cone, ContactModel
from dexlang.contacts.registry import register_contact_model
from dexlang.contacts.spec import ContactSpec

__all__ = ["PointFrictionContact", "POINT_FRICTION", "linearised_mu", "pyramid_cone_rows"]


def linearised_mu(mu: float) -> float:
    """``mu' = mu / sqrt(2)``: the inscribed friction pyramid of sec. 6.1 (Fig. 7)."""
    return mu / np.sqrt(2.0)


def pyramid_cone_rows(m: float, width: int) -> list[list[float]]:
    """The unilateral row and the four pyramid faces with coefficient ``m`` over components
    ``(f_x, f_y, f_z, ...)`` of a contact with ``width`` components."""
    rows = [
        [0.0, 0.0, -1.0],  # unilateral: -f_z >= 0
        [-1.0, 0.0, -m],  # cone x+: f_x <= m |f_z|
        [1.0, 0.0, -m],  # cone x-: f_x >= -m |f_z|
        [0.0, -1.0, -m],  # cone y+
        [0.0, 1.0, -m],  # cone y-
    ]
    return [r + [0.0] * (width - 3) for r in rows]


class PointFrictionContact(ContactModel):
    """The point contact with friction PF."""

    name = "PF"
    title = "point contact with friction (a force inside the friction cone)"
    cmod = 3
    parameters = ("mu",)
    normal = 2
    squeeze_basis = True
    draws_cone = True

    def contact_matrix(self) -> np.ndarray:
        q = np.zeros((6, 3))
        q[:3] = np.eye(3)
        return q

    def pyramid_rows(
        self, spec: ContactSpec, pyramid_mu: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        m = linearised_mu(spec.mu) if pyramid_mu is None else float(pyramid_mu)
        rows = np.array(pyramid_cone_rows(m, 3) + [[0.0, 0.0, 1.0]])
        rhs = np.zeros(len(rows))
        rhs[-1] = -spec.f_max
        return rows, rhs

    def row_names(self) -> tuple[str, ...]:
        return ("unilateral", "cone x+", "cone x-", "cone y+", "cone y-", "fmax")

    def cones(self, spec: ContactSpec) -> tuple[Cone, ...]:
        return (Cone(2, (0, 1)),)


POINT_FRICTION = register_contact_model(PointFrictionContact())

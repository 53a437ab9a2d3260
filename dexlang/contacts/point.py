"""P: the frictionless point contact (report sec. 4.1, 6.1).

Only a normal force is transmitted: ``Q_P = (0 0 1 0 0 0)^T``, ``f_i = (f_z,)`` with
``-f_max <= f_z <= 0``; linearised (sec. 6.1) ``F_P = (-1, 1)^T``, ``c_P = (0, -f_max)``.
"""

from __future__ import annotations

import numpy as np

from dexlang.contacts.model import ContactModel
from dexlang.contacts.registry import register_contact_model
from dexlang.contacts.spec import ContactSpec

__all__ = ["PointContact", "POINT"]


class PointContact(ContactModel):
    """The frictionless point contact P."""

    name = "P"
    title = "point contact without friction (normal force only)"
    cmod = 1
    normal = 0

    def contact_matrix(self) -> np.ndarray:
        q = np.zeros((6, 1))
        q[2, 0] = 1.0
        return q

    def pyramid_rows(
        self, spec: ContactSpec, pyramid_mu: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        return np.array([[-1.0], [1.0]]), np.array([0.0, -spec.f_max])

    def row_names(self) -> tuple[str, ...]:
        return ("unilateral", "fmax")


POINT = register_contact_model(PointContact())

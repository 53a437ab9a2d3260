"""A test-only contact model in one file: PF8, a point contact with friction whose cone is
linearised by the inscribed regular *octagonal* pyramid (instead of PF's square one).

It exists to prove the seam: registering the model this module defines is all it takes for the language to
accept ``model PF8``, the force core to build its rows, plans to record it and the preview to draw
it (docs/extending.md).  The octagon hugs the cone more closely than the square (its inscribed
coefficient is ``mu cos(pi/8)`` against ``mu / sqrt(2)``), so its margins lie between PF's and the
true cone's.
"""

from __future__ import annotations

import numpy as np

from dexlang.contacts import ContactSpec
from dexlang.contacts.point_friction import PointFrictionContact

_ANGLES = np.arange(8) * np.pi / 4


class OctagonalPointFriction(PointFrictionContact):
    """PF with an octagonal friction pyramid: PF's contact matrix, parameters and cone, its own
    pyramid rows."""

    name = "PF8"
    title = "point contact with friction, octagonal pyramid (test model)"

    def pyramid_rows(
        self, spec: ContactSpec, pyramid_mu: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        # the octagon inscribed in the circle of radius mu |f_z|: faces at mu cos(pi/8) |f_z|
        m = spec.mu * np.cos(np.pi / 8) if pyramid_mu is None else float(pyramid_mu)
        faces = [[-np.cos(a), -np.sin(a), -m] for a in _ANGLES]  # c_a . f_t <= m |f_z|
        rows = np.array([[0.0, 0.0, -1.0], *faces, [0.0, 0.0, 1.0]])
        rhs = np.zeros(len(rows))
        rhs[-1] = -spec.f_max
        return rows, rhs

    def row_names(self) -> tuple[str, ...]:
        return ("unilateral", *(f"cone {k * 45} deg" for k in range(8)), "fmax")


#: Registered by the tests that use it, only while they run (tests/contacts/test_contacts_extension.py).
PF8 = OctagonalPointFriction()

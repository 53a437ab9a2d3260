"""Parameters of the Whitney peg-in-hole problem: hole, compliant support, initial errors, phases.

Frames and units (SI throughout)
--------------------------------
Everything is 2-D, in the x-z plane of the **hole frame**:

* origin at the centre of the **mouth**: the circle where the chamfer ends and the cylindrical
  bore begins (the mouth edges are the points ``(+-R, 0)``, ``R = D/2``);
* ``z`` along the hole axis, pointing **out** of the hole (up); ``x`` lateral; ``y = z x x``;
* the bore wall is ``|x| = R`` for ``-hole_depth <= z <= 0``; the chamfer is the straight segment
  from the mouth edge ``(R, 0)`` to the top edge ``(R + w, w cot(alpha))`` (and its mirror), with
  ``w`` the chamfer width and ``alpha`` its angle measured from the hole axis; the block's top
  face is ``z = h_c = w cot(alpha)`` for ``|x| >= R + w``.

The peg is a rigid cylinder of radius ``r``; its axis is the peg's own z axis, its **tip** is the
centre of its lower end face.  Its pose is the tip position ``(x_t, z_t)`` and the tilt ``theta``,
a rotation about ``+y`` (right-hand rule): the peg axis is ``a = (sin theta, cos theta)`` and the
peg's own x axis ``b = (cos theta, -sin theta)``; ``theta > 0`` leans the peg's upper part towards
``+x``.  The two bottom corners are ``T +- r b``.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from msgspec import Struct

from dexlang.errors import PhysicsError

__all__ = [
    "PegHoleGeometry",
    "Compliance",
    "InitialError",
    "Phase",
    "jamming_parallelogram",
]


class PegHoleGeometry(Struct, frozen=True):
    """Peg, hole and friction.

    Attributes
    ----------
    peg_radius:
        ``r`` [m], peg diameter ``d = 2 r``.
    hole_diameter:
        ``D`` [m], must exceed ``d``.
    hole_depth:
        ``H`` [m], depth of the cylindrical bore below the mouth.
    chamfer_width:
        ``w`` [m], lateral width of the chamfer (``0`` for a sharp edge).
    chamfer_angle:
        ``alpha`` [rad], angle of the chamfer surface from the hole axis, ``0 < alpha < pi/2``
        (``pi/4`` is the usual 45 degree chamfer).
    mu:
        Coulomb friction coefficient between peg and hole (same at every contact).
    """

    peg_radius: float
    hole_diameter: float
    hole_depth: float
    chamfer_width: float
    chamfer_angle: float
    mu: float

    def __post_init__(self) -> None:
        if not (self.peg_radius > 0 and self.hole_diameter > 2 * self.peg_radius):
            raise PhysicsError(
                "the hole must be wider than the peg",
                peg_diameter=2 * self.peg_radius,
                hole_diameter=self.hole_diameter,
            )
        if not self.hole_depth > 0:
            raise PhysicsError("hole depth must be positive", hole_depth=self.hole_depth)
        if self.chamfer_width < 0:
            raise PhysicsError("chamfer width must be >= 0", chamfer_width=self.chamfer_width)
        if not 0 < self.chamfer_angle < math.pi / 2:
            raise PhysicsError(
                "chamfer angle must lie in (0, pi/2) rad from the hole axis",
                chamfer_angle=self.chamfer_angle,
            )
        if self.mu < 0:
            raise PhysicsError("friction coefficient must be >= 0", mu=self.mu)

    @property
    def hole_radius(self) -> float:
        """``R = D/2`` [m]."""
        return 0.5 * self.hole_diameter

    @property
    def peg_diameter(self) -> float:
        """``d = 2 r`` [m]."""
        return 2.0 * self.peg_radius

    @property
    def clearance(self) -> float:
        """Diametral clearance ``D - d`` [m]."""
        return self.hole_diameter - self.peg_diameter

    @property
    def clearance_ratio(self) -> float:
        """Whitney's clearance ratio ``c = (D - d) / D`` (dimensionless)."""
        return self.clearance / self.hole_diameter

    @property
    def chamfer_height(self) -> float:
        """``h_c = w cot(alpha)`` [m]: height of the chamfer's top edge above the mouth."""
        return self.chamfer_width / math.tan(self.chamfer_angle)

    @property
    def capture_range(self) -> float:
        """Largest lateral tip error [m] (zero tilt) for which the corner lands on the chamfer:
        ``R + w - r``."""
        return self.hole_radius + self.chamfer_width - self.peg_radius

    @property
    def wedging_tilt(self) -> float:
        """Whitney's wedging threshold ``c / mu`` [rad]: two-point contact at a tilt above it
        occurs at ``l / D < mu`` and may wedge."""
        return math.inf if self.mu == 0 else self.clearance_ratio / self.mu

    def two_point_depth(self, theta: float) -> float:
        """Small-angle depth ``l2 = c D / |theta|`` [m] at which a peg tilted by ``theta``
        touches both walls (Whitney: ``l theta = c D``)."""
        return math.inf if theta == 0 else self.clearance / abs(theta)

    def jamming_lambda(self, depth: float | np.ndarray) -> float | np.ndarray:
        """Whitney's ``lambda = l / (2 r mu)`` (dimensionless) at insertion depth ``l`` [m];
        infinite without friction (nothing can jam by friction)."""
        if self.mu == 0.0:
            return np.full_like(np.asarray(depth, dtype=float), np.inf) if np.ndim(depth) else float("inf")
        return depth / (2.0 * self.peg_radius * self.mu)


class Compliance(Struct, frozen=True):
    """The peg's compliant support (the hand's stiffness spec), a diagonal stiffness at the
    compliance centre.

    The support holds the peg at a **compliance centre** ``C`` on the peg axis, ``L_g`` above
    the tip.  The stiffness is diagonal there, in hole-frame directions: a lateral deflection
    ``u`` of ``C`` costs the force ``-K_x u`` (on the peg, at ``C``), a tilt deflection ``phi``
    the moment ``-K_theta phi``, an axial deflection ``w`` the force ``-K_z w``.

    Attributes
    ----------
    k_lateral:
        ``K_x`` [N/m] > 0.
    k_angular:
        ``K_theta`` [N m/rad] > 0.
    center_height:
        ``L_g`` [m] >= 0, distance of the compliance centre above the peg tip along the axis
        (a remote centre compliance has ``L_g`` close to 0).
    k_axial:
        ``K_z`` [N/m].  The default ``math.inf`` means the axial motion is *commanded*
        (position controlled): the tip depth follows the command exactly (up to the
        ``L_g (cos theta0 - cos theta)`` shift of a tilting peg) and the insertion force is
        whatever the contacts need.  A finite value makes the tip lag the command by
        ``F_z / K_z``.
    """

    k_lateral: float
    k_angular: float
    center_height: float
    k_axial: float = math.inf

    def __post_init__(self) -> None:
        if not (self.k_lateral > 0 and self.k_angular > 0 and self.k_axial > 0):
            raise PhysicsError(
                "support stiffnesses must be positive",
                k_lateral=self.k_lateral,
                k_angular=self.k_angular,
                k_axial=self.k_axial,
            )
        if self.center_height < 0:
            raise PhysicsError(
                "the compliance centre must lie on the peg axis above the tip",
                center_height=self.center_height,
            )


class InitialError(Struct, frozen=True):
    """Positioning errors of the commanded peg pose relative to the hole.

    Attributes
    ----------
    lateral:
        ``eps0`` [m]: x of the (undeflected) tip relative to the hole axis.
    tilt:
        ``theta0`` [rad]: tilt of the undeflected peg about ``+y``.
    axial:
        ``a`` [m]: error of the hole's height along z: the actual mouth lies ``a`` above its
        nominal height, so contact begins ``a`` earlier in the commanded stroke (``a < 0``:
        later).
    """

    lateral: float
    tilt: float
    axial: float = 0.0


class Phase(IntEnum):
    """The state of the insertion at one sample."""

    FREE = 0
    """No contact (approach above the hole, or sliding freely inside the bore)."""
    CHAMFER = 1
    """A bottom corner of the peg on the chamfer (or pinned at the mouth edge between the
    chamfer and the bore)."""
    ONE_POINT = 2
    """One contact in the bore: the peg's side on the mouth edge, or a corner on the wall."""
    TWO_POINT = 3
    """Side on one mouth edge and the opposite corner on the opposite wall."""
    JAMMED = 4
    """No quasi-static sliding equilibrium: the applied wrench lies outside the jamming
    parallelogram; the peg stops."""
    WEDGED = 5
    """Two-point contact reached at ``l / D < mu``: the contact forces can balance each other
    inside the friction cones; the peg stops."""
    INSERTED = 6
    """The peg's lowest corner reached the bottom of the hole: insertion complete."""


def jamming_parallelogram(geom: PegHoleGeometry, depth: float | np.ndarray) -> np.ndarray:
    """Whitney's jamming parallelogram at insertion depth ``l`` (small-angle form).

    In the plane ``(X, Y) = (F_x / F_z, M / (r F_z))`` of the wrench on the peg (the ratios are
    the same for the applied wrench and for the contact wrench, which is its negative), with
    ``M`` about the tip and this module's sign convention, the two contacts of two-point
    contact give, per unit normal force and friction opposing insertion:

    * mouth edge (side of the peg at height ``l`` above the tip): ``(F_x, F_z, M) =
      (-1, mu, -l - mu r)``, point ``(-1/mu, -1 - 2 lambda)``;
    * opposite corner on the wall: ``(1, mu, mu r)``, point ``(1/mu, 1)``;

    and the mirrored configuration (opposite tilt) the points ``(1/mu, 1 + 2 lambda)`` and
    ``(-1/mu, -1)``.  The two two-point sliding lines and the one-point lines
    ``|X| = 1/mu`` bound the parallelogram with ``lambda = l / (2 r mu)``; inside it the peg
    slides in, outside it friction can hold the applied wrench (jamming).

    Returns
    -------
    ``(..., 4, 2)`` vertices, counter-clockwise.
    """
    lam = np.asarray(geom.jamming_lambda(np.asarray(depth, dtype=float)))
    inv = 1.0 / geom.mu if geom.mu > 0 else math.inf
    out = np.empty(lam.shape + (4, 2))
    out[..., 0, 0], out[..., 0, 1] = -inv, -1.0 - 2.0 * lam
    out[..., 1, 0], out[..., 1, 1] = inv, 1.0
    out[..., 2, 0], out[..., 2, 1] = inv, 1.0 + 2.0 * lam
    out[..., 3, 0], out[..., 3, 1] = -inv, -1.0
    return out

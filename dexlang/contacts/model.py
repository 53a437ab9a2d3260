"""What a contact model is (report sec. 4.1, 6.1); one contact's parameters are
:class:`~dexlang.contacts.spec.ContactSpec`.

A :class:`ContactModel` declares everything the rest of dexlang needs to know about a kind of
finger contact, so that adding a model is one module (see ``docs/extending.md``):

* its name in the language (``model PF``) and the parameters it takes (``mu``, ``mu_n``; every
  model takes ``fmax``);
* the contact matrix ``Q_i`` (6 x cmod_i, sec. 4.1): which wrench components the contact
  transmits, in the contact frame ``C_o_i`` (z = the object's OUTWARD normal);
* the true constraints of sec. 4.1 as *distance rows* (affine, ``L f - l >= 0`` with each row
  a distance in newtons) and *cones* (``mu |f_z| - |(f_a, f_b)| >= 0``), from which membership,
  the stability ``Psi_i`` of sec. 5 and the second-order cone programme follow generically;
* the linearised constraints ``F_i f_i >= c_i`` of sec. 6.1 (the friction pyramid) with a
  name per row;
* the metric of its components (how a torsion in N·m counts against forces in N), used by the
  unit-consistent manipulation force law and by the margins;
* what the plan and the preview show of it.

Sign convention (the whole force core): the contact force vector ``f_i`` (``cmod_i``
components) is exerted **by the finger on the object**, in contact-frame components; a finger
pushes into the object, i.e. against the outward normal, so its normal component is ``<= 0``
and ``|f_z| = -f_z`` is the normal force.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np
from msgspec import Struct

if TYPE_CHECKING:
    from dexlang.contacts.spec import ContactSpec

__all__ = ["Cone", "ContactModel", "split_force"]


def split_force(force: np.ndarray, normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A contact force's normal force and tangential part (report sec. 4.1, Fig. 8).

    ``force`` (..., 3) is exerted by the finger on the object and ``normal`` (..., 3) is the
    object's outward unit normal, in the same frame.  Returns ``f_n`` (...,) = ``-f . n``, N,
    positive when the finger pushes, and ``f_t`` (..., 3) = ``f + f_n n``, the part in the
    tangent plane, so that ``f = -f_n n + f_t``.  The one place this split is written: the
    sensors, the figures, the preview and the MCAP export use it."""
    force, normal = np.asarray(force, dtype=float), np.asarray(normal, dtype=float)
    f_n = -np.einsum("...a,...a->...", force, normal)
    return f_n, force + f_n[..., None] * normal


class Cone(Struct, frozen=True):
    """A Coulomb cone ``mu |f[normal]| >= |(f[a], f[b])|`` on a contact's components."""

    normal: int
    tangent: tuple[int, int]


class ContactModel(ABC):
    """A kind of finger contact.  Subclasses set the class attributes and implement the rows."""

    #: The name in the language and in plans (``P``, ``PF``, ``SF``).
    name: str
    #: A short description for help texts.
    title: str
    #: ``cmod_i``: the number of transmitted components.
    cmod: int
    #: The language parameters it needs besides ``fmax`` (``mu``, ``mu_n``).
    parameters: tuple[str, ...] = ()
    #: Index of the normal component ``f_z`` in ``f_i``.
    normal: int
    #: Index of the torsional moment about the normal in ``f_i``, if the model transmits one.
    torsion: int | None = None
    #: Whether the pairwise-squeeze basis of the null space applies (pure point contacts with
    #: friction: a squeeze between two contacts is a pair of forces along their connecting line).
    squeeze_basis: bool = False
    #: The preview draws a friction cone at the contact.
    draws_cone: bool = False

    @abstractmethod
    def contact_matrix(self) -> np.ndarray:
        """``Q_i`` (6, cmod): contact-frame wrench ``(f, m) = Q_i f_i`` (sec. 4.1)."""

    @abstractmethod
    def pyramid_rows(
        self, spec: ContactSpec, pyramid_mu: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(F_i, c_i)`` of sec. 6.1: the linearised constraints ``F_i f_i >= c_i``.

        ``pyramid_mu`` overrides the pyramid's coefficient (default: the inscribed pyramid, so
        that every force it admits is inside the true cone); ``spec.mu`` gives the
        circumscribed one, which contains the cone."""

    @abstractmethod
    def row_names(self) -> tuple[str, ...]:
        """The name of each row of :meth:`pyramid_rows`, in order."""

    def distance_rows(self, spec: ContactSpec) -> tuple[np.ndarray, np.ndarray]:
        """``(L, l)``: the affine part of the true constraints as distances in newtons,
        ``L f - l >= 0`` (default: the unilateral and ``f_max`` faces of the normal force)."""
        rows = np.zeros((2, self.cmod))
        rows[0, self.normal] = -1.0  # |f_z| >= 0: the finger pushes
        rows[1, self.normal] = 1.0  # f_max - |f_z| >= 0
        return rows, np.array([0.0, -spec.f_max])

    def distance_row_names(self) -> tuple[str, ...]:
        """The name of each row of :meth:`distance_rows`, in order."""
        return ("unilateral", "fmax")

    def distance_row_units(self, spec: ContactSpec) -> tuple[tuple[str, float], ...]:
        """Per distance row: the unit its violation is reported in and the factor from the
        row's distance (N) to that unit (N and 1 by default)."""
        return (("N", 1.0),) * len(self.distance_row_names())

    def cones(self, spec: ContactSpec) -> tuple[Cone, ...]:
        """The true Coulomb cones of the model (none for frictionless contacts)."""
        return ()

    def row_units(self) -> tuple[str, ...]:
        """The unit of each :meth:`pyramid_rows` row's value: ``N`` (default for all rows)."""
        return ("N",) * len(self.row_names())

    def row_scale(self, spec: ContactSpec) -> np.ndarray:
        """Factors turning each pyramid row's value into its :meth:`row_units` (a torsion row
        written in newtons, divided by ``mu_n``, is multiplied back into N·m)."""
        return np.ones(len(self.row_names()))

    def column_scale(self, spec: ContactSpec) -> np.ndarray:
        """``W_i^-1/2`` (cmod,): each component in newtons-equivalent per unit of its own.

        1 for forces; for a torsion ``mu_n`` (a torsion ``m`` counts as the normal force
        ``m / mu_n`` it needs).  The squared inverse is the metric ``W`` of contact-force
        lengths used by the manipulation force law and the margins."""
        return np.ones(self.cmod)

    def plan_friction(self, spec: ContactSpec) -> tuple[float, float]:
        """``(mu, mu_n)`` as the plan reports them (0 for what the model does not have)."""
        return (spec.mu if self.cones(spec) else 0.0), (spec.mu_n if self.torsion is not None else 0.0)

    def validate(self, spec: ContactSpec) -> None:
        """Raise ``ValueError`` when ``spec`` is not usable with this model."""
        if not (np.isfinite(spec.f_max) and spec.f_max > 0.0):
            raise ValueError(f"f_max must be finite and > 0, got {spec.f_max}")
        for name in ("mu", "mu_n"):
            value = getattr(spec, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {value}")

    # ------------------------------------------------------------------ derived, generic
    def force_rows(self) -> np.ndarray:
        """Rows 0-2 of ``Q_i`` (3, cmod): the contact-frame force."""
        return self.contact_matrix()[:3]

    def moment_rows(self) -> np.ndarray:
        """Rows 3-5 of ``Q_i`` (3, cmod): the contact-frame moment."""
        return self.contact_matrix()[3:]

    def in_true_cone(self, spec: ContactSpec, f: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Whether contact forces ``f (..., cmod)`` satisfy the true constraints (sec. 4.1);
        ``tol`` is an absolute slack in newtons."""
        return self.true_distance(spec, f, clip=False) >= -tol

    def true_distance(self, spec: ContactSpec, f: np.ndarray, clip: bool = True) -> np.ndarray:
        """The distance (N) of ``f (..., cmod)`` to the boundary of the true constraint set:
        the least over the distance rows and the cone sides, each cone's side distance being
        ``(mu |f_z| - |f_t|) / sqrt(1 + mu^2)``.  Negative outside; with ``clip`` the report's
        ``Psi_i`` of sec. 5 (0 outside)."""
        f = np.asarray(f, dtype=float)
        rows, rhs = self.distance_rows(spec)
        d = (f @ rows.T - rhs).min(axis=-1)
        for cone in self.cones(spec):
            normal = -f[..., cone.normal]
            tangential = np.hypot(f[..., cone.tangent[0]], f[..., cone.tangent[1]])
            d = np.minimum(d, (spec.mu * normal - tangential) / np.sqrt(1.0 + spec.mu**2))
        return np.maximum(d, 0.0) if clip else d

    def pyramid_distance(self, spec: ContactSpec, f: np.ndarray) -> np.ndarray:
        """As :meth:`true_distance` (clipped) for the linearised rows: ``min_r (F_r f - c_r) / |F_r|``."""
        rows, rhs = self.pyramid_rows(spec)
        d = (np.asarray(f, dtype=float) @ rows.T - rhs) / np.linalg.norm(rows, axis=1)
        return np.maximum(d.min(axis=-1), 0.0)

    def grasp_force_length(self, spec: ContactSpec, f: np.ndarray) -> np.ndarray:
        """``|f_h,i|`` for the security ``Omega`` of sec. 5: the length of the transmitted force
        (the torsion is not a force and does not count)."""
        return np.linalg.norm(np.asarray(f, dtype=float) @ self.force_rows().T, axis=-1)

    def pyramid_section(self, spec: ContactSpec, normal_force: float) -> np.ndarray:
        """The linearised cone's cross-section at the normal force ``normal_force`` (N; report
        sec. 6.1, Fig. 7 - PF's square, half-side ``mu / sqrt(2) f_n``): the vertices (K, 2),
        counter-clockwise, of the polygon of tangential forces (the first cone's tangent
        components: contact frame x, y) that :meth:`pyramid_rows` admit with ``|f_z| =
        normal_force`` and no torsion.  Empty (0, 2) for a model without a cone or at no
        normal force.  What the Fig. 8 view and the preview draw as the pyramid."""
        cones = self.cones(spec)
        if not cones or not normal_force > 0.0:
            return np.zeros((0, 2))
        from scipy.spatial import HalfspaceIntersection

        cone = cones[0]
        rows, rhs = self.pyramid_rows(spec)
        tangent = rows[:, list(cone.tangent)]
        faces = np.linalg.norm(tangent, axis=1) > 1e-12  # rows of f_z or torsion alone: no edge
        # F f >= c with f_z = -f_n:  a . t >= c + F_z f_n, i.e. -a . t + (c + F_z f_n) <= 0
        offset = rhs[faces] + rows[faces, cone.normal] * normal_force
        corners = HalfspaceIntersection(np.column_stack([-tangent[faces], offset]), np.zeros(2)).intersections
        angles = np.arctan2(corners[:, 1], corners[:, 0])
        return corners[np.argsort(angles)]

    def longest_force(self, spec: ContactSpec) -> float:
        """The longest admissible contact force, ``sqrt((mu f_max)^2 + f_max^2)`` with friction
        (the cone's rim at ``f_max``): one term of ``Omega_max`` (sec. 5)."""
        mu = spec.mu if self.cones(spec) else 0.0
        return float(np.hypot(mu * spec.f_max, spec.f_max))

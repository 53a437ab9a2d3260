"""Analytic contact surfaces: ``r(u, v)``, outward unit normal ``n(u, v)`` and their Jacobians.

Report sec. 3.3: the contact points are parameterised by two variables each,
``f r_t,f(eta)`` on the fingertip and ``o r_o,o(xi)`` on the object, with
``f v_t,f = f J_r eta_dot``, ``f n_t,f dot = f J_n eta_dot`` (and the same for ``xi``).
Every surface here evaluates all of ``r``, ``n``, ``J_r = dr/d(u, v)`` (3, 2) and
``J_n = dn/d(u, v)`` (3, 2) analytically and vectorised over many parameter pairs.

Parameterisations (in the surface owner's frame, ``C_f`` or ``C_o``):

* fingertip hemisphere, radius ``r``, centred at the origin of ``C_f``, dome toward ``+x``:
  ``n(eta) = (cos e1 cos e2, sin e1 cos e2, sin e2)``, ``r = r n``; ``eta = (0, 0)`` is the
  apex, the hemisphere is ``|e1| <= 90 deg`` (singular only on its rim, at ``e2 = +-90 deg``);
* sphere ``"sphere"`` (longitude, latitude): ``n = (cos lat cos lon, cos lat sin lon, sin lat)``;
* cylinder ``"side"`` (angle, height): ``r = (R cos a, R sin a, h)``, ``|h| <= L/2``;
* cylinder caps ``"top"`` / ``"bottom"`` (x, y) at ``z = +-L/2``, inside the radius;
* box faces ``"+x" "-x"`` (y, z), ``"+y" "-y"`` (x, z), ``"+z" "-z"`` (x, y): the two other
  object coordinates in axis order, within the half extents;
* ellipsoid ``"ellipsoid"`` (longitude, latitude) with semi-axes (a, b, c):
  ``r = (a cos lat cos lon, b cos lat sin lon, c sin lat)``, ``n`` the normalised gradient.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from msgspec import Struct

from dexlang.compiled.ir import ObjectDef, ShapeKind
from dexlang.errors import DexError

__all__ = [
    "SurfacePoint",
    "Surface",
    "HemisphereTip",
    "SphereSurface",
    "CylinderSide",
    "PlanarPatch",
    "EllipsoidSurface",
    "object_surface",
    "fingertip_surface",
    "surface_names",
    "unit_sphere_pack",
    "unit_sphere_pack_reference",
]


class SurfacePoint(Struct, frozen=True):
    """Surface data at m parameter pairs: ``r`` (m, 3), ``n`` (m, 3), ``J_r`` / ``J_n`` (m, 3, 2)."""

    r: np.ndarray
    n: np.ndarray
    J_r: np.ndarray
    J_n: np.ndarray


class Surface(ABC):
    """A two-parameter analytic surface patch with outward normals (report sec. 3.3).

    ``param_scale`` (2,): the natural size of each parameter (1 for angles in rad, a length in
    m for lengths); the rolling integrator uses it to make its equations dimensionless.
    """

    name: str
    param_scale: np.ndarray

    @abstractmethod
    def pack(self, uv: np.ndarray) -> np.ndarray:
        """Columns ``[r, J_r(u), J_r(v), n, J_n(u), J_n(v)]`` as one (m, 3, 6) array."""

    @abstractmethod
    def margin(self, uv: np.ndarray) -> np.ndarray:
        """Signed distance (m,) of the parameters from the patch border, >= 0 inside.

        In the units of the parameters (rad or m); negative means the point left the patch.
        """

    def product_form(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The pack as products, if it has that form: ``(a, b, c)`` (18,) each, with
        ``pack(uv)`` row-major (3, 6) entries ``T[a] * T[b] * c``, ``T = [cos u, cos v, sin u,
        sin v, u, v, 1, 0]`` (evaluated together with the fingertip's by the grasp); else None."""
        return None

    def evaluate(self, uv: np.ndarray) -> SurfacePoint:
        """``r``, ``n``, ``J_r``, ``J_n`` at the (m, 2) or (2,) parameters ``uv``."""
        uv2 = np.atleast_2d(np.asarray(uv, dtype=float))
        p = self.pack(uv2)
        return SurfacePoint(p[:, :, 0], p[:, :, 3], p[:, :, 1:3], p[:, :, 4:6])

    def r(self, uv: np.ndarray) -> np.ndarray:
        """Points ``r(u, v)`` (m, 3)."""
        return self.evaluate(uv).r

    def n(self, uv: np.ndarray) -> np.ndarray:
        """Outward unit normals ``n(u, v)`` (m, 3)."""
        return self.evaluate(uv).n

    def J_r(self, uv: np.ndarray) -> np.ndarray:  # noqa: N802 - the report's name
        """``dr/d(u, v)`` (m, 3, 2)."""
        return self.evaluate(uv).J_r

    def J_n(self, uv: np.ndarray) -> np.ndarray:  # noqa: N802 - the report's name
        """``dn/d(u, v)`` (m, 3, 2)."""
        return self.evaluate(uv).J_n

    def contains(self, uv: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """Whether each parameter pair lies on the patch (boolean (m,))."""
        return self.margin(np.atleast_2d(np.asarray(uv, dtype=float))) >= -tol


def unit_sphere_pack_reference(uv: np.ndarray) -> np.ndarray:
    """(m, 3, 3): ``n(lon, lat)``, ``dn/dlon``, ``dn/dlat`` of the unit sphere, written out
    entry by entry (the reference :func:`unit_sphere_pack` is tested against)."""
    c = np.cos(uv)
    s = np.sin(uv)
    c1, c2, s1, s2 = c[:, 0], c[:, 1], s[:, 0], s[:, 1]
    out = np.empty((uv.shape[0], 3, 3))
    out[:, 0, 0] = c1 * c2
    out[:, 1, 0] = s1 * c2
    out[:, 2, 0] = s2
    out[:, 0, 1] = -s1 * c2
    out[:, 1, 1] = c1 * c2
    out[:, 2, 1] = 0.0
    out[:, 0, 2] = -c1 * s2
    out[:, 1, 2] = -s1 * s2
    out[:, 2, 2] = c2
    return out


_ONE_ZERO: dict[int, np.ndarray] = {}


def _one_zero(m: int) -> np.ndarray:
    """A read-only (m, 2) array of columns 1 and 0 (cached per m)."""
    a = _ONE_ZERO.get(m)
    if a is None:
        a = np.tile(np.array([1.0, 0.0]), (m, 1))
        a.setflags(write=False)
        _ONE_ZERO[m] = a
    return a


# Row-major (3, 3) entries of [n, dn/du, dn/dv] as sign * T[a] * T[b], T = [cu, cv, su, sv, 1, 0].
_SPH_A = np.array([0, 2, 0, 2, 0, 2, 3, 5, 1])
_SPH_B = np.array([1, 1, 3, 1, 1, 3, 4, 5, 4])
_SPH_SIGN = np.array([1.0, -1.0, -1.0, 1.0, 1.0, -1.0, 1.0, 0.0, 1.0])


# The same over T8 = [cu, cv, su, sv, u, v, 1, 0] (Surface.product_form).
_SPH_A8 = np.array([0, 2, 0, 2, 0, 2, 3, 7, 1])
_SPH_B8 = np.array([1, 1, 3, 1, 1, 3, 6, 7, 6])


def unit_sphere_pack(uv: np.ndarray) -> np.ndarray:
    """(m, 3, 3): ``n = (cos u cos v, sin u cos v, sin v)``, ``dn/du``, ``dn/dv`` (few numpy calls)."""
    t = np.concatenate((np.cos(uv), np.sin(uv), _one_zero(uv.shape[0])), axis=1)
    return (t[:, _SPH_A] * t[:, _SPH_B] * _SPH_SIGN).reshape(-1, 3, 3)


class HemisphereTip(Surface):
    """The fingertip hemisphere of radius ``radius`` about the origin of ``C_f``, dome ``+x``.

    ``eta = (e1, e2)``: ``n = (cos e1 cos e2, sin e1 cos e2, sin e2)``, ``r = radius n``.
    """

    def __init__(self, radius: float) -> None:
        if not radius > 0.0:
            raise DexError(f"fingertip radius must be positive, not {radius}")
        self.name = "hemisphere"
        self.radius = float(radius)
        self.param_scale = np.ones(2)

    def unit_pack(self, uv: np.ndarray) -> np.ndarray:
        """(m, 3, 3): ``n``, ``dn/de1``, ``dn/de2`` (independent of the radius)."""
        return unit_sphere_pack(uv)

    def pack(self, uv: np.ndarray) -> np.ndarray:
        u = unit_sphere_pack(uv)
        return np.concatenate([self.radius * u, u], axis=2)

    def margin(self, uv: np.ndarray) -> np.ndarray:
        # The hemisphere is x >= 0, i.e. cos e1 cos e2 >= 0: |e1| <= pi/2 with |e2| <= pi/2.
        return np.minimum(np.pi / 2 - np.abs(uv[:, 0]), np.pi / 2 - np.abs(uv[:, 1]))


class SphereSurface(Surface):
    """An object sphere of radius ``radius`` about the object origin; ``xi = (lon, lat)``."""

    def __init__(self, radius: float) -> None:
        self.name = "sphere"
        self.radius = float(radius)
        self.param_scale = np.ones(2)

    def pack(self, uv: np.ndarray) -> np.ndarray:
        u = unit_sphere_pack(uv)
        return np.concatenate([self.radius * u, u], axis=2)

    def product_form(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        e = np.array([3 * i + c % 3 for i in range(3) for c in range(6)])
        scale = np.array([self.radius if c < 3 else 1.0 for _ in range(3) for c in range(6)])
        return _SPH_A8[e], _SPH_B8[e], _SPH_SIGN[e] * scale

    def margin(self, uv: np.ndarray) -> np.ndarray:
        # Latitude +-90 deg is the parameterisation's pole (J_r loses rank there).
        return np.pi / 2 - np.abs(uv[:, 1])


class CylinderSide(Surface):
    """The side of a cylinder about the object z axis; ``xi = (angle, height)``."""

    def __init__(self, radius: float, length: float) -> None:
        self.name = "side"
        self.radius = float(radius)
        self.length = float(length)
        self.param_scale = np.array([1.0, self.radius])
        r = self.radius
        self._coef = np.array([r, -r, 0, 1, -1, 0, r, r, 0, 1, 1, 0, 1, 0, 1, 0, 0, 0], dtype=float)

    # Row-major (3, 6) entries as coef * T[idx], T = [ca, ch, sa, sh, a, h, 1, 0].
    _IDX = np.array([0, 2, 7, 0, 2, 7, 2, 0, 7, 2, 0, 7, 5, 7, 6, 7, 7, 7])

    def pack(self, uv: np.ndarray) -> np.ndarray:
        t = np.concatenate((np.cos(uv), np.sin(uv), uv, _one_zero(uv.shape[0])), axis=1)
        return (t[:, self._IDX] * self._coef).reshape(-1, 3, 6)

    def product_form(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._IDX.copy(), np.full(18, 6), self._coef.copy()

    def margin(self, uv: np.ndarray) -> np.ndarray:
        return self.length / 2 - np.abs(uv[:, 1])


class PlanarPatch(Surface):
    """A flat face: ``r = origin + u e_u + v e_v``, constant outward normal ``normal``.

    The patch is a rectangle ``|u| <= half[0], |v| <= half[1]`` or, when ``disk`` is set, the
    disk ``u^2 + v^2 <= half[0]^2`` (cylinder caps).
    """

    def __init__(
        self,
        name: str,
        origin: np.ndarray,
        e_u: np.ndarray,
        e_v: np.ndarray,
        normal: np.ndarray,
        half: tuple[float, float],
        disk: bool = False,
    ) -> None:
        self.name = name
        self.origin = np.asarray(origin, dtype=float)
        self.e_u = np.asarray(e_u, dtype=float)
        self.e_v = np.asarray(e_v, dtype=float)
        self.normal = np.asarray(normal, dtype=float)
        self.half = (float(half[0]), float(half[1]))
        self.disk = disk
        self.param_scale = np.array([max(self.half), max(self.half)])
        self._basis = np.vstack([self.e_u, self.e_v])
        self._const = np.column_stack(
            [np.zeros(3), self.e_u, self.e_v, self.normal, np.zeros(3), np.zeros(3)]
        )

    def product_form(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        # Axis-aligned faces: every entry of r is u, v or a constant (one product each).
        a = np.full((3, 6), 6)
        c = self._const.copy()
        for i in range(3):
            terms = [(4, self.e_u[i]), (5, self.e_v[i]), (6, self.origin[i])]
            terms = [(k, x) for k, x in terms if x != 0.0]
            if len(terms) > 1 or (terms and terms[0][0] != 6 and terms[0][1] != 1.0):
                return None
            a[i, 0], c[i, 0] = terms[0] if terms else (7, 0.0)
        return a.ravel(), np.full(18, 6), c.ravel()

    def pack(self, uv: np.ndarray) -> np.ndarray:
        out = self._const[None].repeat(uv.shape[0], axis=0)
        out[:, :, 0] = uv @ self._basis + self.origin
        return out

    def margin(self, uv: np.ndarray) -> np.ndarray:
        if self.disk:
            return self.half[0] - np.hypot(uv[:, 0], uv[:, 1])
        return np.minimum(self.half[0] - np.abs(uv[:, 0]), self.half[1] - np.abs(uv[:, 1]))


class EllipsoidSurface(Surface):
    """An ellipsoid with semi-axes (a, b, c) along the object axes; ``xi = (lon, lat)``.

    ``r = (a cl co, b cl so, c sl)``; the outward normal is the normalised gradient
    ``m = (cl co / a, cl so / b, sl / c)``, ``n = m / |m|``, ``J_n = (I - n n^T) J_m / |m|``.
    """

    def __init__(self, semi_axes: np.ndarray) -> None:
        self.name = "ellipsoid"
        self.axes = np.asarray(semi_axes, dtype=float).reshape(3)
        if np.any(self.axes <= 0.0):
            raise DexError(f"ellipsoid semi-axes must be positive, not {self.axes.tolist()}")
        self.param_scale = np.ones(2)

    def pack(self, uv: np.ndarray) -> np.ndarray:
        u = unit_sphere_pack(uv)  # unit-sphere point and its derivatives
        a = self.axes[None, :, None]
        rj = a * u  # r, dr/dlon, dr/dlat
        mj = u / a  # gradient direction and its derivatives
        m = mj[:, :, 0]
        norm = np.linalg.norm(m, axis=1)
        n = m / norm[:, None]
        proj = np.eye(3)[None] - n[:, :, None] * n[:, None, :]
        jn = (proj @ mj[:, :, 1:3]) / norm[:, None, None]
        return np.concatenate([rj, n[:, :, None], jn], axis=2)

    def margin(self, uv: np.ndarray) -> np.ndarray:
        return np.pi / 2 - np.abs(uv[:, 1])


def surface_names(obj: ObjectDef) -> tuple[str, ...]:
    """The surface names :func:`object_surface` accepts for this object's shape."""
    return {
        ShapeKind.SPHERE: ("sphere",),
        ShapeKind.CYLINDER: ("side", "top", "bottom"),
        ShapeKind.BOX: ("+x", "-x", "+y", "-y", "+z", "-z"),
        ShapeKind.ELLIPSOID: ("ellipsoid",),
    }[ShapeKind(obj.shape)]


def _need(obj: ObjectDef, value: object, what: str) -> float:
    if value is None:
        raise DexError(f"object '{obj.name}' ({ShapeKind(obj.shape).value}) needs a {what}")
    return float(value)  # type: ignore[arg-type]


def object_surface(obj: ObjectDef, surface: str) -> Surface:
    """The analytic surface ``surface`` of ``obj`` in the object frame ``C_o`` (report sec. 3.3)."""
    shape = ShapeKind(obj.shape)
    if surface not in surface_names(obj):
        raise DexError(
            f"object '{obj.name}' ({shape.value}) has no surface '{surface}' "
            f"(it has: {', '.join(surface_names(obj))})"
        )
    ex, ey, ez = np.eye(3)
    if shape is ShapeKind.SPHERE:
        return SphereSurface(_need(obj, obj.radius, "radius"))
    if shape is ShapeKind.ELLIPSOID:
        if obj.half_extents is None:
            raise DexError(f"object '{obj.name}' (ellipsoid) needs half_extents")
        return EllipsoidSurface(np.asarray(obj.half_extents))
    if shape is ShapeKind.CYLINDER:
        radius = _need(obj, obj.radius, "radius")
        length = _need(obj, obj.length, "length")
        if surface == "side":
            return CylinderSide(radius, length)
        sign = 1.0 if surface == "top" else -1.0
        return PlanarPatch(surface, sign * length / 2 * ez, ex, ey, sign * ez, (radius, radius), disk=True)
    if obj.half_extents is None:
        raise DexError(f"object '{obj.name}' (box) needs half_extents")
    h = np.asarray(obj.half_extents, dtype=float)
    axis = "xyz".index(surface[1])
    sign = 1.0 if surface[0] == "+" else -1.0
    others = [k for k in range(3) if k != axis]
    basis = np.eye(3)
    return PlanarPatch(
        surface,
        sign * h[axis] * basis[axis],
        basis[others[0]],
        basis[others[1]],
        sign * basis[axis],
        (float(h[others[0]]), float(h[others[1]])),
    )


def fingertip_surface(radius: float) -> HemisphereTip:
    """The fingertip hemisphere of ``radius`` m (centre at ``C_f``'s origin, dome toward +x)."""
    return HemisphereTip(radius)

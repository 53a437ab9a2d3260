r"""Quasi-static equilibrium of the compliantly supported peg at a given tip depth (vectorised).

Everything here works on flat numpy arrays (one entry per sample: a run and a depth), so one
call evaluates all runs and depths of a sweep at once.

Unknowns and the support's wrench
---------------------------------
At tip depth ``l`` (tip at ``z_t = -l``) the peg pose is ``(x_t, theta)``.  The commanded
(undeflected) pose has the tip at ``x = eps0`` and tilt ``theta0``; the compliance centre
``C = T + L_g a`` therefore deflects laterally by

.. math::  u = x_t + L_g \sin\theta - \varepsilon_0 - L_g \sin\theta_0, \qquad
           \varphi = \theta - \theta_0 ,

and the support exerts on the peg, at ``C``, the force ``(-K_x u, -P)`` and the moment
``-K_\theta \varphi``; ``P >= 0`` is the axial push (the insertion force).  Moved to the tip
(``C - T = L_g (\sin\theta, \cos\theta)``, ``M_y = z F_x - x F_z``):

.. math::  M_{s,tip} = -K_\theta\varphi - L_g\cos\theta\,K_x u + L_g\sin\theta\,P .

The last term is the moment of the push about the tip, whose line of action passes
``L_g sin(theta)`` beside it; it is what makes a compliance centre far above the tip jam.

Contacts
--------
A sliding contact ``i`` at point ``p_i`` with unit normal ``n_i`` (on the peg) and unit tangent
``t_i`` (the direction opposing the peg's slip, i.e. "up" along the surface, because the peg
is being inserted) carries the force ``N_i g_i`` with ``g_i = n_i + mu t_i`` and ``N_i >= 0``:
the friction lies on the edge of the cone (Coulomb, sliding).  With ``p'_i = p_i - T`` its
moment about the tip per unit normal force is ``m_i = p'_{iz} g_{ix} - p'_{ix} g_{iz}``.

Equilibrium of the peg (contact wrench + support wrench = 0):

.. math::
   \sum N_i g_{ix} = K_x u, \qquad \sum N_i g_{iz} = P, \qquad
   \sum N_i (m_i + L_g \sin\theta\, g_{iz}) = K_\theta \varphi + L_g\cos\theta\,K_x u .

The output wrench of the hole on the peg is ``F_x = K_x u``, ``F_z = P``, ``M = sum N_i m_i``.

Modes (written for the right side; the left side is the mirror image ``x -> -x``,
``theta -> -theta``, ``eps0 -> -eps0``, ``theta0 -> -theta0``, ``F_x -> -F_x``, ``M -> -M``).
Corners ``Q_R = T + r b``, ``Q_L = T - r b``.

* ``CH`` corner on the chamfer: ``Q_R`` on the line ``z = (x - R) cot(alpha)``, ``0 <= z <= h_c``:
  ``Q_{Rz} = -l - r sin(theta)``, ``x_t = R + Q_{Rz} tan(alpha) - r cos(theta)``;
  ``n = (-cos(alpha), sin(alpha))``, ``t = (sin(alpha), cos(alpha))``.
* ``E`` side on the mouth edge ``(R, 0)``: ``(R, 0) = T + s_e a + r b`` gives
  ``s_e = (l + r sin(theta)) / cos(theta) >= 0``, ``x_t = R - s_e sin(theta) - r cos(theta)``;
  ``n = -b``, ``t = a``.
* ``W`` corner on the bore wall: ``x_t = R - r cos(theta)``, ``Q_{Rz} <= 0``;
  ``n = (-1, 0)``, ``t = (0, 1)``.
* ``FL`` side flat on the wall: ``theta = 0``, ``x_t = R - r``; the mouth edge (at height ``l``
  above the tip) and the corner both touch the wall, both with ``n = (-1, 0)``, ``t = (0, 1)``;
  ``N_1, N_2`` from the 2x2 system of the x and moment balances.  It links ``E`` (``theta > 0``)
  and ``W`` (``theta < 0``) when the one-point tilt passes through zero.
* ``K`` corner pinned on the mouth edge (the short transition between ``CH`` and ``E``/``W``
  when neither is feasible): ``Q_R = (R, 0)`` fixes ``sin(theta) = -l / r`` and
  ``x_t = R - r cos(theta)``; the corner force ``(F_x, P)`` is whatever the equilibrium needs:
  ``F_x = K_x u``, ``P = (K_theta phi + (L_g cos(theta) + r sin(theta)) K_x u) /
  (L_g sin(theta) - r cos(theta))`` (from the moment balance with the force at ``r b``).
* ``TP`` two-point: ``E`` plus ``Q_L`` on the left wall ``x = -R``.  Geometry alone fixes the
  pose: ``(l + r sin(theta)) tan(theta) + 2 r cos(theta) = D`` (small angles: ``l theta = c D``),
  solved by Newton from ``theta = c D / l``.  Contact 2 has ``n = (1, 0)``, ``t = (0, 1)``.
  The normal forces solve the 2x2 system of the x and moment balances (``P`` eliminated):

  .. math::
     \begin{pmatrix} g_{1x} & g_{2x} \\ m_1 + L_g s_\theta g_{1z} & m_2 + L_g s_\theta g_{2z}
     \end{pmatrix} \begin{pmatrix} N_1 \\ N_2 \end{pmatrix} =
     \begin{pmatrix} K_x u \\ K_\theta\varphi + L_g c_\theta K_x u \end{pmatrix}.

  Its determinant is, at small angles, ``Delta = l - 2 mu L_g theta - L_g theta^2``.  The
  ``L_g theta^2`` part is kinematic: with ``l theta = c D`` the compliance centre's height
  ``-l + L_g cos(theta)`` changes by ``-(1 - L_g theta^2 / l) dl``, so for ``L_g theta^2 > l`` a
  deeper peg would need the support to move *up*; Whitney's small-angle diagram keeps only the
  friction part ``l = 2 mu L_g theta``.
  ``Delta <= 0`` means no sliding equilibrium exists however hard the support pushes: as
  ``P -> inf`` the wrench ratio tends to ``(0, -L_g sin(theta) / r)``, outside the jamming
  parallelogram exactly when ``L_g theta / r > lambda = l / (2 r mu)``: **jamming**.
  Wedging: the two contacts can hold an internal force pair along the line joining them when
  that line lies inside both friction cones; at small angles ``l / D < mu``, i.e. two-point
  contact at a tilt above ``c / mu``.

For the one-contact modes the force magnitude is eliminated (``N = K_x u / g_x``) and the
moment balance becomes one scalar equation in ``theta``,

.. math:: K_x u\,(m + L_g \sin\theta\, g_z) - g_x (K_\theta\varphi + L_g\cos\theta\,K_x u) = 0,

solved by a vectorised Newton iteration (exact trigonometry, starting from ``theta0``).

A mode is accepted at a sample when its own conditions hold (``N_i >= 0``, contact point on its
feature, Newton converged, ``Delta > 0`` for ``TP``) and the pose penetrates nothing else
(bottom corners against the hole profile, the hole's mouth and top edges against the peg).
Modes are tried in order: no contact, one contact (``CH``, ``E``, ``W``, ``FL``), ``K``, ``TP``.  No
accepted mode means there is no quasi-static sliding equilibrium: the peg is jammed.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from msgspec import Struct

from dexlang.insertion.geometry import Compliance, PegHoleGeometry, Phase

__all__ = ["Mode", "MODE_PHASE", "State", "evaluate", "penetration", "two_point_tilt"]

_TOL = 1e-9  # m, geometric tolerance of contact/penetration tests
_FTOL = 1e-12  # N, force sign tolerance
_K_MAX_TILT = 0.35  # rad, the pinned-corner transition is a small-tilt state


class Mode:
    """Integer codes of the contact modes (``R``/``L``: right/left side, ``x > 0`` / ``x < 0``)."""

    NONE = -1
    FREE = 0
    CH_R, CH_L = 1, 2
    K_R, K_L = 3, 4
    E_R, E_L = 5, 6
    W_R, W_L = 7, 8
    TP_R, TP_L = 9, 10
    FL_R, FL_L = 11, 12


MODE_PHASE = np.array(
    [
        Phase.FREE,
        Phase.CHAMFER,
        Phase.CHAMFER,
        Phase.CHAMFER,
        Phase.CHAMFER,
        Phase.ONE_POINT,
        Phase.ONE_POINT,
        Phase.ONE_POINT,
        Phase.ONE_POINT,
        Phase.TWO_POINT,
        Phase.TWO_POINT,
        Phase.ONE_POINT,
        Phase.ONE_POINT,
    ],
    dtype=np.int64,
)
"""Phase of each mode code (index = mode)."""


class State(Struct):
    """The equilibrium at ``n`` samples (all arrays have leading length ``n``).

    ``fx, fz, my``: wrench of the hole on the peg [N, N, N m], moment about the tip.
    ``contact_point, contact_normal, contact_tangent``: ``(n, 2, 2)`` [m, -, -], per contact
    (index 1 unused in one-contact modes), x-z components; ``normal_force``,
    ``tangential_force``: ``(n, 2)`` [N] components of each contact force along its normal
    and its tangent; ``sliding``: ``(n, 2)`` whether the contact slides (friction on the cone
    edge).  ``u, phi``: support deflections [m, rad]; ``wedge``: two-point state able to wedge;
    ``bottom``: a corner at or below the hole bottom; ``det``: two-point determinant [m]
    (``nan`` elsewhere).
    """

    mode: np.ndarray
    ok: np.ndarray
    x_t: np.ndarray
    theta: np.ndarray
    u: np.ndarray
    phi: np.ndarray
    fx: np.ndarray
    fz: np.ndarray
    my: np.ndarray
    contact_point: np.ndarray
    contact_normal: np.ndarray
    contact_tangent: np.ndarray
    normal_force: np.ndarray
    tangential_force: np.ndarray
    sliding: np.ndarray
    wedge: np.ndarray
    bottom: np.ndarray
    det: np.ndarray
    tp_limit: np.ndarray

    @property
    def phase(self) -> np.ndarray:
        """Phase code per sample (``JAMMED`` where no mode is accepted)."""
        ph = np.full(self.mode.shape, int(Phase.JAMMED), dtype=np.int64)
        good = self.mode >= 0
        ph[good] = MODE_PHASE[self.mode[good]]
        return ph


class _Cand(Struct):
    """One mode's candidate solution in canonical (right-side) coordinates."""

    own: np.ndarray
    x_t: np.ndarray
    theta: np.ndarray
    fx: np.ndarray
    fz: np.ndarray
    my: np.ndarray
    cp: np.ndarray  # (n,2,2)
    cn: np.ndarray
    ct: np.ndarray
    fn: np.ndarray  # (n,2)
    ftan: np.ndarray
    sliding: np.ndarray
    wedge: np.ndarray
    det: np.ndarray
    tp_limit: np.ndarray


class _Ctx:
    """Scalars of one problem plus the per-sample canonical errors."""

    def __init__(
        self,
        geom: PegHoleGeometry,
        comp: Compliance,
        e0: np.ndarray,
        th0: np.ndarray,
        l: np.ndarray,
    ) -> None:
        self.r = geom.peg_radius
        self.R = geom.hole_radius
        self.D = geom.hole_diameter
        self.H = geom.hole_depth
        self.w = geom.chamfer_width
        self.hc = geom.chamfer_height
        self.alpha = geom.chamfer_angle
        self.mu = geom.mu
        self.kx = comp.k_lateral
        self.kt = comp.k_angular
        self.lg = comp.center_height
        self.e0 = e0
        self.th0 = th0
        self.l = l
        self.n = l.shape[0]

    def u_of(self, x_t: np.ndarray, th: np.ndarray) -> np.ndarray:
        return x_t + self.lg * np.sin(th) - self.e0 - self.lg * np.sin(self.th0)


def _newton(
    fun: Callable[[np.ndarray], np.ndarray], th: np.ndarray, iters: int = 30
) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised Newton on a scalar residual ``fun(theta)``; central-difference slope.

    Returns the root estimate and a mask of converged entries (step below 1e-12 rad).
    """
    h = 1e-7
    conv = np.zeros(th.shape, dtype=bool)
    for _ in range(iters):
        f = fun(th)
        d = (fun(th + h) - fun(th - h)) / (2 * h)
        ok = np.abs(d) > 1e-300
        step = np.where(ok, f / np.where(ok, d, 1.0), 0.0)
        step = np.clip(step, -0.1, 0.1)
        th = th - step
        conv = np.abs(step) < 1e-12
        if conv.all():
            break
    f = fun(th)
    return th, conv & np.isfinite(th) & np.isfinite(f)


def _zeros2(n: int) -> np.ndarray:
    return np.zeros((n, 2, 2))


_Geo = Callable[[np.ndarray], tuple[np.ndarray, ...]]


def _one_point(c: _Ctx, geo: _Geo, th_init: np.ndarray) -> _Cand:
    """Solve a one-contact sliding mode.  ``geo(th) -> (x_t, px', pz', nx, nz, tx, tz)``
    (contact point relative to the tip, unit normal, unit tangent); returns the candidate."""
    mu, kx, kt, lg = c.mu, c.kx, c.kt, c.lg

    def residual(th: np.ndarray) -> np.ndarray:
        x_t, px, pz, nx, nz, tx, tz = geo(th)
        gx, gz = nx + mu * tx, nz + mu * tz
        m = pz * gx - px * gz
        u = c.u_of(x_t, th)
        return kx * u * (m + lg * np.sin(th) * gz) - gx * (kt * (th - c.th0) + lg * np.cos(th) * kx * u)

    th, conv = _newton(residual, th_init.copy())
    x_t, px, pz, nx, nz, tx, tz = geo(th)
    gx, gz = nx + mu * tx, nz + mu * tz
    u = c.u_of(x_t, th)
    fx = kx * u
    with np.errstate(divide="ignore", invalid="ignore"):
        N = np.where(np.abs(gx) > 1e-12, fx / gx, np.nan)
    m = pz * gx - px * gz
    own = conv & np.isfinite(N) & (N >= -_FTOL) & (gx < 0)
    n = c.n
    cp = _zeros2(n)
    cp[:, 0, 0] = x_t + px
    cp[:, 0, 1] = -c.l + pz
    cn = _zeros2(n)
    cn[:, 0, 0], cn[:, 0, 1] = nx, nz
    ct = _zeros2(n)
    ct[:, 0, 0], ct[:, 0, 1] = tx, tz
    fn = np.zeros((n, 2))
    fn[:, 0] = N
    ftan = np.zeros((n, 2))
    ftan[:, 0] = mu * N
    sliding = np.zeros((n, 2), dtype=bool)
    sliding[:, 0] = True
    nan = np.full(n, np.nan)
    return _Cand(
        own,
        x_t,
        th,
        fx,
        N * gz,
        N * m,
        cp,
        cn,
        ct,
        fn,
        ftan,
        sliding,
        np.zeros(n, dtype=bool),
        nan,
        nan,
    )


def _chamfer(c: _Ctx) -> _Cand:
    ca, sa, ta = math.cos(c.alpha), math.sin(c.alpha), math.tan(c.alpha)
    r, R, l = c.r, c.R, c.l

    def geo(th: np.ndarray) -> tuple[np.ndarray, ...]:
        s, co = np.sin(th), np.cos(th)
        qz = -l - r * s
        x_t = R + qz * ta - r * co
        one = np.ones_like(th)
        return x_t, r * co, -r * s, -ca * one, sa * one, sa * one, ca * one

    cand = _one_point(c, geo, c.th0)
    qz = -l - r * np.sin(cand.theta)
    cand.own &= (qz >= -_TOL) & (qz <= c.hc + _TOL)
    return cand


def _edge(c: _Ctx) -> _Cand:
    r, R, l = c.r, c.R, c.l

    def geo(th: np.ndarray) -> tuple[np.ndarray, ...]:
        s, co = np.sin(th), np.cos(th)
        se = (l + r * s) / co
        x_t = R - se * s - r * co
        return x_t, se * s + r * co, se * co - r * s, -co, s, s, co

    cand = _one_point(c, geo, c.th0)
    s, co = np.sin(cand.theta), np.cos(cand.theta)
    se = (l + r * s) / co
    cand.own &= (se >= -_TOL) & (np.abs(cand.theta) < 1.2)
    return cand


def _wall(c: _Ctx) -> _Cand:
    r, R, l = c.r, c.R, c.l

    def geo(th: np.ndarray) -> tuple[np.ndarray, ...]:
        s, co = np.sin(th), np.cos(th)
        x_t = R - r * co
        one = np.ones_like(th)
        return x_t, r * co, -r * s, -one, 0.0 * one, 0.0 * one, one

    cand = _one_point(c, geo, c.th0)
    qz = -l - r * np.sin(cand.theta)
    cand.own &= qz <= _TOL
    return cand


def _pinned(c: _Ctx) -> _Cand:
    r, R, l, kx, kt, lg = c.r, c.R, c.l, c.kx, c.kt, c.lg
    n = c.n
    inside = np.abs(l) <= r
    sth = np.clip(-l / r, -1.0, 1.0)
    th = np.arcsin(sth)
    co = np.cos(th)
    x_t = R - r * co
    u = c.u_of(x_t, th)
    fx = kx * u
    den = lg * sth - r * co
    with np.errstate(divide="ignore", invalid="ignore"):
        P = (kt * (th - c.th0) + (lg * co + r * sth) * kx * u) / den
    # force at the corner r b: M = (-r sin th) fx - (r cos th) P
    my = -r * sth * fx - r * co * P
    # a corner on the mouth edge can be pushed along any normal of the edge (between the wall's
    # and the chamfer's) widened by friction: the reaction's angle from the vertical must be at
    # least 90 deg - alpha - atan(mu) (the chamfer side of that cone; the wall side is fx <= 0)
    with np.errstate(invalid="ignore"):
        in_cone = np.arctan2(np.abs(fx), P) >= 0.5 * np.pi - c.alpha - math.atan(c.mu) - 1e-9
    own = (
        inside
        & (np.abs(th) <= _K_MAX_TILT)
        & np.isfinite(P)
        & (fx <= _FTOL)
        & (P >= -_FTOL)
        & (np.abs(den) > 1e-15)
        & in_cone
    )
    # report the force along the edge's bisector normal (between chamfer and wall normals)
    ca, sa = math.cos(c.alpha), math.sin(c.alpha)
    nb = np.array([-1.0 - ca, sa])
    nb /= np.linalg.norm(nb)
    tb = np.array([nb[1], -nb[0]])
    if tb[1] < 0:
        tb = -tb
    cp = _zeros2(n)
    cp[:, 0, 0], cp[:, 0, 1] = R, 0.0
    cn = _zeros2(n)
    cn[:, 0] = nb
    ct = _zeros2(n)
    ct[:, 0] = tb
    fn = np.zeros((n, 2))
    fn[:, 0] = fx * nb[0] + P * nb[1]
    ftan = np.zeros((n, 2))
    ftan[:, 0] = fx * tb[0] + P * tb[1]
    nan = np.full(n, np.nan)
    return _Cand(
        own,
        x_t,
        th,
        fx,
        P,
        my,
        cp,
        cn,
        ct,
        fn,
        ftan,
        np.zeros((n, 2), dtype=bool),
        np.zeros(n, dtype=bool),
        nan,
        nan,
    )


def two_point_tilt(geom: PegHoleGeometry, l: np.ndarray) -> np.ndarray:
    """Tilt magnitude [rad] at which a peg with its tip at depth ``l`` [m] spans the bore
    (side on one mouth edge, opposite corner on the opposite wall):
    ``(l + r sin(theta)) tan(theta) + 2 r cos(theta) = D``; ``~ c D / l`` at small angles.
    ``nan`` where it has no solution in ``(0, 0.5]`` rad (``l`` too small)."""
    r, D = geom.peg_radius, geom.hole_diameter
    l = np.asarray(l, dtype=float)

    def f(th: np.ndarray) -> np.ndarray:
        return (l + r * np.sin(th)) * np.tan(th) + 2 * r * np.cos(th) - D

    th0 = np.clip((D - 2 * r) / np.maximum(l, 1e-9), 1e-9, 0.5)
    th, conv = _newton(f, th0)
    return np.where(conv & (th > 0) & (th <= 0.5 + 1e-12), th, np.nan)


def _two_point(c: _Ctx) -> _Cand:
    r, R, D, l, mu, kx, kt, lg = c.r, c.R, c.D, c.l, c.mu, c.kx, c.kt, c.lg
    n = c.n
    lpos = np.maximum(l, 1e-9)

    def f(th: np.ndarray) -> np.ndarray:
        return (l + r * np.sin(th)) * np.tan(th) + 2 * r * np.cos(th) - D

    th0 = np.clip((D - 2 * r) / lpos, 1e-9, 0.5)
    th, conv = _newton(f, th0)
    s, co = np.sin(th), np.cos(th)
    se = (l + r * s) / co
    x_t = R - se * s - r * co
    u = c.u_of(x_t, th)
    phi = th - c.th0
    # contact 1: side on the mouth edge (R, 0)
    g1x, g1z = -co + mu * s, s + mu * co
    p1x, p1z = se * s + r * co, se * co - r * s
    m1 = p1z * g1x - p1x * g1z
    # contact 2: left corner Q_L = T - r b on the wall x = -R
    g2x, g2z = 1.0, mu
    p2x, p2z = -r * co, r * s
    m2 = p2z * g2x - p2x * g2z
    a11, a12 = g1x, g2x
    a21, a22 = m1 + lg * s * g1z, m2 + lg * s * g2z
    det = a11 * a22 - a12 * a21
    b1 = kx * u
    b2 = kt * phi + lg * co * kx * u
    with np.errstate(divide="ignore", invalid="ignore"):
        N1 = (b1 * a22 - a12 * b2) / det
        N2 = (a11 * b2 - a21 * b1) / det
    qlz = -l + r * s
    own = (
        conv
        & (th > 0)
        & (se >= -_TOL)
        & (qlz <= _TOL)
        & (det > 0)
        & np.isfinite(N1)
        & (N1 >= -_FTOL)
        & (N2 >= -_FTOL)
    )
    fx = N1 * g1x + N2 * g2x
    fz = N1 * g1z + N2 * g2z
    my = N1 * m1 + N2 * m2
    cp = _zeros2(n)
    cp[:, 0, 0], cp[:, 0, 1] = R, 0.0
    cp[:, 1, 0], cp[:, 1, 1] = -R, qlz
    cn = _zeros2(n)
    cn[:, 0, 0], cn[:, 0, 1] = -co, s
    cn[:, 1, 0] = 1.0
    ct = _zeros2(n)
    ct[:, 0, 0], ct[:, 0, 1] = s, co
    ct[:, 1, 1] = 1.0
    fn = np.stack([N1, N2], axis=1)
    ftan = mu * fn
    sliding = np.ones((n, 2), dtype=bool)
    # wedging: the line joining the contacts inside both friction cones
    dx, dz = R - (-R), 0.0 - qlz
    dn = np.hypot(dx, dz)
    ang2 = np.arctan2(np.abs(dz), dx)  # angle between d and n2 = (1, 0)
    dot1 = (-dx * cn[:, 0, 0] - dz * cn[:, 0, 1]) / dn
    cr1 = (-dx * cn[:, 0, 1] + dz * cn[:, 0, 0]) / dn
    ang1 = np.arctan2(np.abs(cr1), dot1)
    phif = math.atan(mu)
    wedge = (ang1 <= phif) & (ang2 <= phif)
    return _Cand(
        own,
        x_t,
        th,
        fx,
        fz,
        my,
        cp,
        cn,
        ct,
        fn,
        ftan,
        sliding,
        wedge,
        det,
        -lg * s / r,
    )


def _flush(c: _Ctx) -> _Cand:
    """Side flat on the wall: ``theta = 0``, mouth edge and corner both touch ``x = R``."""
    r, R, l, mu, kx, kt, lg = c.r, c.R, c.l, c.mu, c.kx, c.kt, c.lg
    n = c.n
    th = np.zeros(n)
    x_t = np.full(n, R - r)
    u = c.u_of(x_t, th)
    phi = th - c.th0
    m1 = -(l + r * mu)  # edge (R, 0), at p' = (r, l), g = (-1, mu)
    m2 = -r * mu  # corner (R, -l), at p' = (r, 0), g = (-1, mu)
    det = m1 - m2  # [-1 -1; m1 m2]
    b1 = kx * u
    b2 = kt * phi + lg * kx * u
    with np.errstate(divide="ignore", invalid="ignore"):
        N1 = (b2 + m2 * b1) / det
        N2 = (-b2 - m1 * b1) / det
    own = (l > _TOL) & np.isfinite(N1) & (N1 >= -_FTOL) & (N2 >= -_FTOL)
    N1 = np.where(own, N1, 0.0)
    N2 = np.where(own, N2, 0.0)
    fx = -(N1 + N2)
    fz = mu * (N1 + N2)
    my = N1 * m1 + N2 * m2
    cp = _zeros2(n)
    cp[:, 0, 0], cp[:, 0, 1] = R, 0.0
    cp[:, 1, 0], cp[:, 1, 1] = R, -l
    cn = _zeros2(n)
    cn[:, :, 0] = -1.0
    ct = _zeros2(n)
    ct[:, :, 1] = 1.0
    fn = np.stack([N1, N2], axis=1)
    nan = np.full(n, np.nan)
    return _Cand(
        own,
        x_t,
        th,
        fx,
        fz,
        my,
        cp,
        cn,
        ct,
        fn,
        mu * fn,
        np.ones((n, 2), dtype=bool),
        np.zeros(n, dtype=bool),
        nan,
        nan,
    )


def _mirror(cand: _Cand) -> _Cand:
    """Map a canonical (right-side) candidate to the left side: ``x -> -x``."""

    def mx(a: np.ndarray) -> np.ndarray:
        b = a.copy()
        b[..., 0] = -b[..., 0]
        return b

    return _Cand(
        cand.own,
        -cand.x_t,
        -cand.theta,
        -cand.fx,
        cand.fz,
        -cand.my,
        mx(cand.cp),
        mx(cand.cn),
        mx(cand.ct),
        cand.fn,
        cand.ftan,
        cand.sliding,
        cand.wedge,
        cand.det,
        -cand.tp_limit,
    )


def penetration(
    geom: PegHoleGeometry,
    x_t: np.ndarray,
    l: np.ndarray,
    theta: np.ndarray,
    tol: float = _TOL,
) -> np.ndarray:
    """Whether the peg at pose ``(x_t, z_t = -l, theta)`` overlaps the hole's solid.

    Checks both bottom corners against the profile (bore wall, chamfer, top face) and the four
    convex corners of the profile (mouth edges ``(+-R, 0)``, top edges ``(+-(R+w), h_c)``)
    against the peg's body; for a convex peg against this polygonal profile these vertex tests
    detect every overlap.  A corner below the bottom is not counted here (see ``bottom``).
    """
    r, R, w, hc = geom.peg_radius, geom.hole_radius, geom.chamfer_width, geom.chamfer_height
    ta = math.tan(geom.chamfer_angle)
    s, co = np.sin(theta), np.cos(theta)
    zt = -l
    bad = np.zeros(x_t.shape, dtype=bool)
    for sign in (1.0, -1.0):
        qx = x_t + sign * r * co
        qz = zt - sign * r * s
        half = np.where(qz <= 0, R, np.where(qz < hc, R + qz * ta, np.inf))
        bad |= np.abs(qx) > half + tol
    for ex, ez in ((R, 0.0), (-R, 0.0), (R + w, hc), (-(R + w), hc)):
        dx, dz = ex - x_t, ez - zt
        xi = dx * co - dz * s
        zeta = dx * s + dz * co
        bad |= (zeta > tol) & (np.abs(xi) < r - tol)
    return bad


#: The contact modes in the order they are tried (each: right side, left side, solver).
_MODES = (
    (Mode.CH_R, Mode.CH_L, _chamfer),
    (Mode.E_R, Mode.E_L, _edge),
    (Mode.W_R, Mode.W_L, _wall),
    (Mode.FL_R, Mode.FL_L, _flush),
    (Mode.K_R, Mode.K_L, _pinned),
    (Mode.TP_R, Mode.TP_L, _two_point),
)
#: What a taken candidate gives the state: (state field, candidate field).
_TAKEN = (
    ("x_t", "x_t"), ("theta", "theta"), ("fx", "fx"), ("fz", "fz"), ("my", "my"),
    ("contact_point", "cp"), ("contact_normal", "cn"), ("contact_tangent", "ct"),
    ("normal_force", "fn"), ("tangential_force", "ftan"), ("sliding", "sliding"), ("wedge", "wedge"),
    ("det", "det"), ("tp_limit", "tp_limit"),
)  # fmt: skip

#: Samples evaluated at once: every mode's candidate holds some thirty arrays per sample, so
#: dense grids (a sweep of many runs over a finely stepped insertion) go in batches of this
#: many, which bounds the memory and keeps the arrays in cache.
EVALUATE_BATCH = 4096


def evaluate(
    geom: PegHoleGeometry,
    comp: Compliance,
    e0: np.ndarray,
    th0: np.ndarray,
    l: np.ndarray,
) -> State:
    """Equilibrium at tip depths ``l`` [m] for initial errors ``e0`` [m], ``th0`` [rad]
    (flat arrays of equal length), without history: the first accepted mode in the order
    FREE, CH, E, W, K, TP (both sides).  Evaluated :data:`EVALUATE_BATCH` samples at a time."""
    e0 = np.asarray(e0, dtype=float).ravel()
    th0 = np.asarray(th0, dtype=float).ravel()
    l = np.asarray(l, dtype=float).ravel()
    if l.shape[0] <= EVALUATE_BATCH:
        return _evaluate(geom, comp, e0, th0, l)
    parts = [
        _evaluate(
            geom, comp, e0[k : k + EVALUATE_BATCH], th0[k : k + EVALUATE_BATCH], l[k : k + EVALUATE_BATCH]
        )
        for k in range(0, l.shape[0], EVALUATE_BATCH)
    ]
    return State(
        **{name: np.concatenate([getattr(p, name) for p in parts]) for name in State.__struct_fields__}
    )


def _evaluate(
    geom: PegHoleGeometry, comp: Compliance, e0: np.ndarray, th0: np.ndarray, l: np.ndarray
) -> State:
    """:func:`evaluate` of one batch: each mode's candidate is solved only at the samples that
    no earlier mode (in the order of :data:`_MODES`, right side before left) has taken."""
    n = l.shape[0]
    mode = np.full(n, Mode.NONE, dtype=np.int64)
    zero = np.zeros(n)
    st = State(
        mode=mode,
        ok=np.zeros(n, dtype=bool),
        x_t=e0.copy(),
        theta=th0.copy(),
        u=zero.copy(),
        phi=zero.copy(),
        fx=zero.copy(),
        fz=zero.copy(),
        my=zero.copy(),
        contact_point=np.full((n, 2, 2), np.nan),
        contact_normal=np.full((n, 2, 2), np.nan),
        contact_tangent=np.full((n, 2, 2), np.nan),
        normal_force=np.zeros((n, 2)),
        tangential_force=np.zeros((n, 2)),
        sliding=np.zeros((n, 2), dtype=bool),
        wedge=np.zeros(n, dtype=bool),
        bottom=np.zeros(n, dtype=bool),
        det=np.full(n, np.nan),
        tp_limit=np.full(n, np.nan),
    )
    free = ~penetration(geom, e0, l, th0)
    mode[free] = Mode.FREE
    for code_r, code_l, solve in _MODES:
        for code, side in ((code_r, 1.0), (code_l, -1.0)):
            idx = np.flatnonzero(mode == Mode.NONE)
            if not idx.size:
                break
            cand = solve(_Ctx(geom, comp, side * e0[idx], side * th0[idx], l[idx]))
            cand = cand if side > 0 else _mirror(cand)
            take = cand.own & ~penetration(geom, cand.x_t, l[idx], cand.theta)
            rows = idx[take]
            mode[rows] = code
            for name, value in _TAKEN:
                getattr(st, name)[rows] = getattr(cand, value)[take]
    # unused second contact slots of one-contact modes
    one = (mode >= Mode.CH_R) & (mode <= Mode.W_L)
    st.contact_point[one, 1] = np.nan
    st.contact_normal[one, 1] = np.nan
    st.contact_tangent[one, 1] = np.nan
    st.ok = mode >= 0
    lg = comp.center_height
    st.u = st.x_t + lg * np.sin(st.theta) - e0 - lg * np.sin(th0)
    st.phi = st.theta - th0
    # height of the lowest bottom corner: z_t - r |sin(theta)|
    lowest = -l - geom.peg_radius * np.abs(np.sin(st.theta))
    st.bottom = lowest <= -geom.hole_depth
    return st

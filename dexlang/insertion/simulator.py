r"""The quasi-static insertion along a commanded stroke, with jamming/wedging events.

What ``depths`` means
---------------------
``depths`` (``s``) is the **commanded** displacement of the support along ``-z`` [m], measured
from the reference pose in which the undeflected (commanded) peg tip lies at the *nominal*
mouth height.  The actual mouth lies ``a = error.axial`` above nominal, so the commanded tip
depth below the actual mouth is ``s + a``; negative ``s`` are above the hole (approach).  With
exact geometry the compliance centre, not the tip, follows the command:

.. math:: s = l - a + L_g(\cos\theta_0 - \cos\theta) + F_z / K_z ,

where ``l`` is the actual tip depth below the mouth (``depth`` in the result), ``theta`` the
actual tilt and ``F_z / K_z`` the axial lag of a finite axial stiffness (zero by default).

Algorithm
---------
1. The equilibrium at a tip depth has no memory (see :mod:`dexlang.insertion.statics`), so the
   path is evaluated on a fine internal grid of tip depths for all runs at once.
2. Along each run the first grid point that is jammed (no sliding equilibrium), wedged
   (two-point contact able to wedge) or bottomed ends the insertion; the event depth is
   located by vectorised bisection to 1e-9 m.
3. ``s(l)`` is computed on the grid, made monotone (a drop of ``s`` would be a snap-through: the
   quasi-static peg jumps ahead) and inverted by interpolation; the state at each requested
   ``s`` is then evaluated exactly at its tip depth (so every sample is an exact equilibrium).
4. Samples commanded beyond the event hold the event state with ``valid = False``: the move
   ends there (with the default commanded axial motion the insertion force would grow without
   bound against a jam).
"""

from __future__ import annotations

import math

import numpy as np
from msgspec import Struct, field

from dexlang.errors import PhysicsError
from dexlang.insertion.geometry import (
    Compliance,
    InitialError,
    PegHoleGeometry,
    Phase,
    jamming_parallelogram,
)
from dexlang.insertion.statics import State, evaluate, two_point_tilt

__all__ = [
    "InsertionEvent",
    "InsertionSamples",
    "InsertionResult",
    "simulate_insertion",
    "simulate_batch",
    "wrench_about",
    "BatchResult",
]

_GRID_STEP = 1e-4  # m, internal tip-depth grid spacing
_GRID_MAX = 4000


class InsertionEvent(Struct, frozen=True):
    """A jam or a wedge that ends the insertion.

    Attributes
    ----------
    kind:
        ``"jam"`` or ``"wedge"``.
    depth:
        Tip depth below the mouth [m] where it happens.
    command:
        Commanded support displacement ``s`` [m] at that depth.
    phase:
        The phase the peg was in when it stopped (``TWO_POINT`` for two-point jams and wedges).
    fx, fz, my:
        Wrench of the hole on the peg at the event [N, N, N m], moment about the tip (the last
        quasi-static equilibrium).
    diagram_point:
        ``(F_x/F_z, M/(r F_z))`` of that wrench in Whitney's jamming diagram.
    limit_point:
        Where the point goes when the support pushes harder with the peg stopped in two-point
        contact, ``(0, -L_g sin(theta)/r)``: outside the sliding region for a two-point jam
        (outside ``diagram_bounds`` at small angles, see :mod:`dexlang.insertion.statics`);
        ``(nan, nan)`` for a jam that is not a two-point one.
    diagram_bounds:
        ``(4, 2)`` vertices of the jamming parallelogram at this depth
        (:func:`~dexlang.insertion.geometry.jamming_parallelogram`).
    tilt:
        Peg tilt at the event [rad].
    message:
        One-line explanation for the user.
    """

    kind: str
    depth: float
    command: float
    phase: Phase
    fx: float
    fz: float
    my: float
    diagram_point: tuple[float, float]
    limit_point: tuple[float, float]
    diagram_bounds: np.ndarray
    tilt: float
    message: str


class InsertionSamples(Struct):
    """The samples of an insertion, shared by :class:`InsertionResult` (one run: arrays of length
    ``N`` = ``len(depths)``, the shapes below) and :class:`BatchResult` (``runs`` ahead of them).

    Attributes
    ----------
    command:
        Commanded support displacement ``s`` [m] (the input ``depths``).
    depth:
        Tip depth below the mouth ``l`` [m] (negative above the mouth).
    fx, fz, my:
        Wrench of the hole on the peg in the hole frame [N, N, N m]; ``my`` about the peg tip.
    phase:
        :class:`Phase` codes (int array).
    tilt:
        Peg tilt ``theta`` [rad] about ``+y``.
    tip_x:
        Lateral tip position [m].
    lateral_deflection:
        ``u``: lateral deflection of the compliance centre from its commanded position [m].
    angular_deflection:
        ``phi = theta - theta0`` [rad].
    contact_point, contact_normal, contact_tangent:
        ``(N, 2, 2)``: up to two contacts, x-z components (``nan`` where absent); the normal
        is the unit normal on the peg, the tangent the unit direction of friction on the peg.
    normal_force, tangential_force:
        ``(N, 2)`` [N] components of each contact force on the peg along its normal/tangent.
    sliding:
        ``(N, 2)`` contact slides (friction on the cone edge, ``tangential = mu normal``).
    valid:
        Sample reached before the insertion ended (event or bottom); later samples hold the
        final state.
    """

    command: np.ndarray
    depth: np.ndarray
    fx: np.ndarray
    fz: np.ndarray
    my: np.ndarray
    phase: np.ndarray
    tilt: np.ndarray
    tip_x: np.ndarray
    lateral_deflection: np.ndarray
    angular_deflection: np.ndarray
    contact_point: np.ndarray
    contact_normal: np.ndarray
    contact_tangent: np.ndarray
    normal_force: np.ndarray
    tangential_force: np.ndarray
    sliding: np.ndarray
    valid: np.ndarray


class InsertionResult(InsertionSamples):
    """Per-sample outputs of one insertion (the :class:`InsertionSamples` of one run).

    Attributes
    ----------
    event:
        The jam/wedge that ended the insertion, or ``None``.
    geometry, compliance, error:
        The inputs.
    time:
        ``(N,)`` [s] time of each sample, ``(s - s[0]) / insertion_speed``, when a speed was
        given (else ``None``); the forces do not depend on it (quasi-static).
    """

    event: InsertionEvent | None
    geometry: PegHoleGeometry
    compliance: Compliance
    error: InitialError
    time: np.ndarray | None = None

    @property
    def jammed(self) -> bool:
        """Whether a jam or a wedge ended the insertion."""
        return self.event is not None

    @property
    def inserted(self) -> bool:
        """Whether the peg reached the bottom of the hole."""
        return bool(np.any(self.phase == Phase.INSERTED))

    @property
    def insertion_force(self) -> np.ndarray:
        """The axial push ``F_z`` [N] the support needs (= ``fz``)."""
        return self.fz

    def wrench(self, h: float = 0.0) -> np.ndarray:
        """``(N, 6)`` wrenches ``[fx, fy, fz, mx, my, mz]`` with the moment about the point
        ``h`` [m] above the tip on the peg axis (see :func:`wrench_about`)."""
        return wrench_about(self, h)


def wrench_about(result: InsertionResult, h: float) -> np.ndarray:
    r"""The hole's wrench on the peg as ``(N, 6)`` ``[fx, fy, fz, mx, my, mz]`` [N, N m], with the
    moment taken about the point ``P = T + h a`` on the peg axis ``h`` [m] above the tip.

    .. math:: M_P = M_T + ((T - P) \times F)_y = M_T - h (\cos\theta\, F_x - \sin\theta\, F_z).

    For the report's sec. 7 peg (120 mm long, object frame at its centre) use ``h = 0.06``.
    """
    return _wrench6(result.fx, result.fz, result.my, result.tilt, h)


def _wrench6(fx: np.ndarray, fz: np.ndarray, my: np.ndarray, tilt: np.ndarray, h: float) -> np.ndarray:
    """``(..., 6)`` wrenches with the moment moved from the tip to ``h`` [m] up the axis."""
    fx = np.asarray(fx, dtype=float)
    out = np.zeros(fx.shape + (6,))
    out[..., 0] = fx
    out[..., 2] = fz
    out[..., 4] = my - h * (np.cos(tilt) * fx - np.sin(tilt) * fz)
    return out


class BatchResult(InsertionSamples):
    """Outputs of :func:`simulate_batch`: the :class:`InsertionSamples` as ``(runs, N)`` arrays
    (contacts ``(runs, N, 2, 2)``), plus per-run event data."""

    event_kind: np.ndarray  # (runs,) object: None / "jam" / "wedge"
    event_depth: np.ndarray
    event_command: np.ndarray
    event_state: dict[str, np.ndarray] = field(default_factory=dict)


def _check_capture(geom: PegHoleGeometry, e0: np.ndarray, th0: np.ndarray) -> None:
    """Raise when a commanded peg would land on the block's top face instead of the chamfer."""
    r, R, w = geom.peg_radius, geom.hole_radius, geom.chamfer_width
    reach = np.abs(e0) + r * np.cos(th0)
    bad = reach > R + w
    if bad.any():
        i = int(np.argmax(bad))
        raise PhysicsError(
            "the peg misses the chamfer and lands on the block's top face",
            lateral=float(e0[i]),
            tilt=float(th0[i]),
            corner_x=float(reach[i]),
            chamfer_outer_x=R + w,
        )


def _s_of(
    comp: Compliance,
    th0: np.ndarray | float,
    a: np.ndarray | float,
    st: State,
    l: np.ndarray,
) -> np.ndarray:
    """Commanded stroke ``s = l - a + L_g (cos(theta0) - cos(theta)) + F_z / K_z`` [m]."""
    lag = 0.0 if math.isinf(comp.k_axial) else st.fz / comp.k_axial
    return l - a + comp.center_height * (np.cos(th0) - np.cos(st.theta)) + lag


def simulate_batch(
    geom: PegHoleGeometry,
    comp: Compliance,
    lateral: np.ndarray,
    tilt: np.ndarray,
    axial: np.ndarray,
    depths: np.ndarray,
) -> BatchResult:
    """Simulate ``runs`` insertions at once (numpy across runs and depths).

    ``lateral``, ``tilt``, ``axial``: ``(runs,)`` initial errors [m, rad, m]; ``depths``:
    ``(N,)`` commanded support displacements [m], increasing.  See :func:`simulate_insertion`.
    """
    e0 = np.atleast_1d(np.asarray(lateral, dtype=float))
    th0 = np.atleast_1d(np.asarray(tilt, dtype=float))
    a = np.atleast_1d(np.asarray(axial, dtype=float))
    e0, th0, a = np.broadcast_arrays(e0, th0, a)
    e0, th0, a = e0.copy(), th0.copy(), a.copy()
    s_req = np.asarray(depths, dtype=float).ravel()
    if s_req.size == 0:
        raise PhysicsError("no depths to simulate")
    if np.any(np.diff(s_req) < 0):
        raise PhysicsError("depths must be non-decreasing (a commanded insertion stroke)")
    _check_capture(geom, e0, th0)
    runs = e0.shape[0]
    lg = comp.center_height

    # ---- 1-2. the path on an internal grid of tip depths; events located by bisection -------
    pad = 0.05 * lg + 1e-3
    lo = float(s_req[0]) - pad
    hi = float(s_req[-1]) + pad
    A = a[:, None]
    for _attempt in range(8):
        n_grid = int(min(_GRID_MAX, max(200, math.ceil((hi - lo) / _GRID_STEP) + 1)))
        base = np.linspace(lo, hi, n_grid)
        L = A + base[None, :]
        E = np.broadcast_to(e0[:, None], L.shape).ravel()
        T = np.broadcast_to(th0[:, None], L.shape).ravel()
        st = evaluate(geom, comp, E, T, L.ravel())
        stop = (~st.ok | (st.wedge & st.ok) | st.bottom).reshape(L.shape)
        has_stop = stop.any(axis=1)
        first = np.where(has_stop, np.argmax(stop, axis=1), n_grid)
        if np.any(has_stop & (first == 0)):
            k = int(np.argmax(has_stop & (first == 0)))
            raise PhysicsError(
                "the insertion is already blocked at the first commanded depth; start the "
                "stroke above the hole",
                run=k,
                depth=float(s_req[0]),
            )
        kind = np.full(runs, "", dtype=object)
        l_end = np.full(runs, np.inf)
        l_bad_all = np.full(runs, np.nan)
        ev_idx = np.nonzero(has_stop)[0]
        if ev_idx.size:
            fi = first[ev_idx]
            l_bad = L[ev_idx, fi]
            l_good = L[ev_idx, fi - 1]
            ee, tt = e0[ev_idx], th0[ev_idx]
            for _ in range(40):
                mid = 0.5 * (l_good + l_bad)
                sm = evaluate(geom, comp, ee, tt, mid)
                bad = ~sm.ok | (sm.wedge & sm.ok) | sm.bottom
                l_bad = np.where(bad, mid, l_bad)
                l_good = np.where(bad, l_good, mid)
            sb = evaluate(geom, comp, ee, tt, l_bad)
            sg = evaluate(geom, comp, ee, tt, l_good)
            for j, run in enumerate(ev_idx):
                if sb.ok[j] and sb.wedge[j]:
                    kind[run] = "wedge"
                elif sg.bottom[j] or (sb.bottom[j] and sb.ok[j]):
                    kind[run] = "bottom"
                else:
                    kind[run] = "jam"
            # a wedge state is the first two-point state; the others end at the last equilibrium
            l_end[ev_idx] = np.where(kind[ev_idx] == "wedge", l_bad, l_good)
            l_bad_all[ev_idx] = l_bad
        # commanded s(l) on the grid, made monotone
        s_grid = _s_of(comp, T, np.broadcast_to(A, L.shape).ravel(), st, L.ravel()).reshape(L.shape)
        before = l_end[:, None] >= L
        s_grid = np.maximum.accumulate(np.where(before, s_grid, -np.inf), axis=1)
        covered = has_stop | (s_grid[:, -1] >= s_req[-1])
        if covered.all():
            break
        # a soft axial support lags: extend the grid until the command is covered
        hi += 2.0 * float(np.max(s_req[-1] - s_grid[~covered, -1])) + pad
    else:
        raise PhysicsError(
            "the tip lags the commanded stroke too far (axial support too soft)",
            k_axial=comp.k_axial,
        )

    # ---- 3. invert s(l) --------------------------------------------------------------------
    ev_s = np.full(runs, np.inf)
    if ev_idx.size:
        se = evaluate(geom, comp, e0[ev_idx], th0[ev_idx], l_end[ev_idx])
        last = np.max(np.where(before[ev_idx], s_grid[ev_idx], -np.inf), axis=1)
        ev_s[ev_idx] = np.maximum(_s_of(comp, th0[ev_idx], a[ev_idx], se, l_end[ev_idx]), last)
    l_req = np.empty((runs, s_req.size))
    for k in range(runs):
        m = before[k]
        sgk = s_grid[k, m]
        lk = L[k, m]
        if np.isfinite(l_end[k]):
            sgk = np.append(sgk, ev_s[k])
            lk = np.append(lk, l_end[k])
        # strictly increasing abscissae for np.interp (flat parts: take the deepest l)
        keep = np.append(np.diff(sgk) > 0, True)
        l_req[k] = np.interp(s_req, sgk[keep], lk[keep])
    valid = s_req[None, :] <= ev_s[:, None]
    l_req = np.where(valid, l_req, l_end[:, None])

    # ---- 4. exact states at the requested depths ---------------------------------------------
    shape = l_req.shape
    Er = np.broadcast_to(e0[:, None], shape).ravel()
    Tr = np.broadcast_to(th0[:, None], shape).ravel()
    Ar = np.broadcast_to(A, shape).ravel()
    lf = l_req.ravel().copy()
    vf = valid.ravel()
    lcap = np.broadcast_to(l_end[:, None], shape).ravel()
    sr = evaluate(geom, comp, Er, Tr, lf)
    # polish the linear interpolation: Newton on s(l) = s_req (s(l) has kinks at phase changes)
    s_target = np.broadcast_to(s_req[None, :], shape).ravel()
    resid = _s_of(comp, Tr, Ar, sr, lf) - s_target
    ok0 = sr.ok
    polished = False
    for _ in range(3):
        pending = vf & ok0 & (np.abs(resid) > 1e-10)
        if not pending.any():
            break
        idx = np.nonzero(pending)[0]
        h = 1e-8
        sp = evaluate(geom, comp, Er[idx], Tr[idx], lf[idx] + h)
        slope = (_s_of(comp, Tr[idx], Ar[idx], sp, lf[idx] + h) - s_target[idx] - resid[idx]) / h
        slope = np.where(slope > 1e-3, slope, 1.0)
        l_new = np.minimum(lf[idx] - resid[idx] / slope, lcap[idx])
        sn = evaluate(geom, comp, Er[idx], Tr[idx], l_new)
        rn = _s_of(comp, Tr[idx], Ar[idx], sn, l_new) - s_target[idx]
        better = sn.ok & (np.abs(rn) < np.abs(resid[idx]))
        lf[idx[better]] = l_new[better]
        resid[idx[better]] = rn[better]
        polished |= bool(better.any())
        if not better.any():
            break
    l_req = lf.reshape(shape)
    if polished:
        sr = evaluate(geom, comp, Er, Tr, lf)
    # a jam window narrower than the grid spacing, met by a requested sample: the event is there
    badr = valid & ~sr.ok.reshape(shape)
    if badr.any():
        for k in np.nonzero(badr.any(axis=1))[0].tolist():
            i = int(np.argmax(badr[k]))
            if i == 0:
                raise PhysicsError(
                    "the insertion is already blocked at the first commanded depth; start "
                    "the stroke above the hole",
                    run=int(k),
                    depth=float(s_req[0]),
                )
            valid[k, i:] = False
            kind[k] = "jam"
            l_bad_all[k] = l_req[k, i]
            l_end[k] = l_req[k, i - 1]
            ev_s[k] = s_req[i - 1]
            l_req[k, i:] = l_end[k]
        sr = evaluate(geom, comp, Er, Tr, l_req.ravel())
        ev_idx = np.nonzero(kind != "")[0]
        se = evaluate(geom, comp, e0[ev_idx], th0[ev_idx], l_end[ev_idx])

    phase = sr.phase.reshape(shape).copy()
    codes = {"jam": Phase.JAMMED, "wedge": Phase.WEDGED, "bottom": Phase.INSERTED}
    for k in ev_idx.tolist():
        phase[k, ~valid[k]] = codes[kind[k]]
    res = BatchResult(
        command=np.broadcast_to(s_req, shape).copy(),
        depth=l_req,
        fx=sr.fx.reshape(shape),
        fz=sr.fz.reshape(shape),
        my=sr.my.reshape(shape),
        phase=phase,
        tilt=sr.theta.reshape(shape),
        tip_x=sr.x_t.reshape(shape),
        lateral_deflection=sr.u.reshape(shape),
        angular_deflection=sr.phi.reshape(shape),
        contact_point=sr.contact_point.reshape(shape + (2, 2)),
        contact_normal=sr.contact_normal.reshape(shape + (2, 2)),
        contact_tangent=sr.contact_tangent.reshape(shape + (2, 2)),
        normal_force=sr.normal_force.reshape(shape + (2,)),
        tangential_force=sr.tangential_force.reshape(shape + (2,)),
        sliding=sr.sliding.reshape(shape + (2,)),
        valid=valid,
        event_kind=np.array([None if kk in ("", "bottom") else kk for kk in kind], dtype=object),
        event_depth=l_end,
        event_command=ev_s,
    )
    if ev_idx.size:
        # a jam at two-point onset: the limit of the wrench ratio for an ever harder push with
        # the peg spanning the bore, (0, -L_g sin(theta_2) / r)
        th2 = two_point_tilt(geom, l_bad_all[ev_idx])
        side = np.where(se.theta != 0, np.sign(se.theta), np.where(e0[ev_idx] < 0, 1.0, -1.0))
        at_tp = np.isfinite(th2) & (np.abs(se.theta) >= th2 - 1e-6)
        tp_limit = np.where(
            np.isfinite(se.tp_limit),
            se.tp_limit,
            np.where(at_tp, -lg * np.sin(side * np.nan_to_num(th2)) / geom.peg_radius, np.nan),
        )
        ev_phase = np.where(at_tp | (se.phase == Phase.TWO_POINT), int(Phase.TWO_POINT), se.phase)
        # a jam at the very first touch: the contact that cannot slide is the one being made
        first_touch = ev_phase == Phase.FREE
        ev_phase = np.where(
            first_touch & (l_bad_all[ev_idx] < 0),
            int(Phase.CHAMFER),
            np.where(first_touch, int(Phase.ONE_POINT), ev_phase),
        )
        res.event_state = {
            "run": ev_idx,
            "fx": se.fx,
            "fz": se.fz,
            "my": se.my,
            "theta": se.theta,
            "phase": ev_phase,
            "tp_limit": tp_limit,
            "mode": se.mode,
        }
    return res


def _event_of(geom: PegHoleGeometry, b: BatchResult, k: int) -> InsertionEvent | None:
    kind = b.event_kind[k]
    if kind is None:
        return None
    j = int(np.nonzero(b.event_state["run"] == k)[0][0])
    fx = float(b.event_state["fx"][j])
    fz = float(b.event_state["fz"][j])
    my = float(b.event_state["my"][j])
    th = float(b.event_state["theta"][j])
    r = geom.peg_radius
    lim_y = float(b.event_state["tp_limit"][j])
    depth = float(b.event_depth[k])
    point = (fx / fz, my / (r * fz)) if fz > 0 else (math.copysign(math.inf, fx), math.inf)
    bounds = jamming_parallelogram(geom, max(depth, 0.0))
    last_phase = Phase(int(b.event_state["phase"][j]))
    if kind == "wedge":
        msg = (
            f"peg wedged at depth {depth * 1e3:.3f} mm: two-point contact at "
            f"l/D = {depth / geom.hole_diameter:.3f} < mu = {geom.mu:g} (tilt {math.degrees(th):.2f} deg "
            f"> c/mu = {math.degrees(geom.wedging_tilt):.2f} deg)"
        )
        phase = Phase.TWO_POINT
    elif math.isfinite(lim_y):
        lam = geom.jamming_lambda(max(depth, 0.0))
        msg = (
            f"peg jammed at depth {depth * 1e3:.3f} mm at two-point contact: no sliding "
            f"equilibrium however hard the support pushes; the wrench ratio tends to "
            f"(0, M/(r Fz) = {lim_y:.3f}), outside the sliding region (Whitney's parallelogram "
            f"half-height lambda = {lam:.3f})"
        )
        phase = Phase.TWO_POINT
    else:
        msg = (
            f"peg jammed at depth {depth * 1e3:.3f} mm in {last_phase.name.lower()} contact: no "
            f"quasi-static sliding equilibrium (pressing on the contact turns the peg into it; "
            f"friction holds the peg, mu = {geom.mu:g})"
        )
        phase = last_phase
    return InsertionEvent(
        kind=str(kind),
        depth=depth,
        command=float(b.event_command[k]),
        phase=phase,
        fx=fx,
        fz=fz,
        my=my,
        diagram_point=point,
        limit_point=(0.0, lim_y) if math.isfinite(lim_y) else (math.nan, math.nan),
        diagram_bounds=bounds,
        tilt=th,
        message=msg,
    )


def simulate_insertion(
    geom: PegHoleGeometry,
    compliance: Compliance,
    error: InitialError,
    depths: np.ndarray,
    *,
    insertion_speed: float | None = None,
) -> InsertionResult:
    """Simulate one quasi-static insertion along the commanded stroke ``depths``.

    Parameters
    ----------
    geom, compliance, error:
        Hole and peg, the support's stiffness, the initial errors.
    depths:
        ``(N,)`` non-decreasing commanded support displacements ``s`` along ``-z`` [m] from the
        reference pose (undeflected tip at the nominal mouth height); start above the hole
        (e.g. at ``-(chamfer height + |axial error| + 1 mm)``) to include the approach.
    insertion_speed:
        [m/s] > 0, optional: fills ``InsertionResult.time``; the model is quasi-static, so it
        does not change the forces.

    Returns
    -------
    :class:`InsertionResult`.  Raises :class:`~dexlang.errors.PhysicsError` when the peg
    misses the chamfer (lateral error beyond :attr:`PegHoleGeometry.capture_range`).
    """
    if insertion_speed is not None and not insertion_speed > 0:
        raise PhysicsError("insertion speed must be positive", insertion_speed=insertion_speed)
    b = simulate_batch(
        geom,
        compliance,
        np.array([error.lateral]),
        np.array([error.tilt]),
        np.array([error.axial]),
        depths,
    )
    return InsertionResult(
        **{name: getattr(b, name)[0] for name in InsertionSamples.__struct_fields__},
        event=_event_of(geom, b, 0),
        geometry=geom,
        compliance=compliance,
        error=error,
        time=None if insertion_speed is None else (b.command[0] - b.command[0, 0]) / insertion_speed,
    )

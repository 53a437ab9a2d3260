"""Rolling fingertips: RK4 integration of ``theta``, ``eta``, ``xi`` along an object path.

Report sec. 3.3: the rates follow from the object twist through the 9 x 7 system
``M'_i (theta_dot, eta_dot, xi_dot) = R'_i (v, w)`` solved with the left generalised inverse,
"performed four times for each motion step" by the Runge-Kutta algorithm.  Each step here is
the classical RK4 with stages at ``t``, ``t + dt/2`` (twice) and ``t + dt``; the stage at ``t``
reuses the evaluation stored in the incoming state, so a step costs exactly four evaluations
(three stages and the evaluation of the new state).

Drift correction: the contact conditions (coincident contact points, antiparallel normals) are
holonomic and drift at the integrator's truncation error.  After every step, when the residual
exceeds ``correction_tol`` the state is projected back with Gauss-Newton steps (object pose
fixed, minimum-norm dimensionless correction, see
:meth:`~dexlang.kinematics.grasp_geometry.GraspGeometry.newton_correction`).  Pure rolling
itself (equal velocities of the contact points) is non-holonomic and is only integrated.

Checks of every step (a :class:`~dexlang.errors.PhysicsError` with ``step``, ``time``,
``finger`` and ``value``; the run stops there, never with NaNs): a joint beyond its limits;
loss of reach (the fingertip cannot be brought back onto the object, or the contact left the
fingertip hemisphere or the object surface patch); two fingertips rolled into each other
(:mod:`~dexlang.kinematics.fingertips`); a singular finger (the smallest singular value of the
dimensionless ``M'_i`` below ``singular_threshold``).  The loss of reach by the
drift correction is found as the step is made; the other checks do not feed back into the
integration, and :meth:`RollingIntegrator.run` makes them for all its steps at once (a
singular finger ruled out by one batched Cholesky factorisation, the singular values computed
only where it cannot): the run stops at the same step with the same
error as a check after every step would, and the states before it are the same.
"""

from __future__ import annotations

import math

import numpy as np

from dexlang.compiled.ir import GraspDef, ObjectDef
from dexlang.errors import PhysicsError
from dexlang.kinematics.fingertips import FingertipPairs
from dexlang.kinematics.grasp_geometry import Evaluation, GraspGeometry
from dexlang.kinematics.hand_model import HandModel
from dexlang.kinematics.run import KinematicRun
from dexlang.kinematics.state import KinematicState
from dexlang.motion.path import ObjectPath
from dexlang.quantities import Physical

__all__ = ["ObjectPath", "RollingIntegrator", "DEFAULT_SINGULAR_THRESHOLD", "CHECK_BLOCK"]

# ObjectPath (dexlang.motion): path(t) -> (position (3,), rotation (3, 3), twist (6,)), hand frame,
# twist = (v of the object origin, w); with a ``duration``.

DEFAULT_SINGULAR_THRESHOLD = 1e-3
"""Default bound on the smallest singular value of the dimensionless ``M'_i``."""

CHECK_BLOCK = 64
"""Steps a run integrates before it checks them (all at once): a failing step stops the run
at most this many steps later (the steps after it are not kept)."""


def _pose(path: ObjectPath, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    out = path(t)
    return (
        np.asarray(out[0], dtype=float),
        np.asarray(out[1], dtype=float),
        np.asarray(out[2], dtype=float),
    )


class _PoseTable:
    """The path's poses at the step times and the midpoints between them.

    Paths with a vectorised ``sample(times) -> Trajectory`` (``dexlang.motion.ScrewPath``) are
    evaluated in one call; others point by point.
    """

    def __init__(self, path: ObjectPath, times: np.ndarray) -> None:
        mids = 0.5 * (times[:-1] + times[1:])
        everything = np.concatenate([times, mids])
        sample = getattr(path, "sample", None)
        if callable(sample):
            traj = sample(everything)
            self.positions = np.asarray(traj.positions, dtype=float)
            self.rotations = np.asarray(traj.rotations, dtype=float)
            self.twists = np.asarray(traj.twists, dtype=float)
        else:
            samples = [_pose(path, float(t)) for t in everything]
            self.positions = np.array([p[0] for p in samples])
            self.rotations = np.array([p[1] for p in samples])
            self.twists = np.array([p[2] for p in samples])
        self.n = times.size

    def at(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.positions[k], self.rotations[k], self.twists[k]

    def half(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Between step times ``k`` and ``k + 1``."""
        j = self.n + k
        return self.positions[j], self.rotations[j], self.twists[j]


class RollingIntegrator:
    """Integrates a grasp along an object path with rolling fingertips (report sec. 3.3, 3.4).

    ``singular_threshold``: bound on ``sigma_min`` of the dimensionless ``M'_i``;
    ``correction_tol``: contact residual (m, and for ``|n_t + n_o|``) above which the drift
    correction runs; ``reach_tol``: residual (m) still left after the correction that means the
    finger can no longer follow the object; ``limit_tol``: rad beyond a joint limit tolerated.
    """

    def __init__(
        self,
        hand_model: HandModel,
        obj: ObjectDef,
        grasp: GraspDef,
        singular_threshold: float = DEFAULT_SINGULAR_THRESHOLD,
        correction_tol: float = 1e-10,
        reach_tol: float = 1e-6,
        limit_tol: float = 1e-9,
        max_newton: int = 5,
    ) -> None:
        self.hand = hand_model
        self.geometry = GraspGeometry(hand_model, obj, grasp)
        self.singular_threshold = float(singular_threshold)
        self.correction_tol = float(correction_tol)
        self.reach_tol = float(reach_tol)
        self.limit_tol = float(limit_tol)
        self.max_newton = int(max_newton)
        g = self.geometry
        self._contact_q = np.concatenate(
            [np.arange(s.start, s.stop) for s in (hand_model.joint_slices[i] for i in g.contact_fingers)]
        )
        self._lower = hand_model.lower
        self._upper = hand_model.upper
        self._lower_c = self._lower[self._contact_q]
        self._upper_c = self._upper[self._contact_q]
        self._tips = FingertipPairs(hand_model.tip_radius[list(g.contact_fingers)])

    # ------------------------------------------------------------------ building states
    def settle(
        self,
        q: np.ndarray,
        eta: np.ndarray,
        xi: np.ndarray,
        position: np.ndarray,
        rotation: np.ndarray,
        twist: np.ndarray,
        t: float,
        step: int | None = None,
        move: int | None = None,
    ) -> KinematicState:
        """Evaluate a configuration, correct its drift, check it and return the full state."""
        g = self.geometry
        y = g.stack(np.asarray(q, dtype=float), np.asarray(eta, dtype=float), np.asarray(xi, dtype=float))
        return self._settle(g._evaluate_y(y, position, rotation), twist, t, step, move)

    def _settle(
        self, ev: Evaluation, twist: np.ndarray, t: float, step: int | None, move: int | None
    ) -> KinematicState:
        return self._checked_state(self._correct(ev, t, step, move), twist, t, step, move)

    def _checked_state(
        self, ev: Evaluation, twist: np.ndarray, t: float, step: int | None, move: int | None
    ) -> KinematicState:
        """The state of a corrected evaluation, after the checks of the module docstring."""
        if self._first_failing([ev]) is not None:
            self._check_all(ev, self.geometry.sigma_min(ev), t, step, move)
        return self.geometry.make_state(ev, t, twist)

    def _residual_size(self, ev: Evaluation) -> tuple[float, float]:
        """The largest point mismatch (m) and normal mismatch ``|n_t + n_o|`` component of the
        contacts (:meth:`GraspGeometry.residual`); NaN when any is not finite."""
        points = (ev.tip_point - ev.obj_point).ravel().tolist()
        normals = (ev.tip_normal + ev.obj_normal).ravel().tolist()
        if not (all(map(math.isfinite, points)) and all(map(math.isfinite, normals))):
            return math.nan, math.nan
        return max(map(abs, points)), max(map(abs, normals))

    def _correct(self, ev: Evaluation, t: float, step: int | None, move: int | None) -> Evaluation:
        g = self.geometry
        pos_err, n_err = self._residual_size(ev)
        it = 0
        while (pos_err > self.correction_tol or n_err > self.correction_tol) and it < self.max_newton:
            dq, deta, dxi = g.newton_correction(ev)
            ev = g._evaluate_y(g.stack(ev.q + dq, ev.eta + deta, ev.xi + dxi), ev.position, ev.rotation)
            pos_err, n_err = self._residual_size(ev)
            it += 1
        if not (math.isfinite(pos_err) and math.isfinite(n_err)):
            raise PhysicsError("numerical failure in the rolling computation", step=step, time=t, move=move)
        if pos_err > self.reach_tol or n_err > self.reach_tol * 10.0:
            res = g.residual(ev)
            k = int(np.argmax(np.linalg.norm(res[:, :3], axis=1)))
            raise PhysicsError(
                "loss of reach: the fingertip cannot stay on the object",
                step=step,
                time=t,
                move=move,
                finger=g.contact_finger_names[k],
                value=Physical(float(np.linalg.norm(res[k, :3])), "length"),
            )
        return ev

    def _first_failing(self, evs: list[Evaluation], start: int = 0) -> int | None:
        """The index of the first of ``evs[start:]`` that fails a check (:meth:`_check_all`'s
        conditions, vectorised over the evaluations), or None.  The singular values are
        computed only when the Cholesky test of :meth:`GraspGeometry.singular_free` cannot
        rule a singular finger out."""
        offset, evs = start, evs[start:]
        if not evs:
            return None
        tol = self.limit_tol
        q = np.array([ev.q for ev in evs])[:, self._contact_q]
        bad = ((q < self._lower_c - tol) | (q > self._upper_c + tol)).any(axis=1)
        bad |= (np.abs(np.array([ev.eta for ev in evs])) > np.pi / 2).any(axis=(1, 2))
        xi = np.array([ev.xi for ev in evs])
        for surface, rows in self.geometry.surface_groups:
            margins = surface.margin(xi[:, rows].reshape(-1, 2)).reshape(len(evs), -1)
            bad |= (margins < 0.0).any(axis=1)
        bad |= self._tips.collide(np.array([ev.tip_pos for ev in evs]))
        if not self.geometry.singular_free(evs, self.singular_threshold):
            sigmas = np.array([self.geometry.sigma_min(ev) for ev in evs])
            bad |= (sigmas < self.singular_threshold).any(axis=1)
        found = np.flatnonzero(bad)
        return offset + int(found[0]) if found.size else None

    def _check_all(
        self, ev: Evaluation, sigma: np.ndarray, t: float, step: int | None, move: int | None
    ) -> None:
        g = self.geometry
        q = ev.q
        hand = self.hand
        over = ((q < self._lower - self.limit_tol) | (q > self._upper + self.limit_tol))[self._contact_q]
        if over.any():
            j = int(self._contact_q[np.argmax(over)])
            i = next(i for i, s in enumerate(hand.joint_slices) if s.start <= j < s.stop)
            k = j - hand.joint_slices[i].start
            raise PhysicsError(
                "joint limit",
                hint=f"the motion takes joint '{hand.joint_names[i][k]}' of finger '{hand.finger_names[i]}' "
                "past its limit: shorten or change the motion, or choose contacts that leave the finger room",
                step=step,
                time=t,
                move=move,
                finger=hand.finger_names[i],
                joint=hand.joint_names[i][k],
                value=Physical(float(q[j]), "angle"),
                limit=Physical(float(self._lower[j] if q[j] < self._lower[j] else self._upper[j]), "angle"),
            )
        tip_margin = np.pi / 2 - np.abs(ev.eta)  # the hemisphere |e1|, |e2| <= 90 deg
        if (tip_margin < 0.0).any():
            k = int(np.argmin(tip_margin.min(axis=1)))
            raise PhysicsError(
                "loss of reach: the contact left the fingertip hemisphere",
                step=step,
                time=t,
                move=move,
                finger=g.contact_finger_names[k],
                value=Physical(float(tip_margin[k].min()), "angle"),
            )
        for surface, rows in g.surface_groups:
            margin = surface.margin(ev.xi[rows])
            if (margin < 0.0).any():
                k = int(np.arange(g.n)[rows][np.argmin(margin)])
                raise PhysicsError(
                    f"loss of reach: the contact left the object surface '{surface.name}'",
                    step=step,
                    time=t,
                    move=move,
                    finger=g.contact_finger_names[k],
                    value=float(margin.min()),
                )
        worst = self._tips.worst(ev.tip_pos)
        if worst is not None:
            a, b = g.contact_finger_names[worst[0]], g.contact_finger_names[worst[1]]
            raise PhysicsError(
                f"fingertips collide: '{a}' and '{b}' roll into each other",
                hint="choose contacts farther apart, or a motion that rolls the fingertips less",
                step=step,
                time=t,
                move=move,
                finger=a,
                fingers=f"{a}, {b}",
                overlap=Physical(worst[2], "length"),
            )
        if (sigma < self.singular_threshold).any():
            k = int(np.argmin(sigma))
            raise PhysicsError(
                "singular finger: the rolling system M' lost rank",
                step=step,
                time=t,
                move=move,
                finger=g.contact_finger_names[k],
                value=float(sigma[k]),
                threshold=self.singular_threshold,
            )

    # ------------------------------------------------------------------ integration
    def _rates(
        self, ev: Evaluation, twist: np.ndarray, t: float, step: int | None, move: int | None
    ) -> np.ndarray:
        """Stacked rates ``y_dot``; an exactly singular system becomes a PhysicsError."""
        try:
            return self.geometry.rates_y(ev, twist)
        except np.linalg.LinAlgError:
            sigma = self.geometry.sigma_min(ev)
            k = int(np.argmin(sigma))
            raise PhysicsError(
                "singular finger: the rolling system M' lost rank",
                step=step,
                time=t,
                move=move,
                finger=self.geometry.contact_finger_names[k],
                value=float(sigma[k]),
                threshold=self.singular_threshold,
            ) from None
        # NaNs cannot slip through: they reach the new state, whose residual check in
        # settle() raises on anything not finite.

    def _stage(
        self,
        y: np.ndarray,
        pose: tuple[np.ndarray, np.ndarray, np.ndarray],
        t: float,
        step: int | None,
        move: int | None,
    ) -> np.ndarray:
        """Stacked rates at an RK4 stage ``y`` (as :meth:`_rates` on its evaluation)."""
        try:
            return self.geometry._stage_rates(y, pose[0], pose[1], pose[2])
        except np.linalg.LinAlgError:
            g = self.geometry
            return self._rates(g.evaluate(*g.split(y), pose[0], pose[1]), pose[2], t, step, move)

    def step(
        self,
        state: KinematicState,
        path: ObjectPath,
        t: float,
        dt: float,
        step: int | None = None,
        move: int | None = None,
    ) -> KinematicState:
        """One RK4 step from ``state`` (at time ``t``) to ``t + dt``, then drift correction and
        the checks of the module docstring."""
        end = _pose(path, t + dt)
        ev = self._advance_evaluation(
            state.cache, state.twist, t, dt, _pose(path, t + 0.5 * dt), end, step, move
        )
        return self._checked_state(ev, end[2], t + dt, step, move)

    def _advance_evaluation(
        self,
        ev1: Evaluation,
        twist: np.ndarray,
        t: float,
        dt: float,
        half: tuple[np.ndarray, np.ndarray, np.ndarray],
        end: tuple[np.ndarray, np.ndarray, np.ndarray],
        step: int | None,
        move: int | None,
    ) -> Evaluation:
        """RK4 from the evaluation ``ev1`` at ``t`` (object twist ``twist``) with the object's
        pose and twist at ``t + dt/2`` (``half``) and ``t + dt`` (``end``), then the drift
        correction: the corrected evaluation at ``t + dt``, not yet checked."""
        g = self.geometry
        y = ev1.y if ev1.y is not None else g.stack(ev1.q, ev1.eta, ev1.xi)
        h = 0.5 * dt
        p_h, r_h, w_h = half
        p_e, r_e, w_e = end
        k1 = self._rates(ev1, twist, t, step, move)
        if g._fast:
            # The stages need only the rates: no Evaluation is built for them.
            k2 = self._stage(y + h * k1, half, t + h, step, move)
            k3 = self._stage(y + h * k2, half, t + h, step, move)
            k4 = self._stage(y + dt * k3, end, t + dt, step, move)
            yn = k2 + k3  # y + (dt / 6) (k1 + 2 (k2 + k3) + k4), in place (the same rounding)
            yn *= 2.0
            yn += k1
            yn += k4
            yn *= dt / 6.0
            yn += y
        else:
            k2 = self._rates(g.evaluate(*g.split(y + h * k1), p_h, r_h), w_h, t + h, step, move)
            k3 = self._rates(g.evaluate(*g.split(y + h * k2), p_h, r_h), w_h, t + h, step, move)
            k4 = self._rates(g.evaluate(*g.split(y + dt * k3), p_e, r_e), w_e, t + dt, step, move)
            yn = y + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        return self._correct(g._evaluate_y(yn, p_e, r_e), t + dt, step, move)

    def run(
        self,
        state0: KinematicState,
        path: ObjectPath,
        times: np.ndarray,
        step_offset: int = 0,
        move: int | None = None,
    ) -> KinematicRun:
        """Integrate from ``state0`` over the step times ``times`` (path time, increasing).

        ``states[k]`` is at ``times[k]``; plan step numbers are ``step_offset + k``.  The start
        state is re-evaluated on the path's pose and twist at ``times[0]``, corrected and
        checked (a singular or out-of-limit start fails at ``step_offset``).  Raises
        :class:`PhysicsError` at the first failing step.

        The steps are integrated first and checked after, :data:`CHECK_BLOCK` at a time
        (:meth:`_first_failing`: the checks do not feed back into the integration, so the states
        before the first failing one are those a check after every step gives); a step that
        failed its check stops the run there, before any later failure of the integration.
        """
        times = np.asarray(times, dtype=float)
        if times.ndim != 1 or times.size == 0:
            raise ValueError("times must be a non-empty 1-D array")
        if np.any(np.diff(times) <= 0.0):
            raise ValueError("times must increase strictly")
        poses = _PoseTable(path, times)
        start = self.settle(state0.q, state0.eta, state0.xi, *poses.at(0), float(times[0]), step_offset, move)
        evs: list[Evaluation] = []
        failure: Exception | None = None
        bad: int | None = None
        checked = 0  # evs[:checked] passed their checks
        ev, twist = start.cache, start.twist
        try:
            # past a step that fails its check the integration may meet NaNs before the
            # checks stop the run there: no warnings for them (a NaN never passes _correct)
            with np.errstate(all="ignore"):
                for k in range(1, times.size):
                    t = float(times[k - 1])
                    end = poses.at(k)
                    ev = self._advance_evaluation(
                        ev, twist, t, float(times[k]) - t, poses.half(k - 1), end, step_offset + k, move
                    )
                    twist = end[2]
                    evs.append(ev)
                    if len(evs) - checked == CHECK_BLOCK:
                        bad = self._first_failing(evs, checked)
                        if bad is not None:
                            break
                        checked = len(evs)
        except Exception as err:  # the steps before it are checked first: an earlier failure wins
            failure = err
        if bad is None:
            bad = self._first_failing(evs, checked)
        count = len(evs) if bad is None else bad
        g = self.geometry
        states = [start] + [
            g.make_state(evs[k], float(times[k + 1]), poses.twists[k + 1]) for k in range(count)
        ]
        if bad is not None:
            try:
                sigma = g.sigma_min(evs[bad])
                self._check_all(evs[bad], sigma, float(times[bad + 1]), step_offset + bad + 1, move)
            except PhysicsError as err:
                failure = err
            else:  # pragma: no cover - the vectorised and the full check ask the same
                raise AssertionError("a step failed the vectorised check but not the full one")
        if failure is not None:
            if isinstance(failure, PhysicsError):
                # The steps that did succeed, for a plan that shows where the move stopped.
                failure.partial_run = self._make_run(states, step_offset, move)  # type: ignore[attr-defined]
            raise failure
        return self._make_run(states, step_offset, move)

    def _make_run(self, states: list[KinematicState], step_offset: int, move: int | None) -> KinematicRun:
        return KinematicRun(
            states=tuple(states),
            first_step=step_offset,
            move=move,
            finger_names=self.hand.finger_names,
            joint_names=self.hand.joint_names,
            limits=self.hand.limits,
        )

"""Object paths: the object's pose and twist as functions of time, in the hand frame.

An *object path* is a callable ``path(t) -> (position (3,), rotation (3, 3), twist (6,))``
with a ``duration``; the twist is ``(h v_o,h, h w_o,h)``, the velocity of the object origin and
the angular velocity, as the report's motion computation (sec. 3.2, 3.3) consumes them.

* :class:`ScrewPath` evaluates a :class:`~dexlang.compiled.ir.MotionSpec` exactly (report
  sec. 3.1 with a time law): the kinematic integrator's stages fall between samples, so
  commanded motions are never interpolated.
* :class:`SampledPath` interpolates a sampled :class:`~dexlang.compiled.ir.Trajectory` (e.g.
  an executed compliant motion): positions by cubic Hermite splines using the sampled
  velocities, rotations by scipy's ``RotationSpline``, many times at once (``sample``: the
  integrator asks for a chunk's step times and midpoints in one call).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from dexlang.compiled.ir import MotionSpec, Trajectory, Transform
from dexlang.motion.screw import screw_pose, screw_rotation
from dexlang.motion.timelaw import progress, sample_times

__all__ = ["ObjectPath", "ScrewPath", "SampledPath", "sample_motion", "screw_in_object_frame"]

PathSample = tuple[np.ndarray, np.ndarray, np.ndarray]


@runtime_checkable
class ObjectPath(Protocol):
    """What the kinematic integrator follows: ``duration`` and ``path(t)``."""

    duration: float

    def __call__(self, t: float) -> PathSample:
        """``(position (3,), rotation (3, 3), twist (6,))`` at ``t`` s, hand frame."""
        ...


def screw_in_object_frame(motion: MotionSpec, start: Transform) -> tuple[np.ndarray, np.ndarray]:
    """The screw axis ``(p, r)`` in the start object frame (report sec. 3.1's form).

    A hand-frame axis (point ``p_h``, direction ``r_h``) becomes ``p = A^T (p_h - r_0)``,
    ``r = A^T r_h``; the motion is the same because ``A R(r, phi) = R(A r, phi) A``.
    """
    direction = np.asarray(motion.direction, float)
    direction = direction / np.linalg.norm(direction)
    if motion.frame == "object":
        return np.asarray(motion.point, float), direction
    rot = start.rotation
    return rot.T @ (np.asarray(motion.point, float) - start.position), rot.T @ direction


class ScrewPath:
    """The exact path of a screw motion under its time law, starting at ``start``."""

    def __init__(self, motion: MotionSpec, start: Transform) -> None:
        self.motion = motion
        self.start = start
        self.duration = motion.time_law.duration
        self.point, self.direction = screw_in_object_frame(motion, start)
        self._axis_hand = start.rotation @ self.direction

    def sample(self, times: np.ndarray) -> Trajectory:
        """Poses and twists at many times at once (vectorised)."""
        law = self.motion.time_law
        sigma, rate = progress(law.profile, law.duration, times, law.accel_fraction)
        phi, s = self.motion.angle * sigma, self.motion.distance * sigma
        positions, rotations = screw_pose(
            self.start.position, self.start.rotation, self.point, self.direction, phi, s
        )
        phi_dot, s_dot = self.motion.angle * rate, self.motion.distance * rate
        w = phi_dot[:, None] * self._axis_hand
        # d/dt t(a, phi) = -r x (R p) phi_dot (since t = (I - R) p, dR/dphi = [r]x R)
        rp = screw_rotation(self.direction, phi) @ self.point
        local_v = -np.cross(self.direction, rp) * phi_dot[:, None] + s_dot[:, None] * self.direction
        v = local_v @ self.start.rotation.T
        return Trajectory(np.asarray(times, float), positions, rotations, np.hstack([v, w]))

    def __call__(self, t: float) -> PathSample:
        traj = self.sample(np.array([t]))
        return traj.positions[0], traj.rotations[0], traj.twists[0]


class SampledPath:
    """A smooth path through the samples of a trajectory."""

    def __init__(self, trajectory: Trajectory) -> None:
        self.trajectory = trajectory
        times = trajectory.times
        self.duration = float(times[-1] - times[0])
        self._t0 = float(times[0])
        # scipy's splines are imported here, by the paths that need them: scipy.interpolate
        # brings scipy.optimize along (0.3 s), which commanded motions never use
        from scipy.interpolate import CubicHermiteSpline
        from scipy.spatial.transform import Rotation, RotationSpline

        self._position = CubicHermiteSpline(times, trajectory.positions, trajectory.twists[:, :3])
        self._rotation = RotationSpline(times, Rotation.from_matrix(trajectory.rotations))

    def sample(self, times: np.ndarray) -> Trajectory:
        """Poses and twists at many times at once (both splines evaluated vectorised; times
        outside the samples are clamped to them)."""
        times = np.asarray(times, dtype=float)
        t = np.clip(times + self._t0, self._t0, self._t0 + self.duration)
        rotations = self._rotation(t).as_matrix()
        # RotationSpline's rates are in the body frame; the twist wants the hand frame.
        w_hand = np.einsum("sij,sj->si", rotations, self._rotation(t, 1))
        twists = np.concatenate([self._position(t, 1), w_hand], axis=1)
        return Trajectory(times, self._position(t), rotations, twists)

    def __call__(self, t: float) -> PathSample:
        traj = self.sample(np.array([t]))
        return traj.positions[0], traj.rotations[0], traj.twists[0]


def sample_motion(motion: MotionSpec, start: Transform) -> Trajectory:
    """The motion sampled at its time law's steps (``dt``), both ends included."""
    law = motion.time_law
    return ScrewPath(motion, start).sample(sample_times(law.duration, law.dt))

"""Object paths: twists are the time derivatives of the poses."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dexlang.compiled.ir import MotionSpec, TimeLaw, Transform
from dexlang.motion import SampledPath, ScrewPath, sample_motion

START = Transform(np.array([0.01, -0.02, -0.15]), Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix())


def motion(frame: str, profile: str = "quintic") -> MotionSpec:
    return MotionSpec(
        "screw",
        frame,
        np.array([0.005, 0.01, -0.02]),
        np.array([0.2, -0.4, 0.9]),
        1.3,
        0.03,
        TimeLaw(2.0, profile, 0.01),
    )


def numeric_twist(path, t, h=1e-6):
    p1, r1, _ = path(t + h)
    p0, r0, _ = path(t - h)
    v = (p1 - p0) / (2 * h)
    w_skew = (r1 - r0) / (2 * h) @ path(t)[1].T
    return np.concatenate([v, [w_skew[2, 1], w_skew[0, 2], w_skew[1, 0]]])


@pytest.mark.parametrize("frame", ["hand", "object"])
@pytest.mark.parametrize("profile", ["linear", "trapezoidal", "quintic"])
def test_screw_path_twist_is_derivative(frame, profile):
    path = ScrewPath(motion(frame, profile), START)
    for t in (0.3, 0.9, 1.7):
        np.testing.assert_allclose(path(t)[2], numeric_twist(path, t), atol=1e-7)


def test_hand_frame_axis_is_fixed_in_the_hand():
    m = motion("hand")
    traj = sample_motion(m, START)
    axis = m.direction / np.linalg.norm(m.direction)
    # points on the axis do not move: p + R (r0 - p) + s r with s = 0 along the axis offset
    for _pos, _rot, t in zip(traj.positions, traj.rotations, traj.times):
        w = traj.twists[np.searchsorted(traj.times, t), 3:]
        if np.linalg.norm(w) > 1e-9:
            np.testing.assert_allclose(w / np.linalg.norm(w), axis * np.sign(m.angle), atol=1e-12)
    np.testing.assert_allclose(traj.positions[0], START.position, atol=1e-15)
    np.testing.assert_allclose(
        traj.rotations[-1] @ START.rotation.T, Rotation.from_rotvec(axis * m.angle).as_matrix(), atol=1e-12
    )


def test_sampled_path_reproduces_screw_path_between_samples():
    exact = ScrewPath(motion("object"), START)
    sampled = SampledPath(sample_motion(motion("object"), START))
    for t in (0.123, 1.004, 1.5551):
        p, r, tw = sampled(t)
        pe, re, twe = exact(t)
        np.testing.assert_allclose(p, pe, atol=1e-8)
        np.testing.assert_allclose(r, re, atol=1e-6)
        np.testing.assert_allclose(tw, twe, atol=1e-4)


def test_sampled_path_sample_is_its_calls_at_once():
    """The integrator samples a chunk's times in one call: the same poses and twists as one
    call per time, clamped outside the samples."""
    sampled = SampledPath(sample_motion(motion("object"), START))
    times = np.array([-0.1, 0.0, 0.123, 0.5, 1.004, 1.5551, sampled.duration, sampled.duration + 1.0])
    traj = sampled.sample(times)
    np.testing.assert_array_equal(traj.times, times)
    for k, t in enumerate(times):
        p, r, tw = sampled(float(t))
        np.testing.assert_allclose(traj.positions[k], p, rtol=0, atol=1e-15)
        np.testing.assert_allclose(traj.rotations[k], r, rtol=0, atol=1e-15)
        np.testing.assert_allclose(traj.twists[k], tw, rtol=0, atol=1e-15)
    np.testing.assert_allclose(traj.positions[0], traj.positions[1], atol=0)
    np.testing.assert_allclose(traj.positions[-1], traj.positions[-2], atol=0)

"""Report sec. 3.1: t(a, phi) and R(a, phi) against an independent axis-angle form."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from dexlang.motion import screw_pose, screw_rotation, screw_translation

finite = st.floats(-1.0, 1.0, allow_nan=False)
vectors = arrays(float, 3, elements=finite)
angles = st.floats(-2 * np.pi, 2 * np.pi, allow_nan=False)


def unit(v: np.ndarray) -> np.ndarray | None:
    n = np.linalg.norm(v)
    return None if n < 1e-3 else v / n


@given(vectors, angles)
def test_rotation_matches_rotvec(d, phi):
    r = unit(d)
    if r is None:
        return
    expected = Rotation.from_rotvec(phi * r).as_matrix()
    np.testing.assert_allclose(screw_rotation(r, phi), expected, atol=1e-12)


@given(vectors, angles)
def test_rotation_is_proper_orthonormal(d, phi):
    r = unit(d)
    if r is None:
        return
    rot = screw_rotation(r, phi)
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert abs(np.linalg.det(rot) - 1.0) < 1e-12


@given(vectors, vectors, angles)
def test_translation_is_rotation_about_offset_axis(p, d, phi):
    """t(a, phi) moves the origin as a rotation about the axis through p: (I - R) p."""
    r = unit(d)
    if r is None:
        return
    rot = Rotation.from_rotvec(phi * r).as_matrix()
    np.testing.assert_allclose(screw_translation(p, r, phi), p - rot @ p, atol=1e-12)


@settings(max_examples=60)
@given(vectors, vectors, angles, angles, finite, finite, vectors, vectors)
def test_screws_about_one_axis_compose(p, d, phi1, phi2, s1, s2, r0, rotvec0):
    """Two screw motions about one axis = one screw with the angles and distances added."""
    r = unit(d)
    if r is None:
        return
    a0 = Rotation.from_rotvec(rotvec0).as_matrix()
    pos1, rot1 = screw_pose(r0, a0, p, r, phi1, s1)
    # the second motion's axis, expressed in the object frame after the first motion
    p_after = rot1.T @ (r0 + a0 @ p - pos1)
    r_after = rot1.T @ (a0 @ r)
    pos2, rot2 = screw_pose(pos1, rot1, p_after, r_after, phi2, s2)
    pos, rot = screw_pose(r0, a0, p, r, phi1 + phi2, s1 + s2)
    np.testing.assert_allclose(pos2, pos, atol=1e-9)
    np.testing.assert_allclose(rot2, rot, atol=1e-12)


def test_vectorised_over_angles():
    r = np.array([0.0, 0.6, 0.8])
    phis = np.linspace(-3, 3, 7)
    batch = screw_rotation(r, phis)
    assert batch.shape == (7, 3, 3)
    for phi, rot in zip(phis, batch):
        np.testing.assert_allclose(rot, screw_rotation(r, phi), atol=1e-15)

"""dexlang.rotations: S(r) (report sec. 3.2) and R(a, phi) (sec. 3.1), batched, against scipy."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dexlang.rotations import axis_angle_matrix, rotation_between, skew

RNG = np.random.default_rng(11)


def _units(*shape: int) -> np.ndarray:
    v = RNG.normal(size=(*shape, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_skew_is_the_cross_product_over_leading_axes():
    r, w = RNG.normal(size=(2, 4, 5, 3))
    s = skew(r)
    assert s.shape == (4, 5, 3, 3)
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", s, w), np.cross(r, w), atol=1e-15)
    np.testing.assert_array_equal(s, -np.swapaxes(s, -1, -2))
    assert skew(r[0, 0]).shape == (3, 3)


def test_axis_angle_matrix_is_the_rotation_vector_map():
    axes, angles = _units(7), RNG.uniform(-2 * np.pi, 2 * np.pi, 7)
    expected = Rotation.from_rotvec(angles[:, None] * axes).as_matrix()
    np.testing.assert_allclose(axis_angle_matrix(axes, angles), expected, atol=1e-14)


@pytest.mark.parametrize(
    ("axis_shape", "angle_shape", "shape"),
    [((3,), (), (3, 3)), ((3,), (6,), (6, 3, 3)), ((6, 3), (), (6, 3, 3)), ((2, 1, 3), (4,), (2, 4, 3, 3))],
)
def test_axis_angle_matrix_broadcasts_axes_and_angles(axis_shape, angle_shape, shape):
    axes = np.broadcast_to(_units(1)[0], axis_shape)
    angles = np.broadcast_to(0.7, angle_shape)
    rot = axis_angle_matrix(axes, angles)
    assert rot.shape == shape
    np.testing.assert_allclose(rot @ np.swapaxes(rot, -1, -2), np.broadcast_to(np.eye(3), shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-14)


def test_a_quarter_turn_about_z_takes_x_to_y():
    rot = axis_angle_matrix(np.array([0.0, 0.0, 1.0]), np.pi / 2)
    np.testing.assert_allclose(rot @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-16)


def test_rotation_between_is_the_smallest_rotation_onto_b():
    for a, b in zip(_units(20), _units(20), strict=True):
        rot = rotation_between(a, b)
        np.testing.assert_allclose(rot @ a, b, atol=1e-14)
        # the smallest rotation turns by the angle between a and b, about their common normal
        angle = np.linalg.norm(Rotation.from_matrix(rot).as_rotvec())
        assert angle == pytest.approx(np.arccos(np.clip(a @ b, -1.0, 1.0)), abs=1e-7)
        np.testing.assert_allclose(rot @ np.cross(a, b), np.cross(a, b), atol=1e-14)


def test_rotation_between_parallel_and_antiparallel():
    ex, ez = np.eye(3)[0], np.eye(3)[2]
    np.testing.assert_array_equal(rotation_between(ez, ez), np.eye(3))
    # b = -a: half a turn about a x e_y for a near e_x (about z), about a x e_x otherwise (about y)
    np.testing.assert_allclose(rotation_between(ex, -ex), np.diag([-1.0, -1.0, 1.0]), atol=1e-15)
    np.testing.assert_allclose(rotation_between(ez, -ez), np.diag([-1.0, 1.0, -1.0]), atol=1e-15)


@pytest.mark.parametrize("offset", [1e-4, 1e-7, 1e-11])
def test_rotation_between_keeps_its_digits_near_antiparallel(offset):
    a = np.array([1.0, 0.0, 0.0])
    b = np.array([-1.0, offset, 0.0]) / np.hypot(1.0, offset)
    rot = rotation_between(a, b)
    np.testing.assert_allclose(rot @ a, b, atol=1e-15)
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-15)

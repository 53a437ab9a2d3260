"""The world model: support points, the chamfered hole's signed distance, contact wrenches."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from dexlang.compiled.ir import HoleBlock, ObjectDef, ShapeKind, TablePlane, Transform
from dexlang.runtime.world import (
    contact_wrench_hand,
    environment_contact,
    hole_block_signed_distance,
    object_surface_samples,
    support_point,
    weight_wrench_hand,
)

PEG = ObjectDef("peg", ShapeKind.CYLINDER, 0.05, np.zeros(3), Transform.identity(), radius=0.008, length=0.12)
SHAPES = [
    PEG,
    ObjectDef("ball", ShapeKind.SPHERE, 0.1, np.zeros(3), Transform.identity(), radius=0.03),
    ObjectDef(
        "box",
        ShapeKind.BOX,
        0.1,
        np.zeros(3),
        Transform.identity(),
        half_extents=np.array([0.01, 0.02, 0.03]),
    ),
    ObjectDef(
        "egg",
        ShapeKind.ELLIPSOID,
        0.1,
        np.zeros(3),
        Transform.identity(),
        half_extents=np.array([0.01, 0.02, 0.03]),
    ),
]
HOLE = HoleBlock(
    "hole",
    Transform(np.array([0.0, 0.0, -0.3]), np.eye(3)),
    0.0162,
    0.04,
    0.003,
    np.deg2rad(45),
    np.array([0.05, 0.05, 0.03]),
    1e4,
    0.3,
)
HOLE30 = HoleBlock(
    "hole30", HOLE.pose, 0.0162, 0.04, 0.003, np.deg2rad(30), np.array([0.05, 0.05, 0.03]), 1e4, 0.3
)
rotations = st.builds(
    lambda v: Rotation.from_rotvec(v).as_matrix(),
    st.lists(st.floats(-3, 3), min_size=3, max_size=3).map(np.array),
)
directions = (
    st.lists(st.floats(-1, 1), min_size=3, max_size=3).map(np.array).filter(lambda d: np.linalg.norm(d) > 0.1)
)


@settings(max_examples=40)
@given(st.sampled_from(SHAPES), rotations, directions)
def test_support_point_is_the_farthest_surface_point(obj, rot, d):
    d = d / np.linalg.norm(d)
    pos = np.array([0.01, -0.02, 0.03])
    best = support_point(obj, pos, rot, d) @ d
    samples = pos + object_surface_samples(obj, 64) @ rot.T
    assert best >= np.max(samples @ d) - 1e-12
    assert best <= np.max(samples @ d) + 2e-3  # the samples are within 2 mm of the surface extremum


def test_table_pushes_a_sphere_with_its_stiffness():
    ball = SHAPES[1]
    table = TablePlane("table", np.array([0.0, 0.0, -0.1]), np.array([0.0, 0.0, 1.0]), 2000.0, 0.5)
    assert environment_contact(table, ball, np.array([0, 0, -0.069]), np.eye(3)) is None
    c = environment_contact(table, ball, np.array([0, 0, -0.071]), np.eye(3))
    assert c.penetration == pytest.approx(0.001)
    np.testing.assert_allclose(c.force, [0, 0, 2.0], atol=1e-12)
    np.testing.assert_allclose(c.point, [0, 0, -0.101], atol=1e-12)
    # a force through the centre has no moment about it
    np.testing.assert_allclose(contact_wrench_hand(c, np.array([0, 0, -0.071]))[3:], 0.0, atol=1e-15)


def test_flat_face_on_table_acts_at_the_face_centre():
    table = TablePlane("table", np.array([0.0, 0.0, -0.1]), np.array([0.0, 0.0, 1.0]), 1e4, 0.5)
    c = environment_contact(table, PEG, np.array([0.0, 0.0, -0.0405]), np.eye(3))
    np.testing.assert_allclose(c.point, [0.0, 0.0, -0.1005], atol=1e-12)


def test_hole_block_signed_distance_regions():
    r_bore = HOLE.diameter / 2
    pts = np.array(
        [
            [0.0, 0.0, -0.01],  # in the bore: outside the solid by the bore radius
            [0.02, 0.0, -0.01],  # in the block's material
            [0.02, 0.0, 0.002],  # above the top face
            [0.0, 0.0, -0.05],  # below the blind hole's floor: inside the solid
        ]
    )
    d, n = hole_block_signed_distance(HOLE, pts)
    assert d[0] == pytest.approx(r_bore)
    assert d[1] < 0 and d[3] < 0
    assert d[2] == pytest.approx(0.002)
    np.testing.assert_allclose(n[2], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(n[3], [0, 0, 1], atol=1e-12)  # floor pushes up


def test_chamfer_normal_is_at_the_chamfer_angle():
    # a point just inside the material behind the chamfer's middle
    r_mid = HOLE30.diameter / 2 + HOLE30.chamfer_width / 2
    z_mid = -HOLE30.chamfer_width / 2 / np.tan(HOLE30.chamfer_angle)
    # the chamfer runs down and in at alpha from the axis; into the material is (cos a, -sin a)
    inward = np.array([np.cos(HOLE30.chamfer_angle), 0, -np.sin(HOLE30.chamfer_angle)])
    p = np.array([r_mid, 0.0, z_mid]) + 1e-4 * inward
    d, n = hole_block_signed_distance(HOLE30, p[None])
    assert d[0] == pytest.approx(-1e-4)
    np.testing.assert_allclose(n[0], -inward, atol=1e-9)


def test_peg_tip_on_chamfer_is_pushed_up_and_towards_the_axis():
    x = HOLE30.diameter / 2 + HOLE30.chamfer_width / 2 - PEG.radius  # rim over the chamfer's middle
    z_rim = -0.3 - HOLE30.chamfer_width / 2 / np.tan(HOLE30.chamfer_angle) - 2e-4
    c = environment_contact(HOLE30, PEG, np.array([x, 0, z_rim + PEG.length / 2]), np.eye(3))
    assert c is not None and c.force[2] > 0 and c.force[0] < 0
    np.testing.assert_allclose(
        np.arctan2(-c.normal[0], c.normal[2]), np.pi / 2 - HOLE30.chamfer_angle, atol=0.05
    )


@given(rotations)
def test_weight_acts_at_the_centre_of_mass(rot):
    obj = ObjectDef("o", ShapeKind.SPHERE, 0.2, np.array([0.01, 0.0, 0.0]), Transform.identity(), radius=0.02)
    w = weight_wrench_hand(obj, np.zeros(3), rot)
    np.testing.assert_allclose(w[:3], [0, 0, -0.2 * 9.81])
    np.testing.assert_allclose(w[3:], np.cross(rot @ obj.com, w[:3]), atol=1e-15)


def test_hole_block_outer_faces_push_outwards():
    """Near the block's outer side and bottom faces the normal is theirs, not the bore's."""
    pts = np.array([[0.0495, 0.0, -0.015], [0.02, 0.0, -0.0595], [0.055, 0.0, -0.015]])
    d, n = hole_block_signed_distance(HOLE, pts)
    assert d[0] == pytest.approx(-0.0005) and d[1] == pytest.approx(-0.0005)
    np.testing.assert_allclose(n[0], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(n[1], [0, 0, -1], atol=1e-12)
    assert d[2] == pytest.approx(0.005)
    np.testing.assert_allclose(n[2], [1, 0, 0], atol=1e-12)

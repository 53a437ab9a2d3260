"""The world model: support points, the chamfered hole's signed distance, contact wrenches."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from dexlang.compiled.ir import HoleBlock, ObjectDef, ShapeKind, TablePlane, Transform
from dexlang.runtime import world
from dexlang.runtime.world import (
    World,
    _box_centre,
    _lower_bounds,
    actual_environment,
    hole_block_signed_distance,
    object_surface_samples,
    part_contacts,
    support_points,
    weight_wrenches_object,
)


def support_point(obj, position, rotation, direction):
    return support_points(obj, position[None], rotation[None], direction)[0]


def reaction(part, obj, position):
    """One pose's environment wrench (hand frame) and penetration, a fresh world, no rotation."""
    wrench, depth = World((part,), obj).reaction(np.asarray(position, float)[None], np.eye(3)[None])
    return wrench[0], depth[0]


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
    wrench, depth = reaction(table, ball, [0, 0, -0.069])
    assert depth == 0.0 and not wrench.any()
    wrench, depth = reaction(table, ball, [0, 0, -0.071])
    assert depth == pytest.approx(0.001)
    np.testing.assert_allclose(wrench[:3], [0, 0, 2.0], atol=1e-12)
    # a force through the centre has no moment about it
    np.testing.assert_allclose(wrench[3:], 0.0, atol=1e-15)
    c = part_contacts(table, ball, np.array([[0, 0, -0.071]]), np.eye(3)[None], object_surface_samples(ball))
    np.testing.assert_allclose(c.point[0], [0, 0, -0.101], atol=1e-12)


def test_flat_face_on_table_acts_at_the_face_centre():
    table = TablePlane("table", np.array([0.0, 0.0, -0.1]), np.array([0.0, 0.0, 1.0]), 1e4, 0.5)
    c = part_contacts(
        table, PEG, np.array([[0.0, 0.0, -0.0405]]), np.eye(3)[None], object_surface_samples(PEG)
    )
    np.testing.assert_allclose(c.point[0], [0.0, 0.0, -0.1005], atol=1e-12)


def test_friction_sticks_then_slides_at_mu_n_against_the_motion():
    """Coulomb friction: a box pressed on a table and pulled along +x first sticks (the
    tangential reaction grows with the displacement, k u) and then slides with exactly mu N
    against the motion; pulled back it sticks again before sliding the other way."""
    box = SHAPES[2]
    k, mu = 2000.0, 0.3
    table = TablePlane("t", np.array([0.0, 0.0, -0.1]), np.array([0.0, 0.0, 1.0]), k, mu)
    world = World((table,), box)
    depth = 0.0005
    z = -0.1 + box.half_extents[2] - depth
    xs = np.concatenate([np.linspace(0, 0.002, 41), np.linspace(0.002, 0.0015, 11)[1:]])
    positions = np.column_stack([xs, np.zeros_like(xs), np.full_like(xs, z)])
    wrench, _ = world.reaction(positions, np.repeat(np.eye(3)[None], len(xs), axis=0))
    normal = k * depth
    assert np.allclose(wrench[:, 2], normal)
    stick_limit = mu * normal / k  # the displacement at which sticking ends
    sticking = xs[:41] < stick_limit - 1e-12
    np.testing.assert_allclose(wrench[:41][sticking, 0], -k * xs[:41][sticking], atol=1e-12)
    np.testing.assert_allclose(wrench[:41][~sticking, 0], -mu * normal, atol=1e-12)
    assert np.all(np.abs(wrench[:, 1]) < 1e-15)
    # reversing: the anchor sits mu N / k behind; the force first relaxes, then pushes back
    back = wrench[41:, 0]
    assert back[0] > -mu * normal and np.all(np.diff(back) > -1e-12)
    np.testing.assert_allclose(back[-1], mu * normal, atol=1e-12)
    assert np.all(np.abs(back) <= mu * normal + 1e-12)


def test_a_hole_with_an_error_lies_where_the_peg_sees_it():
    hole = HoleBlock(
        "h", HOLE.pose, HOLE.diameter, HOLE.depth, HOLE.chamfer_width, HOLE.chamfer_angle, HOLE.size, 1e4, 0.3,
        error={"x": 0.002, "z": -0.001, "phi_y": 0.05},
    )  # fmt: skip
    (moved,) = actual_environment((hole,))
    np.testing.assert_allclose(moved.pose.position, HOLE.pose.position + [-0.002, 0.0, 0.001], atol=1e-15)
    tilt = Rotation.from_matrix(moved.pose.rotation).as_rotvec()
    np.testing.assert_allclose(tilt, [0.0, -0.05, 0.0], atol=1e-15)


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


def test_a_hole_without_a_chamfer_has_finite_distances_and_a_square_edge():
    """Chamfer width 0 (the language's default) once closed the profile with a zero-length edge
    whose 0/0 made every distance NaN (found by the fuzz test)."""
    sharp = HoleBlock(
        "sharp", HOLE.pose, 0.0162, 0.04, 0.0, np.deg2rad(45), np.array([0.05, 0.05, 0.03]), 1e4, 0.3
    )
    r_bore = sharp.diameter / 2
    pts = np.array([[0.0, 0.0, -0.01], [r_bore + 0.001, 0.0, 0.0005], [r_bore - 0.0005, 0.0, 0.0001]])
    d, n = hole_block_signed_distance(sharp, pts)
    assert np.all(np.isfinite(d)) and np.all(np.isfinite(n))
    assert d[0] == pytest.approx(r_bore)
    assert d[1] == pytest.approx(0.0005)  # above the top face, beside the mouth's square edge
    np.testing.assert_allclose(n[1], [0, 0, 1], atol=1e-12)
    assert d[2] == pytest.approx(np.hypot(0.0005, 0.0001))  # over the bore, nearest the edge itself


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
    positions = np.array([[x, 0, z_rim + PEG.length / 2]])
    c = part_contacts(HOLE30, PEG, positions, np.eye(3)[None], object_surface_samples(PEG))
    wrench, _ = reaction(HOLE30, PEG, positions[0])
    assert c.depth[0] > 0 and wrench[2] > 0 and wrench[0] < 0
    np.testing.assert_allclose(
        np.arctan2(-c.normal[0, 0], c.normal[0, 2]), np.pi / 2 - HOLE30.chamfer_angle, atol=0.05
    )


@given(rotations)
def test_weight_acts_at_the_centre_of_mass(rot):
    obj = ObjectDef("o", ShapeKind.SPHERE, 0.2, np.array([0.01, 0.0, 0.0]), Transform.identity(), radius=0.02)
    w = weight_wrenches_object(obj, rot[None])[0]
    np.testing.assert_allclose(rot @ w[:3], [0, 0, -0.2 * 9.81], atol=1e-15)
    # the moment about the object origin is that of the weight at the centre of mass
    np.testing.assert_allclose(rot @ w[3:], np.cross(rot @ obj.com, rot @ w[:3]), atol=1e-15)


def test_hole_block_outer_faces_push_outwards():
    """Near the block's outer side and bottom faces the normal is theirs, not the bore's."""
    pts = np.array([[0.0495, 0.0, -0.015], [0.02, 0.0, -0.0595], [0.055, 0.0, -0.015]])
    d, n = hole_block_signed_distance(HOLE, pts)
    assert d[0] == pytest.approx(-0.0005) and d[1] == pytest.approx(-0.0005)
    np.testing.assert_allclose(n[0], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(n[1], [0, 0, -1], atol=1e-12)
    assert d[2] == pytest.approx(0.005)
    np.testing.assert_allclose(n[2], [1, 0, 0], atol=1e-12)


@pytest.mark.slow
@settings(max_examples=60)
@given(
    st.floats(-0.03, 0.03),
    st.floats(-0.03, 0.03),
    st.floats(-0.01, 0.04),
    st.floats(-0.3, 0.3),
    st.sampled_from([HOLE, HOLE30]),
)
def test_contact_only_is_exact_where_the_peg_touches(x, y, dz, tilt, hole):
    """The world's culled evaluation (samples far outside the block's box not probed) gives the
    exact contact where the object touches, and a negative depth where it does not."""
    rot = Rotation.from_rotvec([0.0, tilt, 0.0]).as_matrix()
    top = hole.pose.position[2]
    positions = np.array([[x, y, top + PEG.length / 2 + dz], [x, y, top + PEG.length / 2 + dz - 0.004]])
    rotations = np.repeat(rot[None], 2, axis=0)
    samples = object_surface_samples(PEG)
    exact = part_contacts(hole, PEG, positions, rotations, samples)
    culled = part_contacts(hole, PEG, positions, rotations, samples, contact_only=True)
    touching = exact.depth > 0
    assert np.array_equal(culled.depth > 0, touching)
    np.testing.assert_array_equal(culled.depth[touching], exact.depth[touching])
    np.testing.assert_allclose(culled.point[touching], exact.point[touching], rtol=0, atol=1e-15)
    np.testing.assert_allclose(culled.normal[touching], exact.normal[touching], rtol=0, atol=1e-15)
    assert np.all(culled.depth[~touching] <= 0.0)
    assert np.all(culled.depth[~touching] >= exact.depth[~touching] - 1e-15)  # a bound on the clearance


HOLE60_THROUGH = HoleBlock(
    "through", HOLE.pose, 0.0162, 0.08, 0.004, np.deg2rad(60), np.array([0.05, 0.05, 0.03]), 1e4, 0.3
)


@settings(max_examples=200)
@given(
    st.lists(st.floats(-0.016, 0.016), min_size=2, max_size=2),
    st.floats(-0.045, 0.004),  # the blind holes' floor is at -40 mm
    st.lists(st.floats(0.0, 0.003), min_size=3, max_size=3),
    st.sampled_from([HOLE, HOLE30, HOLE60_THROUGH]),
)
def test_the_culling_bound_is_below_the_signed_distance_everywhere_in_its_box(xy, z, spread, hole):
    """A box's positive bound (the chamfer's line included) is at most the exact signed
    distance at every point of a grid over the box: near the mouth, the chamfer, the bore and
    a blind hole's floor (only positive bounds cull)."""
    middle_hole = np.array([xy[0], xy[1], z])
    spread = np.array(spread)
    bound = _lower_bounds(hole, (middle_hole - _box_centre(hole))[None], spread[None])[0]
    g = np.linspace(-1.0, 1.0, 5)
    grid = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    sdf = hole_block_signed_distance(hole, middle_hole + grid * spread)[0]
    assert bound <= 0.0 or bound <= sdf.min() + 1e-15


def test_a_peg_over_the_chamfer_that_does_not_touch_it_is_not_probed(monkeypatch):
    """The peg 1.5 mm off the axis, its tip 1 mm into the mouth: its rim is beyond the bore's
    radius, but on the axis side of the chamfer (0.4 mm from it): no sample is probed."""
    probed = []
    exact = world.hole_block_signed_distance
    monkeypatch.setattr(
        world, "hole_block_signed_distance", lambda b, p: probed.append(len(p)) or exact(b, p)
    )
    top = HOLE.pose.position[2]
    position = np.array([[0.0015, 0.0, top + PEG.length / 2 - 0.001]])
    samples = object_surface_samples(PEG)
    c = part_contacts(HOLE, PEG, position, np.eye(3)[None], samples, contact_only=True)
    assert not probed and c.depth[0] < 0.0
    full = part_contacts(HOLE, PEG, position, np.eye(3)[None], samples)
    assert -4.3e-4 < full.depth[0] < -4.1e-4  # the gap to the chamfer: (10.1 - 9.5) mm cos 45 deg


def test_contact_only_probes_no_sample_far_from_the_block():
    """A peg 5 mm above the block: every sample is culled, and the depth is minus the gap."""
    samples = object_surface_samples(PEG)
    top = HOLE.pose.position[2]
    c = part_contacts(
        HOLE,
        PEG,
        np.array([[0.03, 0.0, top + PEG.length / 2 + 0.005]]),
        np.eye(3)[None],
        samples,
        contact_only=True,
    )
    assert c.depth[0] == pytest.approx(-0.005)

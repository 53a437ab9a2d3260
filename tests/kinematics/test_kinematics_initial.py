"""initial_state: direct and numerical IK put the fingertips on the pre-selected contacts."""

from __future__ import annotations

import numpy as np
import pytest
from kinematics_testlib import (
    FINGER_ANGLES,
    MM,
    PEG_CENTER,
    GraspDef,
    box_object,
    contact,
    ellipsoid_grasp,
    ellipsoid_object,
    peg,
    side_grasp,
    sphere_grasp,
    sphere_object,
)

from dexlang.compiled.ir import Transform
from dexlang.errors import DexError, PhysicsError
from dexlang.kinematics import HandModel, KinematicState, initial_state
from dexlang.kinematics.inverse_kinematics import direct_solutions, karlsruhe_chain, numerical_solutions


def box_grasp() -> GraspDef:
    # Faces toward the three finger bases do not exist on a box; use +y and the two -x/+x faces.
    return GraspDef(
        "box",
        (
            contact("f1", "+y", (0.0, 0.0)),
            contact("f2", "-x", (-0.005, 0.0)),
            contact("f3", "+x", (-0.005, 0.0)),
        ),
    )


CASES = [
    ("peg", peg(), side_grasp()),
    ("peg_high", peg(), side_grasp(height=0.01)),
    ("sphere", sphere_object(), sphere_grasp()),
    ("sphere_lat", sphere_object(), sphere_grasp(lat=-0.3)),
    ("ellipsoid", ellipsoid_object(), ellipsoid_grasp()),
    ("box", box_object(), box_grasp()),
]


def check_contact_state(s: KinematicState) -> None:
    np.testing.assert_allclose(s.gap, 0.0, atol=1e-12)
    np.testing.assert_allclose(s.mismatch, 0.0, atol=1e-12)
    np.testing.assert_allclose(s.tip_normals, -s.normals, atol=1e-12)  # antiparallel normals
    np.testing.assert_allclose(np.linalg.norm(s.tip_centers - s.contact_points, axis=1), 0.01, atol=1e-12)
    assert np.all(np.abs(s.eta) <= np.pi / 2)


@pytest.mark.parametrize("name,obj,grasp", CASES, ids=[c[0] for c in CASES])
def test_initial_state_touches_every_contact(karlsruhe_model: HandModel, name, obj, grasp) -> None:
    s = initial_state(karlsruhe_model, obj, (obj.pose.position, obj.pose.rotation), grasp)
    check_contact_state(s)
    # xi stays the user's parameters, contact points are where the IR says.
    np.testing.assert_allclose(s.xi, [c.params for c in grasp.contacts], atol=1e-12)
    for _k, i in enumerate(s.contact_fingers):
        lim = karlsruhe_model.limits[i]
        assert np.all(s.joints[i] >= lim[:, 0]) and np.all(s.joints[i] <= lim[:, 1])
    np.testing.assert_allclose(
        s.contact_points, obj.pose.position + s.contact_points_object @ obj.pose.rotation.T, atol=1e-15
    )
    # Contact frames: z = outward normal, in object / fingertip frames.
    np.testing.assert_allclose(s.contact_rotations[:, :, 2] @ obj.pose.rotation.T, s.normals, atol=1e-12)
    assert s.sigma_min.shape == (3,) and np.all(s.sigma_min > 1e-2)


def test_rotated_object_pose_is_used(karlsruhe_model: HandModel) -> None:
    obj = peg()
    c, s_ = np.cos(0.4), np.sin(0.4)
    rot = np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1.0]])
    state = initial_state(karlsruhe_model, obj, Transform(PEG_CENTER + [0, 0, 0.005], rot), side_grasp())
    check_contact_state(state)
    np.testing.assert_allclose(state.object_rotation, rot)


@pytest.mark.slow
def test_direct_and_numerical_ik_agree(karlsruhe_model: HandModel) -> None:
    hm = karlsruhe_model
    rng = np.random.default_rng(11)
    for _ in range(10):
        q = rng.uniform(-1.0, 1.0, size=9)
        pos, _ = hm.fingertip_poses(q)
        for i in range(3):
            chain = karlsruhe_chain(hm, i)
            assert chain is not None
            direct = direct_solutions(chain, pos[i], hm.limits[i])
            numeric = numerical_solutions(hm, i, pos[i], hm.neutral())
            assert direct.solutions and numeric.solutions
            assert any(np.allclose(s, q[3 * i : 3 * i + 3], atol=1e-9) for s in direct.solutions)
            for sol in direct.solutions + numeric.solutions:
                qq = q.copy()
                qq[3 * i : 3 * i + 3] = sol
                np.testing.assert_allclose(hm.fingertip_pose(qq, i)[0], pos[i], atol=1e-10)


def test_unreachable_contact_names_finger_and_distance(karlsruhe_model: HandModel) -> None:
    far = peg(center=np.array([0.0, 0.0, -0.300]))
    with pytest.raises(PhysicsError, match="contact out of reach") as err:
        initial_state(karlsruhe_model, far, (far.pose.position, far.pose.rotation), side_grasp())
    e = err.value
    assert e.finger == "f1"
    # Tip centre needed at (0, 25, -300) mm from a base at (0, 50, -80) with reach l2 + l3 from joint 2.
    base_j2_to_target = 0.300 - 0.080 - 0.020
    expected = np.hypot(base_j2_to_target, 0.025) - 0.109
    assert e.distance == pytest.approx(expected, rel=0.05)
    assert "distance" in e.render() and "f1" in e.render()


def test_contact_outside_the_surface_patch(karlsruhe_model: HandModel) -> None:
    obj = peg()
    grasp = GraspDef("bad", (contact("f1", "side", (FINGER_ANGLES[0], 0.05)),))
    with pytest.raises(PhysicsError, match="outside the object surface"):
        initial_state(karlsruhe_model, obj, (obj.pose.position, obj.pose.rotation), grasp)


def test_two_contacts_on_one_finger_is_an_error(karlsruhe_model: HandModel) -> None:
    obj = peg()
    grasp = GraspDef("bad", (contact("f1", "side", (1.5, 0.0)), contact("f1", "side", (1.6, 0.0))))
    with pytest.raises(DexError, match="two contacts"):
        initial_state(karlsruhe_model, obj, (obj.pose.position, obj.pose.rotation), grasp)


def test_partial_grasp_keeps_other_fingers(karlsruhe_model: HandModel) -> None:
    obj = sphere_object(radius=20 * MM)
    grasp = GraspDef(
        "two",
        (contact("f1", "sphere", (FINGER_ANGLES[0], 0.0)), contact("f3", "sphere", (FINGER_ANGLES[2], 0.0))),
    )
    s = initial_state(karlsruhe_model, obj, (obj.pose.position, obj.pose.rotation), grasp)
    assert s.contact_finger_names == ("f1", "f3")
    np.testing.assert_allclose(s.joints[1], karlsruhe_model.neutral()[3:6])
    assert s.fingertip_positions.shape == (3, 3) and len(s.jacobians) == 2


@pytest.mark.slow
def test_out_of_reach_reports_the_true_distance_to_the_reachable_set(karlsruhe_model: HandModel) -> None:
    """The shortfall is the distance from the needed fingertip centre to what the finger reaches
    within its joint limits: a dense grid over the joint box (forward kinematics only) cannot
    get closer, and gets within the grid's resolution of it."""
    from dexlang.kinematics.inverse_kinematics import numerical_solutions, reach_shortfall

    hm = karlsruhe_model
    target = np.array([0.0, 0.04, -0.30])  # far below finger 1's base
    q0 = hm.neutral()
    shortfall = reach_shortfall(hm, 0, target, q0)
    lim = hm.limits[0]
    axes = [np.linspace(lo, hi, 41) for lo, hi in lim]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    best = np.inf
    for x in grid:
        q = q0.copy()
        q[hm.joint_slices[0]] = x
        best = min(best, float(np.linalg.norm(hm.fingertip_pose(q, 0)[0] - target)))
    assert 0.0 < shortfall <= best + 1e-9
    assert best - shortfall < 0.003  # the grid's spacing over a 129 mm finger
    # the local IK's leftover can be far worse than the true shortfall
    assert numerical_solutions(hm, 0, target, q0).distance >= shortfall - 1e-9

"""HandModel: Pinocchio reproduces the report's sec. 7 closed forms; Jacobians vs finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from kinematics_testlib import BASE_POSITIONS, BASE_ROTATIONS, karlsruhe_closed_form, karlsruhe_hand

from dexlang.compiled.ir import FingerDef, HandDef, JointDef, Transform
from dexlang.errors import DexError
from dexlang.kinematics import HandModel


def test_karlsruhe_reproduces_sec7_closed_forms(karlsruhe_model: HandModel) -> None:
    rng = np.random.default_rng(7)
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, size=9)
        pos, rot = karlsruhe_model.fingertip_poses(q)
        for i in range(3):
            r_fb, a_fb = karlsruhe_closed_form(q[3 * i : 3 * i + 3])
            # Sec. 3.2: h r_f,h = h r_b,h + A_b,h b r_f,b(theta), A_f,h = A_b,h A_f,b(theta).
            np.testing.assert_allclose(
                pos[i], BASE_POSITIONS[i] + BASE_ROTATIONS[i] @ r_fb, rtol=0, atol=1e-12
            )
            np.testing.assert_allclose(rot[i], BASE_ROTATIONS[i] @ a_fb, rtol=0, atol=1e-12)
            p1, r1 = karlsruhe_model.fingertip_pose(q, i)
            np.testing.assert_allclose(p1, pos[i], atol=1e-15)
            np.testing.assert_allclose(r1, rot[i], atol=1e-15)


def test_model_bookkeeping(karlsruhe_model: HandModel) -> None:
    hm = karlsruhe_model
    assert hm.finger_names == ("f1", "f2", "f3")
    assert hm.nq == 9 and hm.jno == (3, 3, 3)
    assert hm.joint_slices == (slice(0, 3), slice(3, 6), slice(6, 9))
    assert hm.joint_names[1] == ("f2_j1", "f2_j2", "f2_j3")
    assert hm.limits[0].shape == (3, 2) and hm.torque_limits[2].shape == (3, 2)
    np.testing.assert_allclose(hm.tip_radius, 0.01)
    np.testing.assert_allclose(hm.reach, 0.020 + 0.055 + 0.054 + 0.010)
    # One model, fingers as branches from the universe frame C_h.
    for ids in hm.joint_ids:
        assert hm.model.parents[ids[0]] == 0


def test_point_jacobian_matches_finite_differences(karlsruhe_model: HandModel) -> None:
    hm = karlsruhe_model
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(10):
        q = rng.uniform(-1.2, 1.2, size=9)
        for i in range(3):
            pos, rot = hm.fingertip_pose(q, i)
            offset = rng.normal(size=3) * 0.01  # a body point of the fingertip, in C_f
            point = pos + rot @ offset
            jac = hm.point_jacobian(q, i, point)
            assert jac.shape == (6, 3)
            for k in range(3):
                dq = np.zeros(9)
                dq[hm.joint_slices[i].start + k] = h
                pp, rp = hm.fingertip_pose(q + dq, i)
                pm, rm = hm.fingertip_pose(q - dq, i)
                v = ((pp + rp @ offset) - (pm + rm @ offset)) / (2 * h)
                wskew = (rp - rm) / (2 * h) @ rot.T
                w = np.array([wskew[2, 1], wskew[0, 2], wskew[1, 0]])
                np.testing.assert_allclose(jac[:3, k], v, atol=1e-9)
                np.testing.assert_allclose(jac[3:, k], w, atol=1e-8)


def test_batched_point_jacobians_equal_single(karlsruhe_model: HandModel) -> None:
    hm = karlsruhe_model
    q = np.linspace(-0.5, 0.7, 9)
    pos, _ = hm.fingertip_poses(q)
    many = hm.point_jacobians(q, [0, 1, 2], pos)
    for i in range(3):
        np.testing.assert_allclose(many[i], hm.point_jacobian(q, i, pos[i]), atol=1e-15)


def test_unaligned_axis_and_limits() -> None:
    axis = np.array([1.0, 1.0, 0.0])
    joint = JointDef("j", Transform.identity(), axis, (-1.0, 1.0), (-2.0, 2.0))
    finger = FingerDef("f", Transform.identity(), (joint,), Transform(np.array([0.1, 0, 0]), np.eye(3)), 0.01)
    hm = HandModel.from_def(HandDef("h", (finger,)))
    pos, _ = hm.fingertip_pose(np.array([np.pi / 2]), 0)
    a = axis / np.linalg.norm(axis)
    # Rotating e_x by 90 deg about (1,1,0)/sqrt2: a (a.x) + (a x x).
    expected = 0.1 * (a * a[0] + np.cross(a, [1.0, 0, 0]))
    np.testing.assert_allclose(pos, expected, atol=1e-15)
    np.testing.assert_allclose(hm.limits[0], [[-1.0, 1.0]])
    np.testing.assert_allclose(hm.torque_limits[0], [[-2.0, 2.0]])


def test_bad_definitions_are_reported() -> None:
    good = karlsruhe_hand()
    finger = FingerDef("empty", Transform.identity(), (), Transform.identity(), 0.01)
    with pytest.raises(DexError, match="no joints"):
        HandModel.from_def(HandDef("h", (finger,)))
    j = good.fingers[0].joints[0]
    bad_limits = JointDef("j", j.origin, j.axis, (1.0, -1.0), j.torque_limits)
    f = FingerDef("f", Transform.identity(), (bad_limits,), Transform.identity(), 0.01)
    with pytest.raises(DexError, match="limits"):
        HandModel.from_def(HandDef("h", (f,)))
    with pytest.raises(DexError, match="not found"):
        HandModel.from_def(
            HandDef("h", good.fingers, urdf="/nonexistent/hand.urdf", urdf_tip_frames=("a", "b", "c"))
        )

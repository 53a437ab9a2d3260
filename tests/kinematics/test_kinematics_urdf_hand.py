"""The shipped four-finger URDF hand: generated file, Pinocchio URDF model, grasp end to end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from kinematics_testlib import MM, contact, screw_path, sphere_object

from dexlang.compiled.ir import FingerDef, GraspDef, HandDef, Transform
from dexlang.errors import DexError
from dexlang.kinematics import HandModel, RollingIntegrator, initial_state
from dexlang.kinematics.inverse_kinematics import karlsruhe_chain
from dexlang.kinematics.urdf_hand import (
    FOUR_FINGER_NAMES,
    FOUR_FINGER_TIP_FRAMES,
    FOUR_FINGER_TIP_RADIUS,
    four_finger_hand_urdf,
    main,
)

URDF_DIR = Path(__file__).resolve().parents[2] / "stdlib" / "hands" / "urdf"
URDF = URDF_DIR / "four_finger_hand.urdf"


def four_finger_def(
    urdf: str = "four_finger_hand.urdf", frames: tuple[str, ...] = FOUR_FINGER_TIP_FRAMES
) -> HandDef:
    fingers = tuple(
        FingerDef(n, Transform.identity(), (), Transform.identity(), FOUR_FINGER_TIP_RADIUS)
        for n in FOUR_FINGER_NAMES
    )
    return HandDef("four_finger", fingers, urdf=urdf, urdf_tip_frames=frames)


@pytest.fixture(scope="module")
def hand() -> HandModel:
    return HandModel.from_def(four_finger_def(), base_dir=URDF_DIR)


def test_shipped_urdf_is_the_generated_one(tmp_path: Path) -> None:
    assert URDF.read_text(encoding="utf-8") == four_finger_hand_urdf()
    out = tmp_path / "h.urdf"
    assert main([str(out)]) == 0 and out.read_text(encoding="utf-8") == four_finger_hand_urdf()
    assert main([]) == 2


def test_urdf_model_structure(hand: HandModel) -> None:
    assert hand.finger_names == FOUR_FINGER_NAMES and hand.nq == 12 and hand.jno == (3, 3, 3, 3)
    assert hand.joint_names[0] == ("index_abduction", "index_proximal", "index_distal")
    np.testing.assert_allclose(hand.limits[2], [[-0.4, 0.4], [-0.6, 1.6], [0.0, 1.8]])
    np.testing.assert_allclose(hand.torque_limits[3], [[-1.2, 1.2], [-1.2, 1.2], [-0.8, 0.8]])
    assert all(karlsruhe_chain(hand, i) is None for i in range(4))  # numerical IK path
    pos, rot = hand.fingertip_poses(np.zeros(12))
    for k in range(4):
        az = np.radians(45 + 90 * k)
        np.testing.assert_allclose(pos[k], [0.04 * np.cos(az), 0.04 * np.sin(az), -0.130], atol=1e-12)
        np.testing.assert_allclose(rot[k][:, 0], [0, 0, -1], atol=1e-12)  # dome toward the finger's direction
        np.testing.assert_allclose(rot[k].T @ rot[k], np.eye(3), atol=1e-12)
    # Flexing curls the finger toward the palm axis.
    q = np.zeros(12)
    q[1] = 0.3
    assert np.hypot(*hand.fingertip_pose(q, 0)[0][:2]) < 0.04


def test_urdf_jacobian_matches_finite_differences(hand: HandModel) -> None:
    q = np.array([0.1, 0.4, 0.7] * 4)
    h = 1e-6
    for i in range(4):
        pos, _ = hand.fingertip_pose(q, i)
        jac = hand.point_jacobian(q, i, pos)
        for k in range(3):
            dq = np.zeros(12)
            dq[3 * i + k] = h
            v = (hand.fingertip_pose(q + dq, i)[0] - hand.fingertip_pose(q - dq, i)[0]) / (2 * h)
            np.testing.assert_allclose(jac[:3, k], v, atol=1e-9)


def test_unknown_tip_frame_is_reported() -> None:
    with pytest.raises(DexError, match="no link 'index_tipp'"):
        HandModel.from_def(four_finger_def(str(URDF), ("index_tipp",) + FOUR_FINGER_TIP_FRAMES[1:]))


def ball_grasp(fingers: tuple[str, ...] = FOUR_FINGER_NAMES) -> GraspDef:
    return GraspDef(
        "ball",
        tuple(contact(n, "sphere", (np.radians(45 + 90 * FOUR_FINGER_NAMES.index(n)), 0.0)) for n in fingers),
    )


@pytest.mark.parametrize("fingers", [FOUR_FINGER_NAMES, ("index", "ring", "thumb")], ids=["four", "three"])
def test_urdf_hand_plans_a_grasp_end_to_end(hand: HandModel, fingers: tuple[str, ...]) -> None:
    obj = sphere_object(25 * MM, np.array([0.0, 0.0, -0.115]))
    grasp = ball_grasp(fingers)
    s0 = initial_state(hand, obj, (obj.pose.position, obj.pose.rotation), grasp)
    np.testing.assert_allclose(s0.gap, 0.0, atol=1e-12)
    np.testing.assert_allclose(s0.tip_normals, -s0.normals, atol=1e-12)
    integ = RollingIntegrator(hand, obj, grasp)
    path = screw_path(obj, [1.0, 0.5, 0.0], np.radians(10.0), -0.004, duration=1.0)
    run = integ.run(s0, path, np.linspace(0.0, 1.0, 101))
    assert run.max_gap < 1e-9 and run.max_mismatch < 1e-9
    assert run.closest_joint_limit.margin > 0
    assert np.ptp(run.q, axis=0).max() > 0.01
    steps = run.to_steps_json()
    assert len(steps[0]["joints"]) == 4 and len(steps[-1]["contacts"]) == len(fingers)

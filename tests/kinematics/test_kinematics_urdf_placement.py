"""A URDF hand placed by the program: the root link moved and turned in ``C_h``, fingertip
frames moved and turned in their links, torque limits replaced per joint.  The placed model is
checked against the URDF read by Pinocchio alone with the placement applied here, against the
URDF's own fixed tip links, and through the visuals the preview draws."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from dexlang.compiled.ir import HandDef
from dexlang.errors import DexError
from dexlang.kinematics import HandModel
from dexlang.kinematics.urdf_hand import FOUR_FINGER_NAMES
from dexlang.preview.skeleton import load_urdf_visuals
from dexlang.resources import stdlib_dir
from dexlang.semantics import check_path

ROOT = Path(__file__).resolve().parents[2]
UPRIGHT = ROOT / "programs" / "hands" / "upright_hand.urdf"
FOUR = stdlib_dir() / "hands" / "urdf" / "four_finger_hand.urdf"


def hand_of(tmp_path: Path, text: str) -> HandDef:
    """The hand a ``.dex`` text defines (checked as a file in ``tmp_path``)."""
    path = tmp_path / "hand.dex"
    path.write_text(text)
    analysis = check_path(path, compile_mode=False)
    analysis.raise_errors()
    (hand,) = analysis.defs.hands.values()
    return hand


def raw_frame(model: pin.Model, data: pin.Data, q: np.ndarray, frame: str) -> pin.SE3:
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    return data.oMf[model.getFrameId(frame)]


UPRIGHT_HAND = f"""
hand up from urdf "{UPRIGHT}" {{
  root at (5, -3, -20) mm rotation 180 deg about (1, 0, 0)
  finger index tip_frame "index_distal_link" radius 8 mm offset (0, 0, 40) mm rotation -90 deg about (0, 1, 0)
  finger thumb tip_frame "thumb_distal_link" offset (1, 2, 40) mm radius 7 mm
  joint index_proximal {{ torque [-0.3, 0.4] N*m }}
}}
"""


@pytest.fixture(scope="module")
def upright(tmp_path_factory: pytest.TempPathFactory) -> HandModel:
    return HandModel.from_def(hand_of(tmp_path_factory.mktemp("upright"), UPRIGHT_HAND))


def test_the_placed_fingertips_are_the_urdfs_moved_by_the_placement(upright: HandModel) -> None:
    raw = pin.buildModelFromUrdf(str(UPRIGHT))
    data = raw.createData()
    root = pin.SE3(pin.utils.rpyToMatrix(math.pi, 0.0, 0.0), np.array([0.005, -0.003, -0.020]))
    tips = {
        "index": pin.SE3(pin.utils.rpyToMatrix(0.0, -math.pi / 2, 0.0), np.array([0.0, 0.0, 0.040])),
        "thumb": pin.SE3(np.eye(3), np.array([0.001, 0.002, 0.040])),
    }
    for _ in range(20):
        q_raw = pin.randomConfiguration(raw)  # the placed model has the URDF's joints, in its order
        pos, rot = upright.fingertip_poses(q_raw)
        for i, finger in enumerate(upright.finger_names):
            expected = root * raw_frame(raw, data, q_raw, f"{finger}_distal_link") * tips[finger]
            np.testing.assert_allclose(pos[i], expected.translation, atol=1e-14)
            np.testing.assert_allclose(rot[i], expected.rotation, atol=1e-14)
    # at the zero pose the fingers hang down from the palm's face, 45 mm below C_h
    assert upright.nq == 9  # the middle finger's joints too, though no finger of this hand uses them
    pos, rot = upright.fingertip_poses(np.zeros(upright.nq))
    np.testing.assert_allclose(pos[0], [0.005, -0.003 - 0.035, -0.145], atol=1e-14)
    np.testing.assert_allclose(rot[0][:, 0], [0.0, 0.0, -1.0], atol=1e-14)  # index: the dome down


def test_the_placed_jacobian_is_the_derivative_of_the_placed_tips(upright: HandModel) -> None:
    q = np.array([0.1, 0.4, 0.7, 0.3, -0.2, 0.5, -0.2, 0.3, 0.9])
    for i in range(upright.fno):
        pos, _ = upright.fingertip_pose(q, i)
        jac = upright.point_jacobian(q, i, pos)
        for k in range(3):
            dq = np.zeros(upright.nq)
            dq[upright.joint_slices[i].start + k] = 1e-6
            v = (upright.fingertip_pose(q + dq, i)[0] - upright.fingertip_pose(q - dq, i)[0]) / 2e-6
            np.testing.assert_allclose(jac[:3, k], v, atol=1e-9)


def test_torque_limits_are_the_urdfs_effort_unless_the_program_gives_them(upright: HandModel) -> None:
    np.testing.assert_array_equal(upright.torque_limits[0], [[-1.5, 1.5], [-0.3, 0.4], [-1.0, 1.0]])
    np.testing.assert_array_equal(upright.torque_limits[1], [[-1.5, 1.5], [-1.5, 1.5], [-1.0, 1.0]])
    effort = np.asarray(upright.model.effortLimit)
    assert effort[upright.model.idx_vs[upright.model.getJointId("index_proximal")]] == 0.4
    assert upright.sources["index.index_proximal.torque"] == "program hand.dex:6"
    np.testing.assert_array_equal(upright.tip_radius, [0.008, 0.007])


def test_the_urdf_visuals_follow_the_root(upright: HandModel) -> None:
    """The preview draws the URDF's visuals where the placed model has its links: the palm
    disc (centred 12.5 mm above the root link's origin in the URDF) hangs below C_h."""
    visuals, problems = load_urdf_visuals(upright.model, str(UPRIGHT))
    assert problems == []
    palm = next(v for v in visuals if v.name.startswith("palm_link"))
    assert palm.joint_id == 0
    np.testing.assert_allclose(palm.placement[:3, 3], [0.005, -0.003, -0.0325], atol=1e-15)
    np.testing.assert_allclose(palm.placement[:3, 2], [0.0, 0.0, -1.0], atol=1e-15)


def test_an_offset_and_rotation_in_the_distal_link_is_the_urdfs_tip_link(tmp_path: Path) -> None:
    """The shipped four-finger URDF puts ``<finger>_tip`` 40 mm along the distal link, turned
    -90 deg about y; the same frame written in the program gives the same hand."""
    fingers = "\n".join(
        f'  finger {n} tip_frame "{n}_distal" radius 8 mm offset (0, 0, 40) mm rotation -90 deg about (0, 1, 0)'
        for n in FOUR_FINGER_NAMES
    )
    placed = HandModel.from_def(hand_of(tmp_path, f'hand h from urdf "{FOUR}" {{\n{fingers}\n}}\n'))
    fingers = "\n".join(f'  finger {n} tip_frame "{n}_tip" radius 8 mm' for n in FOUR_FINGER_NAMES)
    shipped = HandModel.from_def(hand_of(tmp_path, f'hand h from urdf "{FOUR}" {{\n{fingers}\n}}\n'))
    rng = np.random.default_rng(11)
    for _ in range(20):
        q = rng.uniform(shipped.lower, shipped.upper)
        for a, b in zip(placed.fingertip_poses(q), shipped.fingertip_poses(q), strict=True):
            np.testing.assert_allclose(a, b, atol=1e-15)
    np.testing.assert_allclose(placed.reach, shipped.reach, atol=1e-15)
    assert shipped.sources["index.tip"] == "urdf line 94 (link 'index_tip')"
    assert shipped.sources["root"] == "default (the URDF's root link 'palm' is the hand frame)"


def test_a_hand_definition_with_torque_limits_for_a_joint_of_no_finger_is_refused(tmp_path: Path) -> None:
    hand = hand_of(
        tmp_path, f'hand h from urdf "{FOUR}" {{ finger index tip_frame "index_tip" radius 8 mm }}\n'
    )
    stray = HandDef(
        hand.name,
        hand.fingers,
        urdf=hand.urdf,
        urdf_tip_frames=hand.urdf_tip_frames,
        urdf_torque={"thumb_proximal": (-1.0, 1.0)},
    )
    with pytest.raises(
        DexError, match="torque limits for 'thumb_proximal', which is not a joint of any finger"
    ):
        HandModel.from_def(stray)
    assert HandModel.from_def(hand).sources["index.index_distal.torque"] == "urdf line 66 (effort)"

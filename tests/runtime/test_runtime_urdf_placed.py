"""A URDF hand whose fingers point along +z, planned with its root turned over so that they
hang down (``programs/urdf_upright_hand.dex``): the plan's fingertip frames are the raw URDF
model's, moved by the program's root placement and tip offsets (computed here from the URDF
with Pinocchio alone), the contact forces balance the object's load, the joint torques are
``tau = J^T f`` (J by finite differences of that independent model), and the thumb's
overridden torque limit is a binding constraint of the grip (report sec. 6.2: the torque rows
of ``H lambda >= g``) which the URDF's own limit is not."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from dexlang.compiler import compile_source
from dexlang.plan import plan_to_json
from dexlang.runtime import plan_program

ROOT = Path(__file__).resolve().parents[2]
PROGRAM = ROOT / "programs" / "urdf_upright_hand.dex"
URDF = ROOT / "programs" / "hands" / "upright_hand.urdf"
FINGERS = ("index", "middle", "thumb")
#: The program's placement: the root link 20 mm below C_h, turned 180 deg about x; C_f 40 mm
#: along each distal link's z axis, turned -90 deg about y (x, the dome, along the link).
ROOT_PLACEMENT = pin.SE3(pin.utils.rpyToMatrix(math.pi, 0.0, 0.0), np.array([0.0, 0.0, -0.020]))
TIP = pin.SE3(pin.utils.rpyToMatrix(0.0, -math.pi / 2, 0.0), np.array([0.0, 0.0, 0.040]))
THUMB_LIMIT = 0.2  # N·m, the program's torque limit of thumb_proximal (the URDF says 1.5)


class RawHand:
    """The URDF read by Pinocchio alone, placed by the program's numbers written out above."""

    def __init__(self) -> None:
        self.model = pin.buildModelFromUrdf(str(URDF))
        self.data = self.model.createData()

    def q(self, joints: list[list[float]]) -> np.ndarray:
        """The model's configuration from a plan step's joints (per finger, base first)."""
        q = np.zeros(self.model.nq)
        for finger, angles in zip(FINGERS, joints, strict=True):
            for name, angle in zip(("abduction", "proximal", "distal"), angles, strict=True):
                q[self.model.idx_qs[self.model.getJointId(f"{finger}_{name}")]] = angle
        return q

    def link(self, q: np.ndarray, finger: str) -> pin.SE3:
        """The distal link of ``finger`` in C_h."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return ROOT_PLACEMENT * self.data.oMf[self.model.getFrameId(f"{finger}_distal_link")]

    def jacobian(self, q: np.ndarray, finger: str, point: np.ndarray) -> np.ndarray:
        """(3, 3) d point / d (abduction, proximal, distal) of the distal-link point now at
        ``point`` (C_h), by central differences."""
        local = self.link(q, finger).actInv(point)
        columns = []
        for name in ("abduction", "proximal", "distal"):
            k = self.model.idx_qs[self.model.getJointId(f"{finger}_{name}")]
            dq = np.zeros_like(q)
            dq[k] = 1e-6
            columns.append(
                (self.link(q + dq, finger).act(local) - self.link(q - dq, finger).act(local)) / 2e-6
            )
        return np.column_stack(columns)


@pytest.fixture(scope="module")
def raw() -> RawHand:
    return RawHand()


@pytest.fixture(scope="module")
def plan() -> dict:
    return plan_of(PROGRAM.read_text())


def plan_of(text: str) -> dict:
    """The plan (JSON form) of the program text (compiled as if it were the shipped file)."""
    planned = plan_program(compile_source(text, str(PROGRAM)))
    assert planned.ok, planned.error.render() if planned.error else planned.status
    return plan_to_json(planned)


def test_the_fingertip_frames_are_the_turned_over_urdf_models(plan: dict, raw: RawHand) -> None:
    assert len(plan["steps"]) == 201
    for step in plan["steps"]:
        q = raw.q(step["joints"])
        for finger, tip in zip(FINGERS, step["fingertips"], strict=True):
            expected = raw.link(q, finger) * TIP
            np.testing.assert_allclose(tip["position"], expected.translation, atol=1e-12)
            np.testing.assert_allclose(tip["rotation"], expected.rotation, atol=1e-12)
            # the fingers hang down from the palm, whose finger face is 45 mm below C_h
            assert tip["position"][2] < -0.045 - 0.050
        # each dome faces the ball: C_f's x axis points from the tip centre towards the contact
        for contact in step["contacts"]:
            tip = step["fingertips"][FINGERS.index(contact["finger"])]
            towards = np.subtract(contact["point"], tip["position"])
            assert np.dot(np.array(tip["rotation"])[:, 0], towards) > 0


def test_the_contact_forces_balance_the_load(plan: dict) -> None:
    for step in plan["steps"]:
        centre = np.array(step["object_pose"]["position"])
        forces = np.array([c["force"] for c in step["contacts"]])
        points = np.array([c["point"] for c in step["contacts"]])
        wrench = np.array(step["external_wrench"])
        np.testing.assert_allclose(forces.sum(axis=0) + wrench[:3], 0.0, atol=1e-9)
        np.testing.assert_allclose(
            np.cross(points - centre, forces).sum(axis=0) + wrench[3:], 0.0, atol=1e-10
        )
        assert wrench[2] == pytest.approx(-0.060 * 9.81)  # the ball's weight, 60 g


def test_the_joint_torques_are_the_jacobian_transpose_of_the_contact_forces(plan: dict, raw: RawHand) -> None:
    for step in plan["steps"][::5]:
        q = raw.q(step["joints"])
        for contact in step["contacts"]:
            finger = contact["finger"]
            jac = raw.jacobian(q, finger, np.array(contact["point"]))
            torques = step["joint_torques"][FINGERS.index(finger)]
            np.testing.assert_allclose(torques, jac.T @ np.array(contact["force"]), atol=1e-7)


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _thumb_slack(step: dict, raw: RawHand) -> tuple[float, float]:
    """The thumb's proximal torque (N·m) and its limit row's distance from the grasp force in
    newtons, as the margin measures every row of sec. 6.2's ``H lambda >= g``: the row
    ``tau_max - J_k^T f_thumb >= 0`` over the internal forces only, i.e. divided by the length
    of its normal projected on the null space of the grip matrix ``G`` (sec. 4.3)."""
    centre = np.array(step["object_pose"]["position"])
    points = [np.array(c["point"]) for c in step["contacts"]]
    grip = np.vstack([np.hstack([np.eye(3)] * len(points)), np.hstack([_skew(p - centre) for p in points])])
    internal = np.eye(grip.shape[1]) - np.linalg.pinv(grip) @ grip
    k = next(i for i, c in enumerate(step["contacts"]) if c["finger"] == "thumb")
    jac = raw.jacobian(raw.q(step["joints"]), "thumb", points[k])
    normal = np.zeros(grip.shape[1])
    normal[3 * k : 3 * k + 3] = jac[:, 1]
    tau = float(step["joint_torques"][2][1])
    return tau, (THUMB_LIMIT - tau) / float(np.linalg.norm(internal @ normal))


def test_the_overridden_thumb_limit_binds(plan: dict, raw: RawHand) -> None:
    assert plan["hand"]["torque_limits"][2] == [[-1.5, 1.5], [-THUMB_LIMIT, THUMB_LIMIT], [-1.0, 1.0]]
    assert plan["hand"]["torque_limits"][0] == [[-1.5, 1.5], [-1.5, 1.5], [-1.0, 1.0]]  # the URDF's
    named = 0
    for step in plan["steps"]:
        tau, slack = _thumb_slack(step, raw)
        assert tau <= THUMB_LIMIT
        # the limit row is one of the rows at the margin (the LP's optimum is where several meet)
        assert slack == pytest.approx(step["margin"], rel=1e-6)
        named += step["binding"] == {"finger": "thumb", "row": 10, "row_name": "tau_max j2", "vertex": 0}
    assert named >= 10  # and the plan names it as the binding row at many steps


def test_with_the_urdfs_limit_the_thumb_would_need_more_torque(plan: dict, raw: RawHand) -> None:
    text = PROGRAM.read_text()
    line = next(x for x in text.splitlines() if x.strip().startswith("joint thumb_proximal"))
    free = plan_of(text.replace(line, ""))
    assert free["hand"]["torque_limits"][2][1] == [-1.5, 1.5]
    assert free["hand"]["sources"]["thumb.thumb_proximal.torque"] == "urdf line 211 (effort)"
    taus = [step["joint_torques"][2][1] for step in free["steps"]]
    assert max(taus) > 0.23 > THUMB_LIMIT  # the grip the URDF's limit allows loads the thumb more
    least = min(s["margin"] for s in plan["steps"])
    assert min(s["margin"] for s in free["steps"]) > 1.5 * least  # and holds the ball more safely


def test_the_plan_says_where_the_hands_values_came_from(plan: dict) -> None:
    sources = plan["hand"]["sources"]
    assert sources["urdf"] == str(URDF)
    assert sources["root"] == "program urdf_upright_hand.dex:10"
    assert (
        sources["index.tip"] == "program urdf_upright_hand.dex:12 (in link 'index_distal_link', urdf line 85)"
    )
    assert sources["thumb.tip_radius"] == "program urdf_upright_hand.dex:14"
    assert sources["thumb.thumb_proximal.torque"] == "program urdf_upright_hand.dex:15"
    assert sources["thumb.thumb_distal.torque"] == "urdf line 234 (effort)"
    assert sources["middle.middle_abduction.limits"] == "urdf line 110"
    joints = [j for f in plan["hand"]["fingers"] for j in f["joints"]]
    assert set(sources) == {"urdf", "root"} | {f"{f}.{k}" for f in FINGERS for k in ("tip", "tip_radius")} | {
        f"{f}.{j}.{k}" for f, j in ((j.split("_")[0], j) for j in joints) for k in ("limits", "torque")
    }

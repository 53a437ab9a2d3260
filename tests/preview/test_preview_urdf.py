"""A URDF hand in the preview: its visual geometry is drawn and follows the joints."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import viser.transforms as vtf

from dexlang.preview.cli import plan_for_preview
from dexlang.preview.server import start_preview
from dexlang.preview.skeleton import load_urdf_visuals

pytestmark = pytest.mark.slow


PROGRAM = """
use hands.urdf.four_finger

object ball {
  sphere radius 25 mm
  mass 40 g
  at (0, 0, -115) mm
}

grasp all4 {
  contact index on sphere(45 deg, 0 deg) model PF mu 0.5 fmax 10 N
  contact middle on sphere(135 deg, 0 deg) model PF mu 0.5 fmax 10 N
  contact ring on sphere(225 deg, 0 deg) model PF mu 0.5 fmax 10 N
  contact thumb on sphere(315 deg, 0 deg) model PF mu 0.5 fmax 10 N
}

task main() {
  grasp all4
  FREE_MOVE rotate 10 deg about (1, 0, 0) through (0, 0, -120) mm over 0.5 s step 0.05 s force weight
}

run main()
"""


def test_urdf_visuals_are_drawn_and_follow_the_joints(tmp_path: Path) -> None:
    source = tmp_path / "urdf_ball.dex"
    source.write_text(PROGRAM)
    plan, program, hand = plan_for_preview(source, "lp")
    assert plan.status == "ok"
    visuals, problems = load_urdf_visuals(hand.model, program.hand.urdf)
    assert problems == []
    assert {v.name for v in visuals} >= {"palm_0", "index_distal_0", "thumb_proximal_0"}
    preview = start_preview(plan, program, hand, port=0)
    try:
        names = preview.node_names()
        assert "/hand/visual/index_distal_0" in names and "/hand/visual/palm_0" in names
        last = preview.step_count - 1
        preview.set_step(last)
        distal = next(v for v in visuals if v.name == "index_distal_0")
        q = preview.scene.skeleton.configuration(plan.step(last).joints)
        data = hand.model.createData()
        pin.forwardKinematics(hand.model, data, q)
        expected = data.oMi[distal.joint_id].homogeneous @ distal.placement
        wxyz, position = preview.node_pose("/hand/visual/index_distal_0")
        assert np.allclose(position, expected[:3, 3], atol=1e-9)
        assert np.allclose(vtf.SO3(wxyz).as_matrix(), expected[:3, :3], atol=1e-9)
    finally:
        preview.stop()

"""Pre-flight checks of a grasp (``dexlang.runtime.preflight``): fingertips inside each other."""

from __future__ import annotations

from pathlib import Path

import pytest

from dexlang.compiler import compile_file
from dexlang.errors import PhysicsError
from dexlang.kinematics import HandModel, initial_state
from dexlang.runtime.preflight import check_fingertips_apart

ROOT = Path(__file__).resolve().parents[2]
TABLE = ROOT / "programs" / "table_approach.dex"
F2 = "contact f2 on -y(-12 mm, 0 mm)"


@pytest.mark.parametrize("f2_x_mm", [-12.0, -8.01, -7.99, 0.0, 12.0])
def test_fingertips_overlap_exactly_when_their_centres_are_closer_than_their_radii(tmp_path, f2_x_mm):
    """f2 and f3 on the box's -y face at x = f2_x_mm and 12 mm: the fingertip centres lie a tip
    radius (10 mm) off the face, |12 - x| mm apart, and overlap by 20 mm - |12 - x| mm."""
    path = tmp_path / "table.dex"
    path.write_text(TABLE.read_text().replace(F2, F2.replace("-12 mm", f"{f2_x_mm:g} mm")))
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "moves.dex").write_text((TABLE.parent / "lib" / "moves.dex").read_text())
    program = compile_file(path)
    hand = HandModel.from_def(program.hand, TABLE.parent)
    grasp = program.grasps["pinch"]
    state = initial_state(hand, program.object, program.object.pose, grasp)
    radius = 0.010
    assert list(hand.tip_radius) == [radius] * 3
    overlap = 2 * radius - abs(0.012 - f2_x_mm / 1000)
    if overlap <= 0:
        check_fingertips_apart(hand, state, grasp)
        return
    with pytest.raises(PhysicsError) as caught:
        check_fingertips_apart(hand, state, grasp)
    err = caught.value
    assert err.message == "the fingertips of 'f2' and 'f3' start inside each other with this grasp"
    assert err.data["fingers"] == "f2, f3" and err.span == grasp.contacts[2].span
    assert float(err.data["overlap"]) == pytest.approx(overlap, abs=1e-9)

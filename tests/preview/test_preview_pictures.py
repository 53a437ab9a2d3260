"""What the preview draws, server side, against the plan file's numbers: force arrows from the
contact outward, the hole's error (declared vs real), the insertion-reaction and guard charts,
the move dropdown following the scrubber, and the key to the scene's colours."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import viser.transforms as vtf
from msgspec.structs import replace

from dexlang.preview.plots import guard_spec, insertion_spec
from dexlang.preview.server import HOLE_LEGEND, LEGEND, PreviewServer

Plan = tuple[Any, Any, Any]


@pytest.mark.slow
@pytest.mark.parametrize("step", [0, 362, 512])
def test_force_arrows_leave_the_contact_outward_inside_its_cone(
    preview: PreviewServer, peg_json: dict[str, Any], step: int
) -> None:
    preview.set_step(step)
    scale = preview.scene.scales.force
    for contact in peg_json["steps"][step]["contacts"]:
        finger = contact["finger"]
        p, f, f_p = (np.asarray(contact[k]) for k in ("point", "force", "force_manipulation"))
        total = preview.scene.node(f"/forces/{finger}/total").points[0]
        manipulation = preview.scene.node(f"/forces/{finger}/manipulation").points[0]
        grasp = preview.scene.node(f"/forces/{finger}/grasp").points[0]
        np.testing.assert_allclose(total, [p, p - scale * f], atol=1e-6)  # float32 on the wire
        np.testing.assert_allclose(manipulation, [p, p - scale * f_p], atol=1e-6)
        np.testing.assert_allclose(grasp, [p - scale * f_p, p - scale * f], atol=1e-6)
        # outward: away from the object, along the outward normal; inside the cone it holds
        direction = (total[1] - total[0]) / np.linalg.norm(total[1] - total[0])
        normal = np.asarray(contact["normal"])
        assert direction @ normal > np.cos(np.arctan(contact["mu"]))


@pytest.mark.slow
def test_force_arrows_are_as_thick_as_the_links(preview: PreviewServer) -> None:
    link = preview.scene.scales.link_radius
    for finger in preview.view.contacts:
        arrow = preview.scene.node(f"/forces/{finger}/grasp")
        assert arrow.shaft_radius == pytest.approx(0.7 * link) and arrow.head_radius > 2 * arrow.shaft_radius
        assert preview.scene.node(f"/hand/{finger}/tip").opacity < 0.5  # see-through: the arrows show


@pytest.mark.slow
def test_the_hole_error_shows_where_the_program_believes_the_hole_is(
    preview: PreviewServer, peg_json: dict[str, Any]
) -> None:
    (hole,) = [p for p in peg_json["environment"] if p["kind"] == "hole"]
    # the program declares hole1 at (0, 0, -220) mm; insert(-2 mm, -1 deg) puts the real one
    # +2 mm along x and tilted +1 deg about y (the peg's error, report sec. 7)
    assert hole["declared_pose"]["position"] == pytest.approx([0.0, 0.0, -0.22])
    assert hole["pose"]["position"] == pytest.approx([0.002, 0.0, -0.22])
    wxyz, position = preview.node_pose("/hole_error/hole1/declared")
    np.testing.assert_allclose(position, hole["declared_pose"]["position"], atol=1e-12)
    np.testing.assert_allclose(vtf.SO3(wxyz).as_matrix(), np.eye(3), atol=1e-12)
    outline = preview.scene.node("/hole_error/hole1/declared").points
    assert outline.shape[1:] == (2, 3) and len(outline) > 12  # the block's edges and rims
    assert np.abs(outline[..., :2]).max() == pytest.approx(0.04)  # the block's half size, 40 mm
    real, declared = (
        np.diff(preview.scene.node(f"/hole_error/hole1/{name}").points[0].astype(float), axis=0)[0]
        for name in ("axis", "declared_axis")
    )
    tilt = np.rad2deg(np.arctan2(np.linalg.norm(np.cross(real, declared)), real @ declared))
    assert tilt == pytest.approx(1.0, abs=1e-4)
    label = preview.scene.node("/labels/hole1").text
    assert label == "hole1: real (red) vs declared (blue), error x -0.002 m, phi_y -0.01745 rad"
    assert preview.timeline.legend.content == LEGEND + "  \n" + HOLE_LEGEND


def test_the_insertion_chart_is_the_reaction_against_the_force_area(peg_plan: Plan, peg_json) -> None:
    spec = insertion_spec(peg_plan[0])
    assert spec is not None and spec.scales == ("N", "N·m")
    assert spec.labels[:3] == ("F_x", "F_x min (force area)", "F_x max (force area)")
    insert = peg_json["moves"][2]
    area = insert["force_area"]
    for k, component in ((0, 0), (3, 2), (6, 4)):
        values, lo, hi = spec.values[k], spec.values[k + 1], spec.values[k + 2]
        rows = [j for j, s in enumerate(peg_json["steps"]) if s["insertion"]]
        assert np.isnan(values[: insert["first_step"]]).all()
        assert np.isfinite(values[rows]).all() and not spec.is_dashed(k) and spec.is_dashed(k + 1)
        assert (lo[rows] == area["lo"][component]).all() and (hi[rows] == area["hi"][component]).all()
        assert (lo[rows] - 1e-9 <= values[rows]).all() and (values[rows] <= hi[rows] + 1e-9).all()
    # F_z is the hole pushing the peg up: the simulator's reaction, moved to the object's origin
    last = rows[-1]
    assert spec.values[3][last] == pytest.approx(peg_json["steps"][last]["insertion"]["fz"], rel=0.03)


def test_the_guard_chart_is_each_sensor_against_its_threshold(peg_plan: Plan, peg_json) -> None:
    spec = guard_spec(peg_plan[0])
    assert spec is not None and spec.labels == ("1: object.fz", "1: > 0.2 N")
    guard = peg_json["moves"][1]
    values, threshold = spec.values
    inside = slice(guard["first_step"], guard["last_step"] + 1)
    assert np.isnan(values[: guard["first_step"]]).all() and np.isnan(values[guard["last_step"] + 1 :]).all()
    assert (threshold[inside] == 0.2).all() and spec.is_dashed(1)
    assert values[guard["last_step"]] == pytest.approx(0.2, abs=1e-6)  # it fired on its threshold
    assert (values[inside][:-1] < 0.2).all()


def test_a_plan_without_an_insertion_or_a_guard_has_no_such_chart(peg_plan: Plan) -> None:
    from dexlang.compiler import compile_file
    from dexlang.runtime import plan_program

    from .conftest import ROOT

    table = plan_program(compile_file(ROOT / "tests" / "runtime" / "programs" / "guarded_table.dex"))
    assert insertion_spec(table) is None and guard_spec(table) is not None
    free_only = replace(peg_plan[0], moves=peg_plan[0].moves[:1])
    assert guard_spec(free_only) is None


def test_the_move_dropdown_follows_the_scrubber(preview: PreviewServer) -> None:
    view = preview.view
    guard = view.moves[1]
    middle = (guard.first_step + guard.last_step) // 2
    preview.set_step(middle)
    assert preview.timeline.jump.value == view.move_label(1)
    assert preview.step == middle  # following is not jumping
    preview.timeline.slider.value = view.moves[2].first_step + 3
    assert preview.timeline.jump.value == view.move_label(2) and preview.step == view.moves[2].first_step + 3
    preview.timeline.jump.value = view.move_label(0)  # choosing a move still jumps to its start
    assert preview.step == 0 and preview.timeline.slider.value == 0

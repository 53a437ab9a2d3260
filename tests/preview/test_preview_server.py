"""The preview on the real plan of programs/peg_in_hole.dex, server side (no browser)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from msgspec.structs import replace

from dexlang.errors import DexError
from dexlang.plan import PlanFormatError, read_plan
from dexlang.preview.plan_view import PlanView
from dexlang.preview.plots import plot_specs
from dexlang.preview.server import PreviewServer
from dexlang.runtime.fig8 import Fig8

Plan = tuple[Any, Any, Any]


def test_plan_view_reads_the_real_plan(peg_plan: Plan, peg_json: dict[str, Any]) -> None:
    plan, _program, hand = peg_plan
    view = PlanView.from_plan(plan)
    n = len(peg_json["steps"])
    assert view.step_count == n > 10
    assert view.finger_names == tuple(hand.finger_names)
    assert view.object_positions.shape == (n, 3)
    assert np.all(np.diff(view.times) >= 0.0)
    assert set(view.contacts) == {c["finger"] for s in peg_json["steps"] for c in s["contacts"]}
    for track in view.contacts.values():
        rows = track.present
        assert np.allclose(np.linalg.norm(track.normal[rows], axis=1), 1.0)
        assert np.allclose(np.einsum("ij,ij->i", track.tangential[rows], track.normal[rows]), 0.0, atol=1e-9)
        assert np.allclose(np.einsum("ij,ij->i", track.tangent_x[rows], track.normal[rows]), 0.0, atol=1e-9)
        split = track.force_manipulation[rows] + track.force_grasp[rows]
        assert np.allclose(split, track.force[rows], atol=1e-6)
    # one reader: the view of the plan read back from its file is the same, array for array
    again = PlanView.from_plan(read_plan(peg_json))
    for name in ("times", "object_positions", "tip_positions", "external", "margins", "lambdas"):
        np.testing.assert_array_equal(getattr(again, name), getattr(view, name), err_msg=name)
    np.testing.assert_array_equal(again.contacts["f2"].force, view.contacts["f2"].force)


def test_plan_files_of_other_major_versions_and_empty_plans_are_refused(peg_plan: Plan, peg_json) -> None:
    with pytest.raises(PlanFormatError, match=r"found 'dexlang\.plan/2'"):
        read_plan(dict(peg_json, format="dexlang.plan/2"))
    empty = dict(peg_json, steps=[], error={"message": "pose out of reach"})
    with pytest.raises(DexError, match=r"nothing to preview: the plan has no steps \(pose out of reach\)"):
        PlanView.from_plan(read_plan(empty))


def test_status_text_names_the_move_kind_and_its_events_in_move_time(peg_plan: Plan) -> None:
    view = PlanView.from_plan(peg_plan[0])
    kinds = {m.kind for m in view.moves}
    assert {"FREE_MOVE", "GUARDED_MOVE", "COMPLIANT_MOVE"} <= kinds
    for move in view.moves:
        assert move.kind in view.status_text(move.first_step)
        for event in move.events:
            assert f"- {event.kind} {event.t - move.t_start:.3f} s into the move" in view.status_text(
                move.last_step
            )
    guard = view.moves[1]
    assert "- guard_fired 1.306 s into the move: guard 'object.fz > 200 mN' fired" in view.status_text(
        guard.last_step
    )


@pytest.mark.slow
def test_the_status_gives_the_plans_verdict_and_what_an_infeasible_step_breaks(peg_plan: Plan) -> None:
    """The preview says what ``dex run`` says (issue 9): ok for the sec. 7 plan; for the same task
    with slippery fingertips, infeasible with the plan's counts, and at each infeasible step the
    constraints it breaks and by how much, as the plan records them."""
    from dexlang.compiler import compile_file
    from dexlang.runtime import plan_program

    from .conftest import ROOT

    ok = PlanView.from_plan(peg_plan[0])
    assert ok.status_text(0).startswith("`FREE_MOVE`  \nplan **ok**: every step within every limit")
    assert "infeasible" not in ok.status_text(ok.step_count - 1)
    plan = plan_program(compile_file(str(ROOT / "tests" / "native" / "run" / "slippery_peg.dex")), "lp")
    assert plan.status == "infeasible" and plan.verdict is not None
    view = PlanView.from_plan(plan)
    verdict = plan.verdict
    expected = (
        f"plan **infeasible**: {verdict.infeasible_steps} of {verdict.total_steps} steps break a limit, "
        f"the worst step {verdict.worst_step} (margin {verdict.worst_margin:.4g} N)"
    )
    feasible = plan.column("feasible")
    bad, good = int(np.flatnonzero(~feasible)[0]), int(np.flatnonzero(feasible)[0])
    assert expected in view.status_text(good) and expected in view.status_text(bad)
    assert "this step is infeasible" not in view.status_text(good)
    step = plan.step(bad)
    assert step.violations
    for v in step.violations:
        assert f"{v.finger} {v.constraint} by {v.excess:.4g} {v.unit}" in view.status_text(bad)


@pytest.mark.slow
def test_scene_has_hand_links_contacts_object_and_environment(preview: PreviewServer, peg_plan: Plan) -> None:
    names = set(preview.node_names())
    hand = peg_plan[2]
    for i, finger in enumerate(hand.finger_names):
        for k in range(1, hand.jno[i] + 1):
            assert f"/hand/{finger}/link{k}" in names
            assert f"/hand/{finger}/joint{k}" in names
        assert f"/hand/{finger}/tip" in names
    for finger in preview.view.contacts:
        assert {f"/contacts/{finger}/cone_true", f"/contacts/{finger}/cone_linear"} <= names
        assert {f"/forces/{finger}/manipulation", f"/forces/{finger}/grasp"} <= names
    assert {"/hand/palm", "/object", "/object/shape", "/path/object", "/wrench/force"} <= names
    for part in peg_plan[0].environment:
        assert f"/environment/{part['name']}" in names


@pytest.mark.slow
def test_set_step_moves_fingers_and_object_as_planned(
    preview: PreviewServer, peg_json: dict[str, Any]
) -> None:
    plan = peg_json
    last = preview.step_count - 1
    finger = preview.view.finger_names[0]
    preview.set_step(0)
    first_tip = preview.node_pose(f"/hand/{finger}/tip")[1]
    first_link = preview.node_pose(f"/hand/{finger}/link2")
    preview.set_step(last)
    assert preview.step == last and preview.timeline.slider.value == last
    last_tip = preview.node_pose(f"/hand/{finger}/tip")[1]
    assert np.allclose(last_tip, plan["steps"][last]["fingertips"][0]["position"])
    assert np.linalg.norm(last_tip - first_tip) > 1e-4
    assert not np.allclose(preview.node_pose(f"/hand/{finger}/link2")[0], first_link[0])
    assert np.allclose(preview.node_pose("/object")[1], plan["steps"][last]["object_pose"]["position"])


def test_links_end_at_the_planned_fingertips(preview: PreviewServer, peg_json: dict[str, Any]) -> None:
    """The last link, drawn from Pinocchio FK of the plan's joints, ends at the plan's C_f."""
    plan = peg_json
    step = preview.step_count // 2
    preview.set_step(step)
    for link in preview.scene.skeleton.links:
        finger = preview.scene.skeleton.finger_names[link.finger]
        if link.index + 1 != len(preview.scene.skeleton.joint_ids[link.finger]):
            continue
        wxyz, position = preview.node_pose(f"/hand/{finger}/link{link.index + 1}")
        import viser.transforms as vtf

        end = position + vtf.SO3(wxyz).as_matrix() @ link.vector
        assert np.allclose(end, plan["steps"][step]["fingertips"][link.finger]["position"], atol=1e-6)


def test_jump_to_move_and_play(preview: PreviewServer) -> None:
    moves = preview.view.moves
    preview.timeline.jump.value = preview.view.move_label(len(moves) - 1)
    assert preview.step == moves[-1].first_step
    preview.set_step(0)
    preview.timeline.speed.value = 5.0
    preview.play()
    deadline = time.monotonic() + 5.0
    while preview.step == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    preview.pause()
    assert preview.step > 0
    assert not preview.playing


def test_display_options(preview: PreviewServer) -> None:
    finger = next(iter(preview.view.contacts))
    preview.set_step(preview.step_count // 2)
    preview.timeline.cones.value = "linearised"
    assert preview.scene.node(f"/contacts/{finger}/cone_linear").visible
    assert not preview.scene.node(f"/contacts/{finger}/cone_true").visible
    preview.timeline.cones.value = "true"
    preview.timeline.frames.value = True
    assert preview.scene.node("/frames/object").visible
    preview.timeline.frames.value = False
    preview.timeline.forces.value = False
    assert not preview.scene.node("/wrench/force").visible
    preview.timeline.forces.value = True


def test_fig8_and_plots_follow_the_plan(preview: PreviewServer, peg_plan: Plan) -> None:
    view = PlanView.from_plan(peg_plan[0])
    assert isinstance(preview.fig8, Fig8) and preview.fig8.columns == 2  # the one Fig. 8 drawing
    a, b = preview.fig8.image(0), preview.fig8.image(view.step_count - 1)
    assert a.ndim == 3 and a.shape[2] == 3 and a.std() > 5.0
    assert not np.array_equal(a, b)
    specs = plot_specs(view)
    titles = [s.title for s in specs]
    assert titles == [
        "normal forces",
        "margin d(lambda)",
        "lambda",
        "joint torques",
        "insertion reaction",
        "guards",
    ]
    torque = specs[3]
    assert len(torque.labels) == sum(peg_plan[2].jno)


@pytest.mark.slow
def test_record_writes_a_viser_recording(preview: PreviewServer, tmp_path: Path) -> None:
    out = preview.record(tmp_path / "peg.viser")
    data = out.read_bytes()
    assert len(data) > 10_000
    assert preview.step == preview.step_count - 1


@pytest.mark.slow
def test_update_swaps_the_plan(preview: PreviewServer, peg_plan: Plan) -> None:
    plan, program, hand = peg_plan
    first = plan.moves[0]
    block = plan.blocks[0]
    shorter = replace(
        plan,
        moves=[replace(first, last_step=4, events=[])],
        blocks=[replace(block, **{name: getattr(block, name)[:5] for name in _row_fields(block)})],
    )
    preview.update(shorter, program, hand)
    assert preview.step_count == 5 and preview.step == 4
    assert "/hand/palm" in preview.node_names()
    preview.update(plan, program, hand)
    assert preview.step_count == plan.step_count


def _row_fields(block: Any) -> list[str]:
    """The fields of a block that hold one row per step."""
    return [
        name
        for name in block.__struct_fields__
        if isinstance(getattr(block, name), np.ndarray) and len(getattr(block, name)) == len(block)
    ]


@pytest.mark.slow
def test_a_step_update_is_cheap(preview: PreviewServer) -> None:
    """Moving the whole scene (poses, arrows, colours in one atomic block) takes milliseconds."""
    n = preview.step_count
    start = time.perf_counter()
    for step in range(n):
        preview.scene.show_step(step)
    per_step = (time.perf_counter() - start) / n
    assert per_step < 0.02, f"{per_step * 1e3:.1f} ms per step"


def test_caption_names_the_move_phase_and_event(preview: PreviewServer) -> None:
    view = preview.view
    for move in view.moves:
        last = move.last_step
        if last < move.first_step:
            continue
        preview.set_step(last)
        caption = preview.scene.node("/labels/move").text
        assert caption.startswith(move.kind)
        events = [e for e in move.events if e.step <= last]
        if events:
            assert caption.endswith(events[-1].kind.replace("_", " "))
        if view.phases[last]:
            assert f" · {view.phases[last]}" in caption

"""The checker: independent errors together, imports, runs, tasks, ranges, specs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dexlang.compiled.ir import BoolOp, Comparison, HoleBlock, TablePlane
from dexlang.compiler import compile_source
from dexlang.errors import SourceErrors
from dexlang.semantics import check_file, check_source

BASE = """use hands.karlsruhe
object peg { cylinder radius 9 mm length 120 mm mass 50 g at (0, 0, -160) mm }
environment {
  table bench at (0, 0, -300) mm normal (0, 0, 2) stiffness 20 N/mm mu 0.5
  hole hole1 at (0, 0, -260) mm axis (0, 0, 1) diameter 18.2 mm depth 40 mm
       chamfer 3 mm at 30 deg stiffness 50 N/mm mu 0.15
}
grasp g {
  contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N
  contact f2 on side(210 deg, 0 mm) model PF mu 0.4 fmax 5 N
  contact f3 on side(330 deg, 0 mm) model PF mu 0.4 fmax 5 N
}
"""


def errors(text: str, base_dir: Path | str = ".") -> list[str]:
    """The error messages of a program (empty if it checks clean)."""
    try:
        check_source(text, "t.dex", base_dir)
    except SourceErrors as exc:
        return [e.message for e in exc.errors]
    return []


def one_move(move: str) -> str:
    return BASE + f"task main() {{ grasp g\n {move}\n}}\nrun main()\n"


def test_base_is_clean() -> None:
    assert errors(BASE) == []


def test_independent_errors_are_all_reported_in_order() -> None:
    text = (
        BASE
        + """
const a = 5 mm + 2 s
grasp h { contact f9 on side(0 deg, 0 mm) model PF mu -1 fmax 5 N }
task main() { lfit() }
run main()
"""
    )
    found = errors(text)
    assert found == [
        "cannot add a length (mm) and a time (s)",
        "hand 'karlsruhe' has no finger 'f9'",
        "the friction coefficient mu must be positive, got -1",
        "unknown task 'lfit'",
    ]


def test_cyclic_import_names_the_cycle(tmp_path: Path) -> None:
    (tmp_path / "a.dex").write_text('use "b.dex"\n')
    (tmp_path / "b.dex").write_text('use "c.dex"\n')
    (tmp_path / "c.dex").write_text('use "a.dex"\n')
    with pytest.raises(SourceErrors) as info:
        check_file(tmp_path / "a.dex")
    (err,) = info.value.errors
    assert err.message.startswith("cyclic import: ")
    names = [Path(p).name for p in err.message.removeprefix("cyclic import: ").split(" -> ")]
    assert names == ["a.dex", "b.dex", "c.dex", "a.dex"]
    assert err.span.file.endswith("c.dex")


def test_diamond_import_loads_each_module_once(tmp_path: Path) -> None:
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "hand.dex").write_text("use hands.karlsruhe\n")
    (tmp_path / "lib" / "a.dex").write_text('use "hand.dex"\nconst a = 1 mm\n')
    (tmp_path / "lib" / "b.dex").write_text('use "hand.dex"\nuse hands.karlsruhe\nconst b = 2 mm\n')
    (tmp_path / "main.dex").write_text('use "lib/a.dex"\nuse "lib/b.dex"\nconst c = a + b\n')
    check_file(tmp_path / "main.dex")


def test_missing_import_file(tmp_path: Path) -> None:
    assert errors('use "nope.dex"\n', tmp_path)[0].startswith("no file 'nope.dex'")


def test_run_rules(tmp_path: Path) -> None:
    (tmp_path / "lib.dex").write_text("task t() { }\nrun t()\n")
    found = errors(BASE + 'use "lib.dex"\ntask main() { grasp g }\nrun main()\nrun main()\n', tmp_path)
    assert found == ["'run' in an imported module", "a program has at most one 'run'"]


def test_library_checks_but_does_not_compile() -> None:
    assert errors(BASE + "task lift(h: mm) { FREE_MOVE translate (0, 0, h) over 1 s force weight }\n") == []
    with pytest.raises(SourceErrors, match="no 'run'"):
        compile_source(BASE, "lib.dex")


def test_a_running_program_needs_one_hand_and_one_object() -> None:
    text = "use hands.karlsruhe\ntask main() { }\nrun main()\n"
    assert errors(text) == ["a program that runs needs exactly one object; found 0"]


def test_unreached_task_is_checked_with_unknown_parameters() -> None:
    text = (
        BASE
        + """task lift(h: mm, t) {
  FREE_MOVE translate (0, 0, h) over t force weight
  FREE_MOVE translate (0, 0, 1) mm over -1 s force weight
  FREE_MOVE translate (0, 0, h) over 2 mm force weight
}
"""
    )
    assert errors(text) == [
        "the duration must be positive, got -1 s",
        "the duration must be a time (s), not a length (mm)",
    ]


def test_argument_units_and_arity() -> None:
    text = (
        BASE
        + """task lift(h: mm) { FREE_MOVE translate (0, 0, h) over 1 s force weight }
task main() { grasp g; lift(2 s); lift() }
run main()
"""
    )
    assert errors(text) == [
        "argument 'h' of 'lift' must be a length (mm), not a time (s)",
        "task 'lift' takes 1 argument, got 0",
    ]


def test_argument_values_reach_the_task_body() -> None:
    text = (
        BASE
        + """task lift(h) { FREE_MOVE translate (0, 0, h) over 1 s force weight }
task main() { grasp g; lift(2 s) }
run main()
"""
    )
    assert errors(text) == ["the translation must be a vector of lengths (mm), not a vector of times (s)"]


def test_move_before_grasp_through_calls() -> None:
    text = (
        BASE
        + """task lift() { FREE_MOVE translate (0, 0, 1) mm over 1 s force weight }
task main() { lift(); grasp g; lift() }
run main()
"""
    )
    assert errors(text) == ["FREE_MOVE before any grasp"]


def test_recursion_is_reported_once_per_cycle() -> None:
    text = BASE + "task a() { repeat 2 { a() } }\ntask main() { grasp g; a() }\nrun main()\n"
    assert errors(text) == ["recursive task call: a -> a"]


def test_repeat_count() -> None:
    assert errors(one_move("repeat 2.5 { }")) == ["the repeat count must be a whole number >= 1, got 2.5"]


def test_spec_shapes() -> None:
    assert errors(
        one_move("FREE_MOVE translate (0, 0, 1) mm over 1 s force weight until object.fz > 1 N")
    ) == ["a FREE_MOVE takes no sensor spec ('until ...')"]
    assert errors(one_move("COMPLIANT_MOVE translate (0, 0, 1) mm over 1 s force weight")) == [
        "a COMPLIANT_MOVE needs a stiffness spec"
    ]
    assert errors(
        one_move("COMPLIANT_MOVE translate (0, 0, 1) mm over 1 s force weight stiffness center (0, 0, 0) mm")
    ) == ["a stiffness spec needs 'lateral' and 'angular', or 'diagonal'"]


def test_time_law_checks() -> None:
    assert errors(one_move("FREE_MOVE translate (0, 0, 1) mm at 5 deg/s force weight")) == [
        "this motion needs a linear speed (mm/s)"
    ]
    assert errors(one_move("FREE_MOVE translate (0, 0, 1) mm over 1 s step 2 s force weight")) == [
        "the step 2 s is longer than the move (1 s)"
    ]
    assert errors(one_move("FREE_MOVE translate (0, 0, 1) mm at 5 N force weight")) == [
        "a speed must be a speed (mm/s) or an angular speed (deg/s), not a force (N)"
    ]
    assert errors(one_move("FREE_MOVE rotate 0 deg about (0, 0, 1) over 1 s force weight")) == [
        "this motion does not move the object (angle and distance are 0)"
    ]


def test_force_spec_checks() -> None:
    assert errors(one_move("FREE_MOVE translate (0, 0, 1) mm over 1 s force weight + weight")) == [
        "the weight is counted twice"
    ]
    assert errors(one_move("FREE_MOVE translate (0, 0, 1) mm over 1 s force box { fq 1 N }")) == [
        "a force box has no component 'fq'"
    ]
    assert errors(one_move("FREE_MOVE translate (0, 0, 1) mm over 1 s force box { mx 1 N }")) == [
        "mx must be a moment (N*mm), not a force (N)"
    ]
    assert errors(
        one_move("FREE_MOVE translate (0, 0, 1) mm over 1 s force spectrum(bench, x [-1, 1] mm)")
    ) == ["'bench' is a table, not a hole"]
    assert errors(
        one_move("FREE_MOVE translate (0, 0, 1) mm over 1 s force spectrum(hole1, x [-1, 1] deg, runs 0)")
    ) == [
        "the tolerance x must be an interval of lengths (mm), not a list of angles (deg)",
        "runs must be a whole number >= 1, got 0",
    ]


def test_sensor_checks() -> None:
    move = "GUARDED_MOVE translate (0, 0, 1) mm over 1 s force weight until "
    assert errors(one_move(move + "joint(f1, 4).torque > 1 N*m")) == ["finger 'f1' has 3 joints, not 4"]
    assert errors(one_move(move + "finger(f5).normal > 1 N")) == ["hand 'karlsruhe' has no finger 'f5'"]
    assert errors(one_move(move + "object.fw > 1 N")) == ["object sensors have no field 'fw'"]
    assert errors(one_move(move + "object.fz > 1 N timeout 0 s")) == ["the timeout must be positive, got 0 s"]


def test_stiffness_and_into_checks() -> None:
    move = (
        "COMPLIANT_MOVE translate (0, 0, -1) mm over 1 s force weight stiffness "
        "lateral 0.5 N/mm angular 200 N*mm/rad "
    )
    assert errors(one_move(move + "into bench")) == ["'bench' is a table, not a hole"]
    assert errors(one_move(move + "into hole1 error x 1 mm")) == [
        "the hole's error belongs to the hole, not to the move"
    ]
    assert errors(one_move(move + "into hol1")) == ["unknown hole 'hol1'"]
    assert errors(
        one_move(
            "COMPLIANT_MOVE translate (0, 0, -1) mm over 1 s force weight stiffness diagonal (1, 1, 1) N/mm"
        )
    ) == ["'diagonal' takes two vectors: translational and rotational"]


def test_hand_checks() -> None:
    text = """hand h {
  finger a {
    base at (0, 0, 0) mm rotation [[1, 0, 0], [0, 2, 0], [0, 0, 1]]
    joint j { axis (0, 0, 0) limits [90, -90] deg torque [-1, 1] N*m }
    link 10 mm
    tip hemisphere radius 0 mm
  }
  finger b { joint j { axis (0, 0, 1) limits [-1, 1] rad torque [-1, 1] N } }
}
"""
    assert errors(text) == [
        "the base rotation of 'a' is not a rotation matrix",
        "the axis of joint 'j' must not be zero",
        "the limits of joint 'j': the interval [90 deg, -90 deg] is not ordered",
        "the fingertip radius must be positive, got 0 mm",
        "finger 'b' needs exactly one 'base', found 0",
        "finger 'b' needs exactly one 'tip', found 0",
        "the torque limits of joint 'j' must be an interval of moments (N*mm), not a list of forces (N)",
    ]


def test_urdf_hand(tmp_path: Path) -> None:
    (tmp_path / "h.urdf").write_text(
        '<robot name="r"><link name="palm"/><link name="fftip"/><joint name="j" type="revolute">'
        '<parent link="palm"/><child link="fftip"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
        "</joint></robot>"
    )
    ok = 'hand r from urdf "h.urdf" { finger ff tip_frame "fftip" radius 8 mm }\n'
    path = tmp_path / "ok.dex"
    path.write_text(ok)
    check_file(path)
    path.write_text(ok.replace('"fftip"', '"ff_tip"'))
    with pytest.raises(SourceErrors) as info:
        check_file(path)
    (err,) = info.value.errors
    assert err.message == "the URDF has no link 'ff_tip'"
    assert err.hint == "did you mean 'fftip'?"
    path.write_text(
        ok.replace("{", "{ sensors contact_force\n") + "task t() { GUARDED_MOVE "
        "translate (0, 0, 1) mm over 1 s force none until joint(ff, 1).torque > 1 N*m }\n"
    )
    with pytest.raises(SourceErrors, match="hand 'r' cannot measure joint torque"):
        check_file(path)


def test_environment_is_resolved() -> None:
    program = compile_source(BASE + "task main() { grasp g }\nrun main()\n", "t.dex")
    bench, hole = program.environment
    assert isinstance(bench, TablePlane) and isinstance(hole, HoleBlock)
    np.testing.assert_allclose(bench.normal, [0, 0, 1])
    assert bench.stiffness == pytest.approx(20000.0)
    assert hole.diameter == pytest.approx(0.0182)
    assert hole.chamfer_width == pytest.approx(0.003)
    assert hole.chamfer_angle == pytest.approx(math.radians(30))
    np.testing.assert_allclose(hole.pose.position, [0, 0, -0.26])
    np.testing.assert_allclose(hole.pose.rotation, np.eye(3), atol=1e-12)


def test_tilted_hole_axis_is_the_pose_z() -> None:
    text = BASE.replace("axis (0, 0, 1)", "axis (1, 0, 1)") + "task main() { grasp g }\nrun main()\n"
    hole = compile_source(text, "t.dex").environment[1]
    np.testing.assert_allclose(hole.pose.rotation[:, 2], np.array([1, 0, 1]) / math.sqrt(2))
    np.testing.assert_allclose(hole.pose.rotation.T @ hole.pose.rotation, np.eye(3), atol=1e-12)


def test_sensor_spec_is_typed() -> None:
    text = one_move(
        "GUARDED_MOVE translate (0, 0, -1) mm over 1 s force weight until "
        "object.fz > 200 mN or (finger(f2).normal >= 2 N and "
        "joint(f3, 2).torque < -0.3 N*m) timeout 1 s"
    )
    (move,) = compile_source(text, "t.dex").moves
    cond = move.spec.sensor.condition
    assert isinstance(cond, BoolOp) and cond.op == "or"
    first, second = cond.operands
    assert isinstance(first, Comparison)
    assert (first.sensor.kind, first.sensor.field, first.op) == ("object_wrench", "fz", ">")
    assert first.threshold == pytest.approx(0.2) and first.text == "object.fz > 200 mN"
    finger, joint = second.operands
    assert (finger.sensor.kind, finger.sensor.finger, finger.sensor.field) == (
        "contact_force",
        "f2",
        "normal",
    )
    assert (joint.sensor.kind, joint.sensor.finger, joint.sensor.joint) == ("joint_torque", "f3", 1)
    assert joint.threshold == pytest.approx(-0.3)
    assert move.spec.sensor.timeout == 1.0 and not move.spec.sensor.accept_miss


def test_stiffness_spec_is_typed() -> None:
    text = one_move(
        "COMPLIANT_MOVE translate (0, 0, -1) mm over 1 s force weight stiffness "
        "lateral 0.5 N/mm angular 200 N*mm/rad center (0, 0, -60) mm "
        "into hole1"
    )
    (move,) = compile_source(text, "t.dex").moves
    k = move.spec.stiffness
    assert (k.lateral, k.angular) == pytest.approx((500.0, 0.2))
    np.testing.assert_allclose(k.center, [0, 0, -0.06])
    np.testing.assert_allclose(k.diagonal, [500, 500, 500, 0.2, 0.2, 0.2])
    assert move.spec.hole == "hole1"
    diag = one_move(
        "COMPLIANT_MOVE translate (0, 0, -1) mm over 1 s force weight stiffness "
        "diagonal (1, 2, 3) N/mm, (4, 5, 6) N*mm/rad"
    )
    (move,) = compile_source(diag, "t.dex").moves
    np.testing.assert_allclose(move.spec.stiffness.diagonal, [1000, 2000, 3000, 4e-3, 5e-3, 6e-3])
    # Whitney's K_theta is the stiffness about the simulator's tilt axis, y (not x)
    assert (move.spec.stiffness.lateral, move.spec.stiffness.angular) == pytest.approx((1000.0, 5e-3))


def test_a_hole_s_error_is_declared_on_the_hole() -> None:
    def hole_with(error: str) -> str:
        return BASE.replace("stiffness 50 N/mm mu 0.15", f"stiffness 50 N/mm mu 0.15 {error}")

    text = hole_with("error x 2 mm, phi_y 1 deg, z -1 mm") + "run main()\ntask main() { grasp g }\n"
    program = compile_source(text, "t.dex")
    (hole,) = [p for p in program.environment if p.name == "hole1"]
    assert hole.error == pytest.approx({"x": 0.002, "phi_y": math.radians(1), "z": -0.001})
    assert errors(hole_with("error x 1 deg")) == ["the error x must be a length (mm), not an angle (deg)"]
    assert errors(hole_with("error y 1 mm")) == ["a hole's error has no component 'y'"]
    assert errors(hole_with("error x 1 mm, x 2 mm")) == ["'x' is given twice"]


def test_guards_that_could_never_hold_or_fire_are_errors() -> None:
    guarded = "GUARDED_MOVE translate (0, 0, -1) mm over 1 s force weight until "
    assert errors(one_move(guarded + "finger(f1).normal > 5 N")) == [
        "this guard can never hold: finger.normal of contact 'f1' (PF, fmax 5 N) stays within [0 N, 5 N]"
    ]
    assert errors(one_move(guarded + "finger(f1).normal > 4.9 N")) == []
    assert errors(one_move(guarded + "finger(f1).magnitude > 5.4 N")) == [
        "this guard can never hold: finger.magnitude of contact 'f1' (PF, fmax 5 N) stays within [0 N, 5.38516 N]"
    ]
    assert errors(one_move(guarded + "joint(f1, 2).torque > 1.5 N*m")) == [
        "this guard can never hold: joint.torque of joint 2 of finger 'f1' stays within [-1500 N*mm, 1500 N*mm]"
    ]
    assert errors(one_move(guarded + "object.fz > 1 N timeout 1.5 s")) == [
        "the timeout 1.5 s is longer than the motion (1 s): it could never fire"
    ]
    assert errors(one_move(guarded + "object.fz > 1 N timeout 1 s else continue")) == []
    (move,) = compile_source(one_move(guarded + "object.fz > 1 N else continue"), "t.dex").moves
    assert move.spec.sensor.accept_miss and move.spec.sensor.timeout is None


def test_contact_models_come_from_the_registry() -> None:
    assert errors(
        BASE.replace("model PF mu 0.4 fmax 5 N\n  contact f2", "model PG mu 0.4 fmax 5 N\n  contact f2")
    ) == ["unknown contact model 'PG'"]


def test_contacts_are_resolved() -> None:
    text = (
        BASE
        + """grasp soft {
  contact f1 on top(1 mm, 2 mm) model SF mu 0.4 mu_n 2 mm fmax 5 N
  contact f2 on side(-30 deg, 10 mm) model P fmax 3 N
}
task main() { grasp soft }
run main()
"""
    )
    program = compile_source(text, "t.dex")
    c1, c2 = program.grasps["soft"].contacts
    assert (c1.surface, c1.model, c1.mu, c1.mu_n, c1.f_max) == ("top", "SF", 0.4, 0.002, 5.0)
    assert c1.params == pytest.approx((0.001, 0.002))
    assert (c2.model, c2.mu, c2.mu_n) == ("P", 0.0, 0.0)
    assert c2.params == pytest.approx((math.radians(-30), 0.01))

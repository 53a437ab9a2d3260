"""The compiler: expansion order and call stacks, chained trajectories, time laws, force
areas (box corners and hull), the JSON form."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dexlang.compiled.ir import CompliantSpec, MoveKind, Program
from dexlang.compiler import compile_file, compile_source, force_area

ROOT = Path(__file__).resolve().parents[2]

BASE = """use hands.karlsruhe
object peg { cylinder radius 9 mm length 120 mm mass 50 g at (0, 0, -160) mm
             rotation 90 deg about (1, 0, 0) }
environment { hole hole1 at (0, 0, -260) mm diameter 18.2 mm depth 40 mm
              stiffness 50 N/mm mu 0.15 }
grasp g {
  contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N
  contact f2 on side(210 deg, 0 mm) model PF mu 0.4 fmax 5 N
}
"""


def program(body: str, extra: str = "") -> Program:
    return compile_source(BASE + extra + f"task main() {{\n grasp g\n{body}\n}}\nrun main()\n", "t.dex")


def start_pose(move) -> tuple[np.ndarray, np.ndarray]:
    return move.trajectory.positions[0], move.trajectory.rotations[0]


def end_pose(move) -> tuple[np.ndarray, np.ndarray]:
    return move.trajectory.positions[-1], move.trajectory.rotations[-1]


def test_first_move_starts_at_the_declared_pose() -> None:
    p = program("FREE_MOVE translate (0, 0, -10) mm over 1 s force weight")
    position, rotation = start_pose(p.moves[0])
    np.testing.assert_allclose(position, p.object.pose.position, atol=1e-12)
    np.testing.assert_allclose(rotation, p.object.pose.rotation, atol=1e-12)
    np.testing.assert_allclose(
        p.object.pose.rotation, Rotation.from_euler("x", 90, degrees=True).as_matrix(), atol=1e-12
    )


def test_moves_chain_each_from_the_end_of_the_previous() -> None:
    p = program("""
 FREE_MOVE translate (0, 0, -10) mm in hand over 1 s force weight
 FREE_MOVE rotate 30 deg about (0, 0, 1) through (0, 0, 0) mm in object over 1 s force weight
 FREE_MOVE screw axis (1, 0, 0) through (0, 5, 0) mm angle 20 deg distance 3 mm in hand
           over 1 s force weight
 FREE_MOVE translate (5, 0, 0) mm in object at 10 mm/s force weight
""")
    assert len(p.moves) == 4
    for before, after in zip(p.moves, p.moves[1:]):
        np.testing.assert_allclose(start_pose(after)[0], end_pose(before)[0], atol=1e-12)
        np.testing.assert_allclose(start_pose(after)[1], end_pose(before)[1], atol=1e-12)
    # The nominal end poses, computed independently.
    start = p.object.pose
    p1 = start.position + np.array([0, 0, -0.01])
    np.testing.assert_allclose(end_pose(p.moves[0])[0], p1, atol=1e-12)
    r2 = start.rotation @ Rotation.from_euler("z", 30, degrees=True).as_matrix()
    np.testing.assert_allclose(end_pose(p.moves[1])[1], r2, atol=1e-9)
    np.testing.assert_allclose(end_pose(p.moves[1])[0], p1, atol=1e-12)  # axis through origin
    r4 = end_pose(p.moves[2])[1]
    np.testing.assert_allclose(
        end_pose(p.moves[3])[0], end_pose(p.moves[2])[0] + r4 @ [0.005, 0, 0], atol=1e-12
    )


def test_expansion_order_call_stacks_and_repeat() -> None:
    extra = """task down(d: mm) { FREE_MOVE translate (0, 0, -d) over 1 s force weight }
task twice() { repeat 2 { down(1 mm) } }
"""
    p = program(" down(2 mm)\n twice()\n repeat 3 { twice() }", extra)
    assert len(p.moves) == 1 + 2 + 6
    assert p.moves[0].call_stack == ("main", "down")
    assert p.moves[1].call_stack == ("main", "twice", "down")
    assert [m.index for m in p.moves] == list(range(9))
    assert all(m.grasp == "g" for m in p.moves)
    total = p.moves[-1].trajectory.positions[-1] - p.object.pose.position
    np.testing.assert_allclose(total, [0, 0, -0.010], atol=1e-12)
    assert p.moves[0].span.line == BASE.count("\n") + 1


def test_time_laws() -> None:
    p = program("""
 FREE_MOVE translate (0, 0, -20) mm over 2 s quintic step 10 ms force weight
 FREE_MOVE translate (0, 0, -20) mm at 10 mm/s linear step 1 mm force weight
 FREE_MOVE rotate 30 deg about (0, 0, 1) at 15 deg/s trapezoidal step 0.5 deg force weight
""")
    a, b, c = (m.motion.time_law for m in p.moves)
    assert (a.duration, a.profile, a.dt) == (2.0, "quintic", 0.01)
    assert len(p.moves[0].trajectory.times) == 201
    assert (b.duration, b.profile) == (pytest.approx(2.0), "linear")
    assert b.dt == pytest.approx(0.1)  # 20 steps of 1 mm
    assert c.profile == "trapezoidal"
    assert c.duration == pytest.approx(2.0 / 0.75)  # peak speed 15 deg/s
    assert c.dt == pytest.approx(c.duration / 60)  # 60 steps of 0.5 deg


def test_default_time_law() -> None:
    (move,) = program("FREE_MOVE translate (0, 0, -1) mm over 1 s force none").moves
    assert (move.motion.time_law.profile, move.motion.time_law.dt) == ("quintic", 0.01)
    assert move.motion.frame == "hand"
    assert not move.force.weight and move.force.area is None
    np.testing.assert_allclose(move.force.constant, np.zeros(6))


def test_motion_specs() -> None:
    p = program("""
 FREE_MOVE translate (0, 3, -4) mm over 1 s force weight
 FREE_MOVE screw axis (0, 0, 2) through (1, 2, 3) mm angle 90 deg distance 5 mm in object
           over 1 s force weight
""")
    t, s = (m.motion for m in p.moves)
    assert (t.kind, t.angle, t.distance) == ("translate", 0.0, pytest.approx(0.005))
    np.testing.assert_allclose(t.direction, [0, 0.6, -0.8])
    assert (s.kind, s.frame) == ("screw", "object")
    np.testing.assert_allclose(s.direction, [0, 0, 1])
    np.testing.assert_allclose(s.point, [0.001, 0.002, 0.003])
    assert (s.angle, s.distance) == pytest.approx((math.pi / 2, 0.005))


def test_force_area_of_sec7_box_has_8_vertices_and_a_hull() -> None:
    (move,) = program(
        "COMPLIANT_MOVE translate (0, 0, -1) mm over 1 s force weight + box { "
        "fx [0, 550] mN  fz [0, 320] mN  my [-33000, 0] mN*mm } stiffness "
        "lateral 0.5 N/mm angular 200 N*mm/rad"
    ).moves
    area = move.force.area
    assert move.force.weight
    assert area.axes == (0, 2, 4)
    assert area.vertices.shape == (8, 6)
    np.testing.assert_allclose(area.lo, [0, 0, 0, 0, -0.033, 0])
    np.testing.assert_allclose(area.hi, [0.55, 0, 0.32, 0, 0, 0])
    assert {tuple(v) for v in area.vertices[:, [0, 2, 4]]} == {
        (fx, fz, my) for fx in (0, 0.55) for fz in (0, 0.32) for my in (-0.033, 0)
    }
    eq = area.hull_equations
    assert eq.shape[1] == 4
    inside = np.array([0.2, 0.1, -0.01])
    assert np.all(eq[:, :3] @ inside + eq[:, 3] <= 1e-12)
    outside = np.array([0.6, 0.1, -0.01])
    assert np.any(eq[:, :3] @ outside + eq[:, 3] > 0)


def test_full_six_d_force_area_has_64_vertices() -> None:
    area = force_area(np.array([0, -1, 0, -1, -2, -3.0]), np.array([1, 1, 2, 1, 0, 3.0]))
    assert area.vertices.shape == (64, 6)
    assert area.axes == (0, 1, 2, 3, 4, 5)
    assert area.hull_equations.shape[1] == 7
    assert len(np.unique(area.vertices, axis=0)) == 64


def test_degenerate_force_areas() -> None:
    one = force_area(np.array([0, 0, 0, 0, 0, 0.0]), np.array([1, 0, 0, 0, 0, 0.0]))
    assert one.vertices.shape == (2, 6) and one.hull_equations is None
    point = force_area(np.full(6, 0.5), np.full(6, 0.5))
    assert point.vertices.shape == (1, 6) and point.axes == ()


def test_boxes_add_and_wrench_is_constant() -> None:
    (move,) = program(
        "FREE_MOVE translate (0, 0, -1) mm over 1 s force box { fx [0, 1] N } + "
        "box { fx [1, 2] N fz 3 N } + wrench((0, 0, 1) N, (0, 2, 0) N*mm)"
    ).moves
    np.testing.assert_allclose(move.force.area.lo[[0, 2]], [1, 3])
    np.testing.assert_allclose(move.force.area.hi[[0, 2]], [3, 3])
    np.testing.assert_allclose(move.force.constant, [0, 0, 1, 0, 0.002, 0])


def test_spectrum_reference() -> None:
    (move,) = program(
        "COMPLIANT_MOVE translate (0, 0, -1) mm over 1 s force weight + "
        "spectrum(hole1, x [-5, 5] mm, z [-3, 3] mm, phi_y [-7, 7] deg) "
        "stiffness lateral 0.5 N/mm angular 200 N*mm/rad into hole1"
    ).moves
    spec = move.force.spectrum
    assert (spec.hole, spec.runs) == ("hole1", 27)
    assert spec.tolerances["x"] == pytest.approx((-0.005, 0.005))
    assert spec.tolerances["phi_y"] == pytest.approx((-math.radians(7), math.radians(7)))
    assert isinstance(move.spec, CompliantSpec) and move.spec.hole == "hole1"


def test_peg_in_hole_program() -> None:
    p = compile_file(ROOT / "programs" / "peg_in_hole.dex")
    assert [m.kind for m in p.moves] == [MoveKind.FREE, MoveKind.GUARDED, MoveKind.COMPLIANT]
    assert p.hand.name == "karlsruhe" and p.object.name == "peg"
    assert [m.call_stack for m in p.moves] == [("main", "approach"), ("main", "touch"), ("main", "insert")]
    compliant = p.moves[2]
    assert compliant.force.area is None and compliant.force.spectrum.runs == 27
    assert compliant.spec.hole == "hole1"
    (hole,) = [e for e in p.environment if e.name == "hole1"]
    assert hole.error == pytest.approx({"x": -0.002, "phi_y": -math.radians(1)})
    np.testing.assert_allclose(compliant.spec.stiffness.center, [0, 0, -0.06])
    np.testing.assert_allclose(p.moves[0].trajectory.positions[0], p.object.pose.position)


def test_json_form_round_trips() -> None:
    p = compile_file(ROOT / "programs" / "peg_in_hole.dex")
    data = json.loads(json.dumps(p.to_json()))
    assert data["format"] == "dexlang.compiled/1" and data["units"] == "SI"
    assert data["moves"][2]["kind"] == "COMPLIANT_MOVE"
    assert data["moves"][2]["spec"]["hole"] == "hole1" and "sources" not in data
    assert data["moves"][2]["force"]["spectrum"]["tolerances"]["x"] == pytest.approx([-0.005, 0.0])
    assert data["hand"]["fingers"][0]["tip_radius"] == pytest.approx(0.01)

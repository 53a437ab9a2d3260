"""The executor's physics invariants over whole plans, and the three moves' semantics.

Every check is computed from the written plan (dexlang.plan/1) with independent code: force
and moment balance of the object, friction cones and force limits, tau = J^T f against a
finite-difference Jacobian of the Pinocchio hand model, fingertips on the object.
"""

from pathlib import Path

import numpy as np
import pytest

from dexlang.compiler import compile_file
from dexlang.kinematics import HandModel
from dexlang.plan import plan_to_json
from dexlang.runtime import plan_program

HERE = Path(__file__).parent / "programs"
ROOT = Path(__file__).resolve().parents[2]


_PLANS: dict[Path, tuple] = {}


def planned(path: Path) -> tuple:
    """(program, plan, plan JSON), planned once per test session."""
    if path not in _PLANS:
        program = compile_file(path)
        plan = plan_program(program)
        _PLANS[path] = (program, plan, plan_to_json(plan))
    return _PLANS[path]


@pytest.fixture(scope="module")
def peg():
    return planned(ROOT / "programs" / "peg_in_hole.dex")


@pytest.fixture(scope="module", params=sorted((ROOT / "programs").glob("*.dex")), ids=lambda p: p.name)
def any_program(request):
    """Every program in programs/, planned: the physics invariants hold for all of them."""
    program, plan, data = planned(request.param)
    assert plan.ok, plan.error.render()
    return program, plan, data


def _contact_arrays(step):
    forces = np.array([c["force"] for c in step["contacts"]])
    points = np.array([c["point"] for c in step["contacts"]])
    normals = np.array([c["normal"] for c in step["contacts"]])
    return forces, points, normals


@pytest.mark.slow
def test_peg_plan_completes_with_the_three_moves(peg):
    _, _plan, data = peg
    assert data["format"] == "dexlang.plan/1" and data["status"] == "ok"
    kinds = [m["kind"] for m in data["moves"]]
    assert kinds == ["FREE_MOVE", "GUARDED_MOVE", "COMPLIANT_MOVE"]
    guarded = data["moves"][1]
    assert [e["kind"] for e in guarded["events"]] == ["guard_fired"]
    phases = {s["phase"] for s in data["steps"][data["moves"][2]["first_step"] :]}
    assert {"chamfer", "one_point"} <= phases


@pytest.mark.slow
def test_object_is_in_equilibrium_at_every_step(any_program):
    _, _, data = any_program
    for step in data["steps"]:
        forces, points, normals = _contact_arrays(step)
        torsion = np.array([c["torque_normal"] for c in step["contacts"]])[:, None] * normals
        origin = np.array(step["object_pose"]["position"])
        wrench = np.array(step["external_wrench"])
        net_force = forces.sum(axis=0) + wrench[:3]
        net_moment = np.cross(points - origin, forces).sum(axis=0) + torsion.sum(axis=0) + wrench[3:]
        scale = max(1.0, np.abs(forces).max())
        assert np.abs(net_force).max() < 1e-9 * scale
        assert np.abs(net_moment).max() < 1e-9 * scale


@pytest.mark.slow
def test_every_contact_force_lies_in_its_friction_cone_and_under_fmax(any_program):
    _, _, data = any_program
    for step in data["steps"]:
        for c in step["contacts"]:
            f, n = np.array(c["force"]), np.array(c["normal"])
            f_n = -f @ n
            tangential = np.linalg.norm(f + f_n * n)
            assert f_n > 0
            assert tangential <= c["mu"] * f_n * (1 + 1e-9)
            assert f_n <= c["fmax"] * (1 + 1e-9)
            if c["model"] == "SF":  # the soft finger's torsion: |m_n| <= mu_n f_n
                assert abs(c["torque_normal"]) <= c["mu_n"] * f_n * (1 + 1e-9)


@pytest.mark.slow
def test_joint_torques_are_the_jacobian_transpose_of_the_contact_forces(any_program):
    program, _, data = any_program
    hand = HandModel.from_def(program.hand, ROOT / "programs")
    h = 1e-7
    for step in data["steps"][:: max(1, len(data["steps"]) // 12)]:
        q = np.concatenate(step["joints"])
        for c in step["contacts"]:
            i = hand.finger_names.index(c["finger"])  # joint torques are in hand-finger order
            origin, rot = hand.fingertip_pose(q, i)
            body_point = rot.T @ (np.array(c["point"]) - origin)  # fixed on the last link
            sl = hand.joint_slices[i]
            tau = []
            for j in range(sl.start, sl.stop):
                dq = np.zeros_like(q)
                dq[j] = h
                op, rp = hand.fingertip_pose(q + dq, i)
                om, rm = hand.fingertip_pose(q - dq, i)
                velocity = ((op + rp @ body_point) - (om + rm @ body_point)) / (2 * h)
                spin = (rp - rm) / (2 * h) @ rot.T  # [w]x of the last link
                omega = np.array([spin[2, 1], spin[0, 2], spin[1, 0]])
                torsion = c["torque_normal"] * np.array(c["normal"])  # SF: moment about the normal
                tau.append(velocity @ np.array(c["force"]) + omega @ torsion)
            np.testing.assert_allclose(step["joint_torques"][i], tau, atol=1e-7)


def test_torque_limits_hold(any_program):
    _, _, data = any_program
    limits = data["hand"]["torque_limits"]
    for step in data["steps"]:
        for tau, lim in zip(step["joint_torques"], limits, strict=True):
            if tau is None:  # a finger without contact exerts no contact force
                continue
            bounds = np.array(lim)
            assert np.all(np.array(tau) >= bounds[:, 0] - 1e-9) and np.all(
                np.array(tau) <= bounds[:, 1] + 1e-9
            )


@pytest.mark.slow
def test_fingertips_stay_on_the_object_with_antiparallel_normals(any_program):
    _, _, data = any_program
    radii = {f["name"]: f["tip_radius"] for f in data["hand"]["fingers"]}
    for step in data["steps"]:
        for c in step["contacts"]:
            radius = radii[c["finger"]]
            assert abs(c["gap"]) < 1e-6
            from_centre = np.array(c["point"]) - np.array(c["tip_center"])
            assert np.linalg.norm(from_centre) == pytest.approx(radius, abs=1e-9)
            # the fingertip's outward normal at the contact is minus the object's
            np.testing.assert_allclose(from_centre / radius, -np.array(c["normal"]), atol=1e-8)


def test_compliant_steps_carry_the_insertion_reaction(peg):
    """The external wrench of each compliant step is the weight plus the simulator's reaction,
    moved from the peg tip to the object centre (h = 60 mm) and rotated by the actual hole."""
    program, _, data = peg
    move = data["moves"][2]
    hole = next(p for p in data["environment"] if p["kind"] == "hole")
    hole_rot = np.array(hole["pose"]["rotation"])
    h = program.object.length / 2
    weight = np.array([0, 0, -program.object.mass * 9.81])
    for step in data["steps"][move["first_step"] : move["last_step"] + 1]:
        ins = step["insertion"]
        force = hole_rot @ [ins["fx"], 0.0, ins["fz"]]
        moment_c = ins["my"] - h * (np.cos(ins["tilt"]) * ins["fx"] - np.sin(ins["tilt"]) * ins["fz"])
        moment = hole_rot @ [0.0, moment_c, 0.0]
        com = np.array(step["object_pose"]["rotation"]) @ program.object.com
        expected = np.concatenate([force + weight, moment + np.cross(com, weight)])
        np.testing.assert_allclose(step["external_wrench"], expected, atol=1e-12)


def test_the_sec7_insertion_stays_inside_its_programmed_force_area(tmp_path):
    """The report's sec. 7 box (fx [0, 550] mN, fz [0, 320] mN, my [-33000, 0] mN*mm) holds
    what the simulated insertion actually exerts (object frame, without the weight)."""
    text = (ROOT / "programs" / "peg_in_hole.dex").read_text()
    variant = tmp_path / "peg_box.dex"
    variant.write_text(text.replace("  touch()\n  insert()", "  touch()\n  insert_box()"))
    program = compile_file(variant)
    plan = plan_program(program)
    assert plan.ok
    move = plan.moves[2]
    area = program.moves[2].force.area
    for k in range(move.first_step, move.last_step + 1):
        step = plan.step(k)
        rot = step.object_rotation
        wrench = step.external_wrench.copy()
        wrench[:3] -= np.array([0, 0, -program.object.mass * 9.81])
        local = np.concatenate([rot.T @ wrench[:3], rot.T @ wrench[3:]])
        assert np.all(local >= area.lo - 1e-9) and np.all(local <= area.hi + 1e-9), local


def test_force_split_adds_up_and_grasp_part_is_internal(any_program):
    _, _, data = any_program
    for step in data["steps"]:
        forces, points, _ = _contact_arrays(step)
        fp = np.array([c["force_manipulation"] for c in step["contacts"]])
        fh = np.array([c["force_grasp"] for c in step["contacts"]])
        np.testing.assert_allclose(fp + fh, forces, atol=1e-12)
        origin = np.array(step["object_pose"]["position"])
        wrench = np.array(step["external_wrench"])
        # the manipulation part alone balances the external wrench (report sec. 4.3: f_p = G* w)
        np.testing.assert_allclose(fp.sum(axis=0), -wrench[:3], atol=1e-9)
        np.testing.assert_allclose(fh.sum(axis=0), 0.0, atol=1e-9)
        if all(c["model"] != "SF" for c in step["contacts"]):  # SF parts also carry torsion
            np.testing.assert_allclose(np.cross(points - origin, fh).sum(axis=0), 0.0, atol=1e-9)
            np.testing.assert_allclose(np.cross(points - origin, fp).sum(axis=0), -wrench[3:], atol=1e-9)


def run(name: str):
    return plan_program(compile_file(HERE / name))


def test_guarded_approach_stops_at_the_analytic_contact_time():
    plan = run("guarded_table.dex")
    assert plan.ok
    (event,) = plan.moves[0].events
    assert event.kind == "guard_fired"
    # bottom meets table after 10 mm at 10 mm/s, plus 0.3 N / (20 N/mm) = 15 um
    analytic = 0.010 / 0.010 + (0.3 / 20000.0) / 0.010
    dt = 0.02
    assert abs(event.t - analytic) < dt
    assert abs(event.t - analytic) < 1e-6  # located inside the step, not only to within it


@pytest.mark.parametrize("table_z", [-200.0, -200.5, -200.013])
def test_guard_fires_where_it_first_holds_even_when_contact_starts_inside_a_step(tmp_path, table_z):
    """Contact starting inside a step puts a kink into the guard's margin; the firing instant
    is still the analytic one, and the condition strictly holds at the recorded step."""
    text = (HERE / "guarded_table.dex").read_text().replace("at (0, 0, -200) mm", f"at (0, 0, {table_z}) mm")
    variant = tmp_path / "table.dex"
    variant.write_text(text)
    plan = plan_program(compile_file(variant))
    (event,) = plan.moves[0].events
    gap = -0.190 - table_z * 1e-3  # ball bottom at -190 mm
    analytic = (gap + 0.3 / 20000.0) / 0.010
    assert event.t == pytest.approx(analytic, abs=1e-6)
    last = plan.step(-1)
    assert last.t == pytest.approx(event.t)
    fz = last.external_wrench[2] + 0.08 * 9.81  # environment part (hand = object axes)
    assert fz > 0.3 and fz - 0.3 < 1e-4


def test_guard_that_never_holds_is_an_error_with_the_closest_value():
    plan = run("guard_never.dex")
    assert plan.status == "failed"
    assert "'object.fz > 300 mN' never held" in plan.error.message
    assert plan.error.data["closest_value"] == 0.0 and "else continue" in plan.error.hint
    assert plan.error.source_line.strip().startswith("GUARDED_MOVE")
    assert plan.step(-1).t == pytest.approx(0.5)  # planned to the motion's end


def test_else_continue_accepts_a_guard_that_never_holds(tmp_path):
    text = (
        (HERE / "guard_never.dex")
        .read_text()
        .replace("object.fz > 300 mN", "object.fz > 300 mN else continue")
    )
    variant = tmp_path / "accept.dex"
    variant.write_text(text)
    plan = plan_program(compile_file(variant))
    assert plan.ok
    (event,) = plan.moves[0].events
    assert event.kind == "guard_not_fired" and "accepted: else continue" in event.message
    assert event.data["closest_value"] == 0.0


def test_a_guard_that_holds_when_the_move_starts_is_an_error(tmp_path):
    """The planned grip force already exceeds the threshold: the move would end at t = 0."""
    text = (HERE / "guard_never.dex").read_text().replace("object.fz > 300 mN", "finger(f1).normal > 0.1 N")
    variant = tmp_path / "already.dex"
    variant.write_text(text)
    plan = plan_program(compile_file(variant))
    assert plan.status == "failed"
    assert "already holds when the GUARDED_MOVE starts" in plan.error.message
    assert plan.error.data["step"] == 0 and plan.error.data["closest_value"] > 0.1


def test_guard_timeout_is_an_error():
    plan = run("guard_timeout.dex")
    assert not plan.ok
    assert "timed out after 0.5 s" in plan.error.message
    assert plan.error.data["move"] == 0 and plan.error.span.line == 24
    assert plan.step(-1).t <= 0.5 + 0.02


def test_free_move_into_the_table_is_a_collision_at_its_step():
    plan = run("free_collision.dex")
    assert plan.status == "failed" and "hits 'desk' during a FREE_MOVE" in plan.error.message
    # the ball's bottom reaches the table at t = 1 s; the first step beyond is 1.02 s
    assert plan.error.data["t"] == pytest.approx(1.02)
    assert plan.error.data["step"] == plan.step_count - 1 and plan.step(-1).t == pytest.approx(1.02)
    # the advice is about the path, in millimetres, not about friction
    depth = float(plan.error.data["penetration"])
    assert f"{depth * 1e3:.4g} mm clear of 'desk'" in plan.error.hint and "friction" not in plan.error.hint
    (event,) = plan.moves[0].events
    assert event.kind == "error" and event.step == plan.step_count - 1


def test_badly_placed_compliance_centre_jams_and_ends_the_move():
    plan = run("peg_jam.dex")
    assert plan.ok
    move = plan.moves[-1]
    (jam,) = [e for e in move.events if e.kind in ("jam", "wedge")]
    assert jam.data["phase"] == "two_point"
    assert 0.0 < jam.data["depth"] < 0.015
    # the move stopped at the jam, before its commanded end
    duration = compile_file(HERE / "peg_jam.dex").moves[-1].motion.time_law.duration
    assert move.t_end - move.t_start < duration - 0.1
    last = plan.step(move.last_step).insertion
    assert last["depth"] <= jam.data["depth"] + 1e-9


def test_moves_join_without_jumps(peg):
    """Each move starts where the previous one ended (the compliant move's executed path
    starts at the pose the guarded move stopped in)."""
    _, _, data = peg
    steps = data["steps"]

    def position(k):
        return np.array(steps[k]["object_pose"]["position"])

    for move in data["moves"][1:]:
        k = move["first_step"]
        # a move's first step is one step of its own motion after the previous move's last
        one_step = np.linalg.norm(position(k + 1) - position(k))
        assert np.linalg.norm(position(k) - position(k - 1)) < 1.5 * one_step + 1e-6


def test_insertion_with_the_simulators_spectrum_as_force_area(peg):
    """The report's sec. 7 route, as the shipped program plans it: the force area of the
    insertion is the spectrum of a tolerance sweep of the insertion simulator."""
    program, plan, _ = peg
    assert plan.ok and plan.moves[-1].least_margin > 0
    assert program.moves[-1].force.spectrum.tolerances["x"] == pytest.approx((-0.005, 0.0))  # one-sided
    move = plan.moves[-1]
    # the compliant steps' internal forces are robust over the spectrum box (8 corners) and
    # the step's own wrench, so every one of those 9 vertices is balanced within the cones
    block, _ = plan.locate(move.first_step)
    rows = block.move == move.index
    assert rows.sum() == move.steps
    assert block.feasible[rows].all() and (block.binding_vertex[rows] < 9).all()


def test_compliant_slide_on_a_table_settles_in_the_springs_series_equilibrium():
    """Support (0.2 N/mm in z) and table (20 N/mm) act in series: commanding the ball's
    bottom 1 mm into the table gives F = k_s k_t / (k_s + k_t) * 1 mm, and the ball sinks
    into the table by F / k_t."""
    plan = run("slide_on_table.dex")
    assert plan.ok
    k_s, k_t, weight = 200.0, 20000.0, 0.08 * 9.81
    for k in range(10, plan.step_count, 10):
        step = plan.step(k)
        commanded = 0.001 * step.t / 1.0  # linear profile over 1 s
        force = k_s * k_t / (k_s + k_t) * commanded
        wrench = step.external_wrench
        assert wrench[2] + weight == pytest.approx(force, rel=1e-6, abs=1e-9)
        bottom = step.object_position[2] - 0.030
        assert bottom == pytest.approx(-0.190 - force / k_t, abs=1e-8)
        assert step.phase == ("contact" if force > 0 else "free")


def test_the_table_holds_a_sliding_ball_back_with_coulomb_friction():
    """Sliding on the table (mu 0.5) the ball feels a tangential reaction of exactly mu N
    against the motion once it slides, and its centre lags the commanded one by that force over
    the support's lateral stiffness (1 N/mm): the analytic slide."""
    plan = run("slide_on_table.dex")
    mu, k_x, weight = 0.5, 1000.0, 0.08 * 9.81
    sliding = 0
    for k in range(1, plan.step_count):
        step = plan.step(k)
        normal = step.external_wrench[2] + weight
        fx = step.external_wrench[0]
        assert abs(fx) <= mu * normal * (1 + 1e-9) + 1e-12  # never beyond the cone
        if normal > 0 and abs(fx) > 0.999 * mu * normal:
            sliding += 1
            assert fx < 0  # against the motion along +x
            commanded_x = 0.010 * step.t / 1.0
            lag = mu * normal / k_x  # the support spring carries the friction
            assert step.object_position[0] == pytest.approx(commanded_x - lag, abs=2e-7)
    assert sliding > plan.step_count // 2


def test_contact_frames_are_proper_rotations_with_z_along_the_normal(any_program):
    _, _, data = any_program
    for step in data["steps"][::20]:
        for c in step["contacts"]:
            frame = np.array(c["frame"])
            np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
            assert np.linalg.det(frame) == pytest.approx(1.0)
            np.testing.assert_allclose(frame[:, 2], c["normal"], atol=1e-12)


def test_unreachable_grasp_is_reported_at_the_contact_with_its_finger(tmp_path):
    text = (ROOT / "programs" / "peg_in_hole.dex").read_text()
    variant = tmp_path / "peg_high.dex"
    variant.write_text(text.replace("deg, 5 mm)", "deg, 25 mm)"))  # too close to the bases
    plan = plan_program(compile_file(variant))
    assert not plan.ok and plan.error.message.startswith("contact out of reach")
    line = next(n for n, t in enumerate(variant.read_text().split("\n"), 1) if "contact f1 on side" in t)
    assert plan.error.data["finger"] == "f1" and plan.error.span.line == line
    (event,) = plan.moves[0].events
    assert event.kind == "error" and plan.step_count == 0


def test_two_finger_grasp_in_any_contact_order_reports_torques_per_hand_finger(tmp_path):
    """Contacts listed out of hand order, one finger idle: joint torques stay in hand order
    (None for the idle finger), the binding constraint names its finger, tau = J^T f holds."""
    text = (HERE / "guard_never.dex").read_text()
    text = text.replace(
        """  contact f1 on sphere(90 deg, 0 deg)  model PF mu 0.6 fmax 8 N
  contact f2 on sphere(210 deg, 0 deg) model PF mu 0.6 fmax 8 N
  contact f3 on sphere(330 deg, 0 deg) model PF mu 0.6 fmax 8 N""",
        """  contact f3 on sphere(330 deg, 0 deg) model PF mu 0.8 fmax 8 N
  contact f2 on sphere(210 deg, 0 deg) model PF mu 0.8 fmax 8 N""",
    )
    variant = tmp_path / "two.dex"
    variant.write_text(text)
    program = compile_file(variant)
    plan = plan_program(program)
    data = plan_to_json(plan)
    hand = HandModel.from_def(program.hand)
    for step in data["steps"][::10]:
        assert step["joint_torques"][0] is None and len(step["joint_torques"]) == 3
        assert [c["finger"] for c in step["contacts"]] == ["f3", "f2"]
        assert step["binding"]["finger"] in ("f2", "f3")
        q = np.concatenate(step["joints"])
        for c in step["contacts"]:
            i = hand.finger_names.index(c["finger"])
            jac = hand.point_jacobian(q, i, np.array(c["point"]))
            np.testing.assert_allclose(step["joint_torques"][i], jac[:3].T @ np.array(c["force"]), atol=1e-12)


@pytest.mark.slow
def test_a_grasp_too_slippery_for_its_force_area_is_an_infeasible_result_with_fixes(tmp_path):
    """Infeasibility is a result, not a crash: the plan completes, the move's event names the
    worst finger, constraint and vertex, the best margin, and what would fix it."""
    text = (ROOT / "programs" / "peg_in_hole.dex").read_text()
    variant = tmp_path / "slippery.dex"
    variant.write_text(text.replace("model PF mu 0.4 fmax 10 N", "model PF mu 0.05 fmax 10 N"))
    program = compile_file(variant)
    plan = plan_program(program)
    assert plan.status == "infeasible" and plan.complete
    events = [e for m in plan.moves for e in m.events if e.kind == "infeasible"]
    assert events
    for event in events:
        assert event.data["finger"] in ("f1", "f2", "f3") and event.data["margin"] < 0
        assert f"finger '{event.data['finger']}'" in event.message
        assert "more friction (every mu x" in event.message and "best margin" in event.message
        assert plan.step(event.step).margin == pytest.approx(event.data["margin"])
        assert not plan.step(event.step).feasible and plan.step(event.step).violations
    # the advice holds for the whole move: with the advised friction every step is feasible
    worst = plan.moves[plan.verdict.worst_move]
    factor = float(next(a for a in worst.advice if a.startswith("more friction")).split("x")[1].rstrip(")"))
    cured = tmp_path / "cured.dex"
    cured.write_text(text.replace("model PF mu 0.4 fmax 10 N", f"model PF mu {0.05 * factor:.6g} fmax 10 N"))
    again = plan_program(compile_file(cured))
    assert again.moves[worst.index].infeasible_steps == 0


def test_a_single_fingertip_cannot_hold_a_ball_and_says_so(tmp_path):
    """No internal forces (ndim = 0) and a wrench the grip cannot balance: a result naming the
    equilibrium residual, not a crash."""
    text = (HERE / "guard_never.dex").read_text().replace("300 mN", "300 mN else continue")
    start = text.index("grasp equator {")
    end = text.index("}", start) + 1
    variant = tmp_path / "one.dex"
    variant.write_text(
        text[:start]
        + "grasp equator {\n  contact f1 on sphere(90 deg, 0 deg) model PF mu 0.6 fmax 8 N\n}"
        + text[end:]
    )
    plan = plan_program(compile_file(variant))
    assert plan.status == "infeasible" and plan.step_count > 1
    (event,) = [e for e in plan.moves[0].events if e.kind == "infeasible"]
    assert "cannot balance the external wrench" in event.message
    assert all(step.lam.size == 0 for step in plan.steps())

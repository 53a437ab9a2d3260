"""RollingIntegrator (report sec. 3.3, 3.4): RK4 order, contact and rolling invariants, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from kinematics_testlib import (
    FINGER_ANGLES,
    MM,
    GraspDef,
    contact,
    ellipsoid_grasp,
    ellipsoid_object,
    karlsruhe_hand,
    peg,
    peg_trajectory,
    screw_path,
    side_grasp,
    sphere_grasp,
    sphere_object,
)

from dexlang.compiled.ir import ObjectDef
from dexlang.errors import PhysicsError
from dexlang.kinematics import HandModel, KinematicRun, KinematicState, RollingIntegrator, initial_state
from dexlang.kinematics.rolling import CHECK_BLOCK

CASES = [
    ("sphere", sphere_object(), sphere_grasp()),
    ("peg", peg(), side_grasp()),
    ("ellipsoid", ellipsoid_object(), ellipsoid_grasp()),
]


def start(hm: HandModel, obj: ObjectDef, grasp: GraspDef) -> KinematicState:
    return initial_state(hm, obj, (obj.pose.position, obj.pose.rotation), grasp)


@pytest.mark.parametrize("name,obj,grasp", CASES, ids=[c[0] for c in CASES])
def test_rk4_error_falls_16x_when_the_step_halves(karlsruhe_model: HandModel, name, obj, grasp) -> None:
    s0 = start(karlsruhe_model, obj, grasp)
    # Drift correction off: the pure RK4 truncation error is measured.
    integ = RollingIntegrator(karlsruhe_model, obj, grasp, correction_tol=1.0, reach_tol=1.0)
    path = screw_path(obj, [0.3, 1.0, 0.2], np.radians(20.0), 0.01, duration=1.0, smooth=False)

    def final(n: int) -> np.ndarray:
        s = integ.run(s0, path, np.linspace(0.0, 1.0, n + 1)).states[-1]
        return np.concatenate([s.q, s.eta.ravel(), s.xi.ravel()])

    ref = final(640)
    e10, e20, e40 = (np.max(np.abs(final(n) - ref)) for n in (10, 20, 40))
    assert 12.0 < e10 / e20 < 20.0
    assert 12.0 < e20 / e40 < 20.0


def test_rolling_system_is_consistent_and_matches_state(karlsruhe_model: HandModel) -> None:
    obj, grasp = peg(), side_grasp()
    s0 = start(karlsruhe_model, obj, grasp)
    integ = RollingIntegrator(karlsruhe_model, obj, grasp)
    g = integ.geometry
    ev = s0.cache
    twist = np.array([0.01, -0.02, 0.005, 0.3, -0.1, 0.2])
    qd, ed, xd = g.rates(ev, twist)
    b = g.rhs(ev, twist)
    for k, i in enumerate(s0.contact_fingers):
        x = np.concatenate([qd[karlsruhe_model.joint_slices[i]], ed[k], xd[k]])
        m = ev.M[0][k]
        assert m.shape == (9, 7)
        # The 9 equations in 7 unknowns are consistent: the least-squares solution solves them.
        np.testing.assert_allclose(m @ x, b[k], atol=1e-12)
        # No slip: fingertip body point velocity at the contact equals the object point velocity.
        v_tip = s0.jacobians[k][:3] @ qd[karlsruhe_model.joint_slices[i]]
        v_obj = twist[:3] + np.cross(twist[3:], s0.contact_points[k] - s0.object_position)
        np.testing.assert_allclose(v_tip, v_obj, atol=1e-12)
        # State Jacobians are the point Jacobians of the HandModel at the contact.
        np.testing.assert_allclose(
            s0.jacobians[k], karlsruhe_model.point_jacobian(s0.q, i, s0.tip_contact_points[k]), atol=1e-14
        )


def run_peg(hm: HandModel, integ: RollingIntegrator, s0) -> list[KinematicRun]:
    runs = []
    offset = 0
    state = s0
    for path, n in peg_trajectory(peg()):
        run = integ.run(
            state, path, np.linspace(0.0, path.duration, n + 1), step_offset=offset, move=len(runs)
        )
        runs.append(run)
        offset = run.last_step
        state = run.states[-1]
    return runs


def test_peg_trajectory_keeps_contact_and_pure_rolling(karlsruhe_model: HandModel) -> None:
    obj, grasp = peg(), side_grasp()
    s0 = start(karlsruhe_model, obj, grasp)
    integ = RollingIntegrator(karlsruhe_model, obj, grasp)
    runs = run_peg(karlsruhe_model, integ, s0)
    assert sum(len(r) for r in runs) > 500
    for run in runs:
        assert run.max_gap < 1e-6 and run.max_mismatch < 1e-6
        assert run.max_normal_error < 1e-6
        for s in run.states:
            # A_o,t is the relative rotation of the contact frames (sec. 3.4).
            a_t = s.fingertip_rotations[list(s.contact_fingers)] @ s.tip_contact_rotations
            a_o = s.object_rotation @ s.contact_rotations
            np.testing.assert_allclose(a_t.transpose(0, 2, 1) @ a_o, s.A_ot, atol=1e-6)
        # Pure rolling: between steps the contact point moves by the same displacement on the
        # object's surface and on the fingertip's surface (hand frame, midpoint rotations).
        for a, b in zip(run.states[:-1], run.states[1:], strict=True):
            fa = a.fingertip_rotations[list(a.contact_fingers)]
            fb = b.fingertip_rotations[list(b.contact_fingers)]
            d_obj = (b.contact_points_object - a.contact_points_object) @ (
                0.5 * (a.object_rotation + b.object_rotation)
            ).T
            d_tip = np.einsum("nij,nj->ni", 0.5 * (fa + fb), b.tip_points_finger - a.tip_points_finger)
            size = np.linalg.norm(d_obj, axis=1)
            assert np.all(np.linalg.norm(d_obj - d_tip, axis=1) <= 1e-2 * size + 1e-12)
        assert np.any(np.linalg.norm(run.xi[-1] - run.xi[0], axis=1) > 1e-4)  # it did roll
    assert runs[1].first_step == runs[0].last_step


def test_coarse_steps_are_corrected(karlsruhe_model: HandModel) -> None:
    obj, grasp = peg(), side_grasp()
    s0 = start(karlsruhe_model, obj, grasp)
    path = screw_path(obj, [0.2, 1.0, 0.0], np.radians(10.0), -0.02, duration=1.0)
    free = RollingIntegrator(karlsruhe_model, obj, grasp, correction_tol=1.0, reach_tol=1.0)
    fixed = RollingIntegrator(karlsruhe_model, obj, grasp)
    times = np.linspace(0.0, 1.0, 4)
    drift = free.run(s0, path, times)
    corrected = fixed.run(s0, path, times)
    assert drift.max_mismatch > 1e-8  # the coarse RK4 drifts ...
    assert corrected.max_mismatch < 1e-9 and corrected.max_gap < 1e-9  # ... and is projected back


def test_steps_json_matches_the_plan_format(karlsruhe_model: HandModel) -> None:
    obj, grasp = sphere_object(), sphere_grasp()
    s0 = start(karlsruhe_model, obj, grasp)
    integ = RollingIntegrator(karlsruhe_model, obj, grasp)
    run = integ.run(s0, screw_path(obj, [0, 0, 1.0], 0.2, 0.0), np.linspace(0, 1, 11), step_offset=5, move=2)
    steps = json.loads(json.dumps(run.to_steps_json()))
    assert len(steps) == 11 and run.first_step == 5 and run.last_step == 15
    step3 = steps[3]
    assert step3["move"] == 2 and step3["t"] == pytest.approx(0.3)
    assert len(step3["joints"]) == 3 and len(step3["joints"][0]) == 3
    assert len(step3["fingertips"]) == 3 and np.array(step3["fingertips"][0]["rotation"]).shape == (3, 3)
    c = step3["contacts"][1]
    assert set(c) == {"finger", "point", "normal", "tip_center", "eta", "xi", "gamma", "gap"}
    assert abs(c["gap"]) < 1e-9
    assert run.to_steps_json(t_offset=2.0)[3]["t"] == pytest.approx(2.3)
    assert c["finger"] == "f2" and len(c["point"]) == 3 and len(c["eta"]) == 2
    np.testing.assert_allclose(
        np.array(c["tip_center"]) - np.array(c["point"]), 0.01 * np.array(c["normal"]), atol=1e-9
    )
    lim = run.closest_joint_limit
    assert lim.finger in ("f1", "f2", "f3") and lim.joint.startswith(lim.finger) and lim.margin > 0


def test_singular_finger_is_reported(karlsruhe_model: HandModel) -> None:
    hm = karlsruhe_model
    # Finger 1 stretched (th3 = 0) touching with the apex of its tip: J_c loses rank, so M' does.
    q = hm.neutral()
    q[0:3] = [0.0, 0.5, 0.0]
    c, rot = hm.fingertip_pose(q, 0)
    d = rot[:, 0]
    radius = 0.02
    centre = c + 0.01 * d + radius * d
    obj = sphere_object(radius, centre)
    n = -d
    grasp = GraspDef("one", (contact("f1", "sphere", (np.arctan2(n[1], n[0]), np.arcsin(n[2]))),))
    s0 = start(hm, obj, grasp)
    assert s0.sigma_min[0] < 1e-6
    integ = RollingIntegrator(hm, obj, grasp)
    with pytest.raises(PhysicsError, match="singular finger") as err:
        integ.run(s0, screw_path(obj, [1.0, 0, 0], 0.0, 0.001), np.linspace(0, 1, 5), step_offset=7)
    e = err.value
    assert e.finger == "f1" and e.step == 7 and e.time == 0.0 and e.value < 1e-3


def test_a_failing_step_stops_the_integration_within_a_check_block(
    karlsruhe_model: HandModel, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The joint-limit run fails at step 10 of 200: at most CHECK_BLOCK steps are integrated
    past it before the checks stop the run."""
    integ, s0, path, times = _failing_runs(karlsruhe_model)[0]
    made = []
    advance = integ._advance_evaluation
    monkeypatch.setattr(integ, "_advance_evaluation", lambda *a: made.append(1) or advance(*a))
    with pytest.raises(PhysicsError, match="joint limit") as err:
        integ.run(s0, path, times)
    assert err.value.step <= len(made) <= max(err.value.step, CHECK_BLOCK) < len(times) - 1


def test_the_cholesky_test_rules_out_a_singular_finger_exactly_where_the_singular_values_do(
    karlsruhe_model: HandModel,
) -> None:
    """singular_free(evs, thr) is True only when every sigma_min >= thr: just below a state's
    smallest sigma it holds, just above it (0.1 %) it does not, and a stretched finger fails."""
    obj, grasp = peg(), side_grasp()
    s0 = start(karlsruhe_model, obj, grasp)
    geometry = RollingIntegrator(karlsruhe_model, obj, grasp).geometry
    least = float(s0.sigma_min.min())
    assert geometry.singular_free([s0.cache], 0.99 * least)
    assert not geometry.singular_free([s0.cache], 1.001 * least)
    assert not geometry.singular_free([s0.cache, s0.cache], 1.001 * least)
    hm = karlsruhe_model
    q = hm.neutral()
    q[0:3] = [0.0, 0.5, 0.0]
    c, rot = hm.fingertip_pose(q, 0)
    d = rot[:, 0]
    ball = sphere_object(0.02, c + 0.03 * d)
    one = GraspDef("one", (contact("f1", "sphere", (np.arctan2(-d[1], -d[0]), np.arcsin(-d[2]))),))
    stretched = start(hm, ball, one)
    assert not RollingIntegrator(hm, ball, one).geometry.singular_free([stretched.cache], 1e-3)


def test_approaching_singularity_stops_before_nans(karlsruhe_model: HandModel) -> None:
    hm = karlsruhe_model
    q = hm.neutral()
    q[0:3] = [0.0, 0.5, -0.4]
    c, rot = hm.fingertip_pose(q, 0)
    d = rot[:, 0]
    obj = sphere_object(0.02, c + 0.03 * d)
    n = -d
    grasp = GraspDef("one", (contact("f1", "sphere", (np.arctan2(n[1], n[0]), np.arcsin(n[2]))),))
    s0 = start(hm, obj, grasp)
    integ = RollingIntegrator(hm, obj, grasp)
    # Pull the ball away along the finger: the finger straightens until it cannot follow.
    with pytest.raises(PhysicsError) as err:
        integ.run(s0, screw_path(obj, d, 0.0, 0.05), np.linspace(0, 1, 201))
    e = err.value
    assert e.message.startswith(("singular finger", "loss of reach", "joint limit"))
    assert e.finger == "f1" and 0 < e.step <= 200 and 0 < e.time <= 1.0
    assert np.isfinite(e.value)


def test_joint_limit_is_reported(karlsruhe_model: HandModel) -> None:
    obj, grasp = peg(), side_grasp()
    s0 = start(karlsruhe_model, obj, grasp)
    th3 = s0.q[2]
    limits = ((-np.pi / 2, np.pi / 2), (-np.pi / 2, np.pi / 2), (th3 - 0.02, th3 + 0.02))
    hm = HandModel.from_def(karlsruhe_hand(limits))
    s0 = start(hm, obj, grasp)
    integ = RollingIntegrator(hm, obj, grasp)
    with pytest.raises(PhysicsError, match="joint limit") as err:
        integ.run(s0, screw_path(obj, [0, 0, 1.0], 0.0, -0.02, smooth=False), np.linspace(0, 1, 201), move=3)
    e = err.value
    assert e.finger == "f1" and e.joint == "f1_j3" and e.move == 3
    assert isinstance(e.partial_run, KinematicRun) and e.partial_run.last_step == e.step - 1
    assert e.partial_run.max_gap < 1e-9
    assert 0 < e.step < 200 and e.value > th3 + 0.02 and e.limit == pytest.approx(th3 + 0.02)
    assert "joint limit" in e.render() and "step=" in e.render()


def _stepwise(
    integ: RollingIntegrator, s0: KinematicState, path, times: np.ndarray
) -> tuple[PhysicsError, list]:
    """The run of ``times`` checked after every step (``step``, and the full check of every state
    on its own, not the vectorised one): its error and its states."""
    state = integ.settle(s0.q, s0.eta, s0.xi, *path(float(times[0])), float(times[0]), 0)
    states = [state]
    try:
        for k in range(1, len(times)):
            state = integ.step(state, path, float(times[k - 1]), float(times[k] - times[k - 1]), step=k)
            integ._check_all(state.cache, state.sigma_min, state.t, k, None)
            states.append(state)
    except PhysicsError as err:
        return err, states
    raise AssertionError("the stepwise run did not fail")


def _failing_runs(hm: HandModel) -> list[tuple[RollingIntegrator, KinematicState, object, np.ndarray]]:
    obj, grasp = peg(), side_grasp()
    th3 = start(hm, obj, grasp).q[2]
    limited = HandModel.from_def(
        karlsruhe_hand(((-np.pi / 2, np.pi / 2), (-np.pi / 2, np.pi / 2), (th3 - 0.02, th3 + 0.02)))
    )
    q = hm.neutral()
    q[0:3] = [0.0, 0.5, -0.4]
    c, rot = hm.fingertip_pose(q, 0)
    d = rot[:, 0]
    ball = sphere_object(0.02, c + 0.03 * d)
    one = GraspDef("one", (contact("f1", "sphere", (np.arctan2(-d[1], -d[0]), np.arcsin(-d[2]))),))
    return [
        (
            RollingIntegrator(limited, obj, grasp),
            start(limited, obj, grasp),
            screw_path(obj, [0, 0, 1.0], 0.0, -0.02, smooth=False),
            np.linspace(0, 1, 201),
        ),
        (
            RollingIntegrator(hm, ball, one),
            start(hm, ball, one),
            screw_path(ball, d, 0.0, 0.05),
            np.linspace(0, 1, 201),
        ),
        (  # the integration itself fails: coarse steps, no drift correction, a tight reach
            RollingIntegrator(hm, obj, grasp, max_newton=0, reach_tol=1e-10),
            start(hm, obj, grasp),
            screw_path(obj, [0.3, 1.0, 0.2], np.radians(20.0), 0.01, duration=1.0, smooth=False),
            np.linspace(0, 1, 11),
        ),
    ]


@pytest.mark.parametrize("case", [0, 1, 2], ids=["joint limit", "singularity", "loss of reach"])
def test_a_run_checked_at_its_end_fails_where_a_check_after_every_step_does(
    karlsruhe_model: HandModel, case: int
) -> None:
    """run() integrates a chunk and checks all its steps after (one batched check): the error,
    its step and data, and the states before it are those of checking after every step."""
    integ, s0, path, times = _failing_runs(karlsruhe_model)[case]
    expected, states = _stepwise(integ, s0, path, times)
    with pytest.raises(PhysicsError) as err:
        integ.run(s0, path, times)
    got = err.value
    assert got.message == expected.message and got.render() == expected.render()
    assert got.step == expected.step and got.finger == expected.finger and 0 < got.step < len(times) - 1
    assert got.message.startswith(("joint limit", "singular finger", "loss of reach")[case])
    run = got.partial_run
    assert len(run.states) == len(states) == got.step
    for a, b in zip(run.states, states, strict=True):
        assert a.t == b.t
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.xi, b.xi)
        np.testing.assert_array_equal(a.sigma_min, b.sigma_min)


def test_contact_leaving_the_object_surface_is_loss_of_reach(karlsruhe_model: HandModel) -> None:
    obj = peg(length=8 * MM)
    grasp = side_grasp()
    s0 = start(karlsruhe_model, obj, grasp)
    integ = RollingIntegrator(karlsruhe_model, obj, grasp)
    with pytest.raises(PhysicsError, match="left the object surface 'side'") as err:
        integ.run(s0, screw_path(obj, [0, 0, 1.0], 0.0, -0.04, smooth=False), np.linspace(0, 1, 401))
    assert err.value.finger in ("f1", "f2", "f3") and err.value.value < 0


def test_object_out_of_reach_during_a_run(karlsruhe_model: HandModel) -> None:
    obj, grasp = peg(), side_grasp()
    s0 = start(karlsruhe_model, obj, grasp)
    integ = RollingIntegrator(karlsruhe_model, obj, grasp)
    # A path that starts 0.2 m below the grasped pose: no finger can follow.
    far = peg(center=obj.pose.position + np.array([0.0, 0.0, -0.2]))
    with pytest.raises(PhysicsError, match="loss of reach") as err:
        integ.run(s0, screw_path(far, [0, 0, 1.0], 0.0, 0.001), np.linspace(0, 1, 3), step_offset=4)
    assert err.value.step == 4 and err.value.value > 1e-3


def test_partial_grasp_moves_only_contact_fingers(karlsruhe_model: HandModel) -> None:
    obj = sphere_object(radius=20 * MM)
    grasp = GraspDef(
        "two",
        (contact("f1", "sphere", (FINGER_ANGLES[0], 0.0)), contact("f3", "sphere", (FINGER_ANGLES[2], 0.0))),
    )
    s0 = start(karlsruhe_model, obj, grasp)
    integ = RollingIntegrator(karlsruhe_model, obj, grasp)
    run = integ.run(s0, screw_path(obj, [1.0, 0, 0], 0.1, 0.0), np.linspace(0, 1, 21))
    assert run.max_gap < 1e-9
    np.testing.assert_array_equal(run.q[:, 3:6], np.repeat(s0.q[None, 3:6], 21, axis=0))
    assert np.ptp(run.q[:, 0:3], axis=0).max() > 1e-3


def test_step_api_equals_run(karlsruhe_model: HandModel) -> None:
    obj, grasp = sphere_object(), sphere_grasp()
    s0 = start(karlsruhe_model, obj, grasp)
    integ = RollingIntegrator(karlsruhe_model, obj, grasp)
    path = screw_path(obj, [0.0, 1.0, 1.0], 0.3, 0.002)
    run = integ.run(s0, path, np.array([0.0, 0.1, 0.2]))
    s = run.states[0]
    for k in (1, 2):
        s = integ.step(s, path, 0.1 * (k - 1), 0.1)
        np.testing.assert_allclose(s.q, run.states[k].q, atol=1e-14)
        np.testing.assert_allclose(s.xi, run.states[k].xi, atol=1e-14)
        assert s.t == pytest.approx(0.1 * k)


def test_non_finite_path_is_a_physics_error(karlsruhe_model: HandModel) -> None:
    obj, grasp = sphere_object(), sphere_grasp()
    s0 = start(karlsruhe_model, obj, grasp)
    integ = RollingIntegrator(karlsruhe_model, obj, grasp)
    good = screw_path(obj, [0.0, 0.0, 1.0], 0.1, 0.0)

    def bad(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p, r, w = good(t)
        return p, r, w * (np.nan if t > 0.45 else 1.0)

    bad.duration = 1.0  # type: ignore[attr-defined]
    with pytest.raises(PhysicsError) as err:
        integ.run(s0, bad, np.linspace(0.0, 1.0, 11))
    assert err.value.step == 5 and err.value.time == pytest.approx(0.5)


def mixed_hand() -> HandModel:
    """Karlsruhe fingers f1, f2 and a four-joint f3 (an extra roll joint at its base)."""
    from dexlang.compiled.ir import FingerDef, HandDef, JointDef, Transform

    hand = karlsruhe_hand()
    f3 = hand.fingers[2]
    roll = JointDef("f3_roll", Transform.identity(), np.array([1.0, 0.0, 0.0]), (-0.5, 0.5), (-0.5, 0.5))
    first = f3.joints[0]
    joints = (
        roll,
        JointDef(first.name, first.origin, first.axis, first.limits, first.torque_limits),
    ) + f3.joints[1:]
    return HandModel.from_def(
        HandDef(
            "mixed",
            (
                hand.fingers[0],
                hand.fingers[1],
                FingerDef("f3", f3.base, joints, f3.tip_origin, f3.tip_radius),
            ),
        )
    )


def test_fingers_with_different_joint_counts() -> None:
    hm = mixed_hand()
    assert hm.jno == (3, 3, 4) and hm.nq == 10
    obj, grasp = peg(), side_grasp()
    s0 = start(hm, obj, grasp)  # f3 has no closed form: numerical IK
    assert len(s0.jacobians) == 3 and s0.jacobians[2].shape == (6, 4)
    integ = RollingIntegrator(hm, obj, grasp)
    assert [g.jno for g in integ.geometry.groups] == [3, 4]
    run = integ.run(s0, screw_path(obj, [0.3, 1.0, 0.0], np.radians(8.0), -0.01), np.linspace(0.0, 1.0, 101))
    assert run.max_gap < 1e-9 and run.max_mismatch < 1e-9 and run.max_normal_error < 1e-9
    # The redundant finger's rate is the minimum-norm solution of its 9 x 8 system.
    ev = run.states[50].cache
    twist = run.states[50].twist
    qd, ed, xd = integ.geometry.rates(ev, twist)
    b = integ.geometry.rhs(ev, twist)
    x = np.concatenate([qd[6:10], ed[2], xd[2]])
    m = ev.M[1][0]
    assert m.shape == (9, 8)
    np.testing.assert_allclose(m @ x, b[2], atol=1e-12)
    g = integ.geometry.groups[1]
    expected = np.linalg.pinv(m * g.weights[0], rcond=1e-8) @ (b[2] * g.row_scale[0])
    np.testing.assert_allclose(x / g.col_scale[0], expected, atol=1e-9)


def test_contact_rows_follow_the_grasp_order(karlsruhe_model: HandModel) -> None:
    obj = peg()
    ordered = side_grasp()
    shuffled = GraspDef("shuffled", (ordered.contacts[2], ordered.contacts[0], ordered.contacts[1]))
    path = screw_path(obj, [0.2, 1.0, 0.0], np.radians(6.0), -0.005)
    times = np.linspace(0.0, 1.0, 41)
    a = RollingIntegrator(karlsruhe_model, obj, ordered).run(
        start(karlsruhe_model, obj, ordered), path, times
    )
    b = RollingIntegrator(karlsruhe_model, obj, shuffled).run(
        start(karlsruhe_model, obj, shuffled), path, times
    )
    sa, sb = a.states[-1], b.states[-1]
    assert sb.contact_finger_names == ("f3", "f1", "f2") and sb.contact_fingers == (2, 0, 1)
    perm = [2, 0, 1]
    np.testing.assert_allclose(sb.q, sa.q, atol=1e-12)
    np.testing.assert_allclose(sb.xi, sa.xi[perm], atol=1e-12)
    np.testing.assert_allclose(sb.gamma, sa.gamma[perm], atol=1e-12)
    np.testing.assert_allclose(sb.fingertip_positions, sa.fingertip_positions, atol=1e-12)  # hand order
    for k in range(3):
        np.testing.assert_allclose(sb.jacobians[k], sa.jacobians[perm[k]], atol=1e-12)
    assert [c["finger"] for c in b.to_steps_json()[0]["contacts"]] == ["f3", "f1", "f2"]


@settings(max_examples=12, deadline=None)
@given(
    axis=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
        lambda a: np.linalg.norm(a) > 0.1
    ),
    angle=st.floats(-0.25, 0.25),
    distance=st.floats(-0.006, 0.006),
    case=st.sampled_from([0, 1, 2]),
)
def test_random_screw_motions_keep_the_invariants(axis, angle: float, distance: float, case: int) -> None:
    hm = HandModel.from_def(karlsruhe_hand())
    _, obj, grasp = CASES[case]
    s0 = start(hm, obj, grasp)
    integ = RollingIntegrator(hm, obj, grasp)
    try:
        run = integ.run(s0, screw_path(obj, np.array(axis), angle, distance), np.linspace(0.0, 1.0, 31))
    except PhysicsError as err:  # a motion out of the hand's range must fail cleanly
        assert err.message.startswith(("joint limit", "singular finger", "loss of reach"))
        assert err.finger in hm.finger_names and np.isfinite(err.value)
        run = err.partial_run
    assert run.max_gap < 1e-9 and run.max_mismatch < 1e-9 and run.max_normal_error < 1e-9
    for s in run.states:
        assert np.all(np.isfinite(s.q)) and np.all(np.isfinite(s.gamma))

"""ForceResult content, JSON, infeasibility reporting, batching by grip rank."""

import json

import numpy as np
import pytest

from dexlang.errors import PhysicsError
from dexlang.forces import METHODS, ContactSpec, ForceResult, solve_step, solve_steps
from dexlang.forces.examples import peg_force_area, peg_grasp


def test_methods_tuple():
    assert METHODS == ("lp", "hooke-jeeves", "planning")


def test_result_fields_and_json():
    geom, specs = peg_grasp(mu=0.5)
    verts = peg_force_area(8)
    res = solve_step(geom, specs, verts, verts[3])
    assert isinstance(res, ForceResult)
    assert res.lambda_.shape == (3,) and res.forces_hand.shape == (3, 3) and res.torque_normal.shape == (3,)
    assert len(res.joint_torques) == 3 and res.joint_torques[0].shape == (3,)
    assert set(res.binding) == {"finger", "row", "row_name", "vertex"}
    js = res.to_json()
    text = json.dumps(js)
    back = json.loads(text)
    assert back["lambda_basis"] == "pairwise-squeeze"
    assert np.allclose(back["lambda"], res.lambda_)
    assert np.allclose(back["external_wrench"], res.external_wrench_hand)


def test_plan_fields():
    geom, specs = peg_grasp(mu=0.5)
    verts = peg_force_area(8)
    res = solve_step(geom, specs, verts, verts[3])
    plan = res.to_plan(specs, ["thumb", "index", "middle"])
    json.dumps(plan)
    assert set(plan) >= {
        "external_wrench",
        "contacts",
        "lambda",
        "lambda_basis",
        "margin",
        "binding",
        "joint_torques",
        "method",
    }
    assert plan["contacts"][1]["finger"] == "index" and plan["contacts"][1]["model"] == "PF"
    assert plan["contacts"][0]["fmax"] == 15.0 and "torque_normal" not in plan["contacts"][0]
    assert plan["binding"]["finger"] in ("thumb", "index", "middle")
    assert np.allclose(plan["joint_torques"]["middle"], res.joint_torques[2])


def test_zero_friction_message():
    from dexlang.forces.examples import antipodal_grasp

    geom, specs = antipodal_grasp(0.0, 10.0)
    w = np.array([[0, 0, -1.0, 0, 0, 0]])
    res = solve_step(geom, specs, w, w[0])
    assert not res.feasible and "mu = 0" in res.message


def test_infeasible_is_a_result_with_a_useful_message():
    geom, specs = peg_grasp(mu=0.15, f_max=10.0)
    verts = peg_force_area(8)
    res = solve_step(geom, specs, verts, verts[0])
    assert not res.feasible and res.margin < 0
    msg = res.message
    assert "vertex" in msg and "finger" in msg and "best margin" in msg
    assert "more friction" in msg and "more force" in msg and "smaller force area" in msg
    fix = res.details["fix"]
    # the suggested factors really make it feasible (and a bit less does not)
    for key, make in (
        ("mu_factor", lambda f: [ContactSpec(s.model, s.mu * f, s.mu_n, s.f_max) for s in specs]),
        ("fmax_factor", lambda f: [ContactSpec(s.model, s.mu, s.mu_n, s.f_max * f) for s in specs]),
    ):
        f = fix[key]
        assert np.isfinite(f) and f > 1
        assert solve_step(geom, make(f * 1.001), verts, verts[0], diagnose=False).feasible
        assert not solve_step(geom, make(f * 0.99), verts, verts[0], diagnose=False).feasible
    a = fix["area_factor"]
    centre = verts.mean(axis=0)
    if a > 0:
        assert solve_step(geom, specs, centre + a * 0.999 * (verts - centre), centre, diagnose=False).feasible
        assert not solve_step(
            geom, specs, centre + min(1, a * 1.05) * (verts - centre), centre, diagnose=False
        ).feasible


def test_raise_on_infeasible():
    geom, specs = peg_grasp(mu=0.1, f_max=2.0)
    verts = peg_force_area(8)
    with pytest.raises(PhysicsError) as err:
        solve_steps([geom], specs, verts, verts[:1], raise_on_infeasible=True, diagnose=False)
    assert err.value.finger in (0, 1, 2)


def test_steps_with_different_grip_rank_are_grouped():
    from dexlang.forces import StepGeometry
    from dexlang.forces.examples import frame_from_normal

    g3, specs = peg_grasp(mu=0.5)
    # a step with three collinear contacts: G loses the rotation about that line (rank 5)
    normals = np.array([[0, 1.0, 0], [0, -1.0, 0], [0, 1.0, 0]])
    pos = np.array([[0.0, 0.01, 0.0], [0.0, -0.01, 0.0], [0.0, 0.01, 0.0]]) + [
        [0, 0, 0],
        [0, 0, 0],
        [0, 0, 0],
    ]
    pos[2, 1] = 0.005  # on the same line, a second finger pushing the same way
    rots = np.array([frame_from_normal(n, np.array([0, 0, 1.0])) for n in normals])
    g_line = StepGeometry(pos, rots, g3.jacobians, np.eye(3), g3.torque_limits)
    verts = peg_force_area(8)
    out = solve_steps([g3, g_line, g3], specs, verts, np.zeros((3, 6)), diagnose=False)
    assert len(out) == 3
    assert np.isclose(out[0].margin, out[2].margin)
    assert out[0].lambda_basis == "pairwise-squeeze" and out[0].ndim == 3
    assert out[1].ndim == 4 and out[1].lambda_basis == "orthonormal"
    assert not out[1].feasible and out[1].equilibrium_residual > 0  # my about the line is unresisted


def test_per_step_vertex_sets():
    geom, specs = peg_grasp(mu=0.5)
    v8 = peg_force_area(8)
    out = solve_steps([geom, geom], specs, [v8, v8[:3]], np.zeros((2, 6)))
    assert out[1].margin >= out[0].margin - 1e-12
    assert np.isclose(out[1].margin, solve_step(geom, specs, v8[:3], np.zeros(6)).margin)


def test_geometry_from_kinematic_state_duck_typed():
    from types import SimpleNamespace

    from dexlang.forces import StepGeometry

    geom, specs = peg_grasp(mu=0.5)
    state = SimpleNamespace(
        contact_points_object=geom.contact_positions,
        contact_rotations=geom.contact_rotations,
        jacobians=tuple(geom.jacobians),
        object_rotation=geom.object_rotation,
    )
    g2 = StepGeometry.from_kinematic_state(state, geom.torque_limits)
    verts = peg_force_area(8)
    assert np.isclose(
        solve_step(g2, specs, verts, verts[0]).margin, solve_step(geom, specs, verts, verts[0]).margin
    )

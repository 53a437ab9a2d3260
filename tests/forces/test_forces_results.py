"""ForceResult content, infeasibility reporting (violations), batching by grip rank."""

import numpy as np

from dexlang.forces import ForceResult, solve_step, solve_steps
from dexlang.forces.examples import peg_force_area, peg_grasp
from dexlang.forces.methods import get_method, method_names, method_summary


def test_methods_registry_lists_every_builtin_without_importing_them():
    builtin = {"lp", "adaptive", "hooke-jeeves", "planning", "socp"}
    assert method_names()[0] == "lp"
    assert set(method_names()[: len(builtin)]) == builtin  # plug-ins (a test's own) come after them
    for name in method_names():
        assert get_method(name).name == name
        assert method_summary(name)


def test_result_fields():
    geom, specs = peg_grasp(mu=0.5)
    verts = peg_force_area(8)
    res = solve_step(geom, specs, verts, verts[3])
    assert isinstance(res, ForceResult)
    assert res.lambda_.shape == (3,) and res.forces_hand.shape == (3, 3) and res.torque_normal.shape == (3,)
    assert len(res.joint_torques) == 3 and res.joint_torques[0].shape == (3,)
    assert set(res.binding) == {"finger", "row", "row_name", "vertex"}
    assert res.feasible and res.violations == ()
    # the manipulation part balances the external wrench on its own; the rest is internal
    # (the peg's frame is the hand's here: positions about its origin, no rotation)
    assert res.manipulation_hand.shape == (3, 3)
    assert np.allclose(geom.object_rotation, np.eye(3))
    fp, fh = res.manipulation_hand, res.forces_hand - res.manipulation_hand
    np.testing.assert_allclose(fp.sum(axis=0), -res.external_wrench_hand[:3], atol=1e-12)
    np.testing.assert_allclose(
        np.cross(geom.contact_positions, fp).sum(axis=0), -res.external_wrench_hand[3:], atol=1e-12
    )
    np.testing.assert_allclose(fh.sum(axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.cross(geom.contact_positions, fh).sum(axis=0), 0.0, atol=1e-12)


def test_infeasible_is_a_result_with_the_violated_constraints():
    geom, specs = peg_grasp(mu=0.15, f_max=10.0)
    verts = peg_force_area(8)
    res = solve_step(geom, specs, verts, verts[0])
    assert not res.feasible and res.margin < 0
    assert "vertex" in res.message and "finger" in res.message and "best margin" in res.message
    assert res.violations
    names = {v.constraint for v in res.violations}
    assert res.binding["row_name"] in names
    # every violation's excess is the row's own value at its worst vertex, in newtons
    from dexlang.forces import prepare

    batch = prepare([geom], specs, verts, verts[0])
    f = -np.einsum("mj,kj->km", batch.g_star[0], batch.vertices[0]) + batch.n[0] @ res.lambda_
    raw = f @ batch.h[0].T - batch.gvec[0]  # (K + 1, rows)
    for v in res.violations:
        r = batch.layout.row[v.contact].start + list(specs[v.contact].kind.row_names()).index(v.constraint)
        assert v.unit == "N"
        assert np.isclose(v.excess, -raw[v.vertex, r], rtol=1e-9, atol=1e-12)
        assert np.isclose(v.excess, -raw[:, r].min(), rtol=1e-9, atol=1e-12)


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
    out = solve_steps([g3, g_line, g3], specs, verts, np.zeros((3, 6)))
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

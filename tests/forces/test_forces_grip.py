"""Grip matrix, generalised inverse, null space and equilibrium (report sec. 4.2-4.3)."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from dexlang.contacts import ContactSpec
from dexlang.forces import StepGeometry, solve_step
from dexlang.forces.examples import frame_from_normal, peg_force_area, peg_grasp, random_grasp
from dexlang.forces.grip import RCOND, ContactLayout, grip_length, grip_matrix, null_space, right_inverse
from dexlang.forces.internal_basis import internal_basis, pair_list
from dexlang.forces.transforms import wrench_transform
from dexlang.rotations import skew


def object_wrench_from_result(geom: StepGeometry, res) -> np.ndarray:
    """Wrench of the contacts on the object (object frame, about its origin), computed from the
    hand-frame forces by plain mechanics, independently of G."""
    f_obj = res.forces_hand @ geom.object_rotation  # A_oh^T F for each row
    m = np.cross(geom.contact_positions, f_obj).sum(axis=0)
    m = m + (geom.contact_rotations[:, :, 2] * res.torque_normal[:, None]).sum(axis=0)
    return np.concatenate([f_obj.sum(axis=0), m])


def test_skew_is_cross_product():
    rng = np.random.default_rng(0)
    r, v = rng.normal(size=(2, 3))
    assert np.allclose(skew(r) @ v, np.cross(r, v))


def test_wrench_transform_moves_moment_reference():
    # a force F at point p (frame a = translated, same axes) seen from b: moment p x F
    p = np.array([0.1, -0.2, 0.3])
    f = np.array([1.0, 2.0, -0.5])
    w_b = wrench_transform(np.eye(3), p) @ np.concatenate([f, np.zeros(3)])
    assert np.allclose(w_b, np.concatenate([f, np.cross(p, f)]))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), fno=st.integers(2, 5), sf=st.booleans())
def test_null_space_dimension_and_squeeze(seed, fno, sf):
    rng = np.random.default_rng(seed)
    models = ["SF" if (sf and i == 0) else "PF" for i in range(fno)]
    geom, specs = random_grasp(rng, fno, models)
    lay = ContactLayout.build(specs, geom.jno)
    pos, rot = geom.contact_positions[None], geom.contact_rotations[None]
    g = grip_matrix(pos, rot, specs)
    m = sum(s.cmod for s in specs)
    n, ndim = null_space(g)
    # generic contacts: rank 6 for fno >= 3 (5 for two PF contacts: the axis through them is free);
    # on a sphere three distinct points are never collinear, so well-separated contacts are
    # generic (seed 184 puts two PF contacts 0.4 mm apart: rightly a rank-5 grip)
    p = geom.contact_positions
    assume(min(np.linalg.norm(p[i] - p[j]) for i in range(fno) for j in range(i)) > 0.005)
    rank = 6 if (fno >= 3 or sf) else 5
    assert ndim == m - rank
    assert np.abs(g @ n).max() < 1e-12
    # every pairwise squeeze is internal: zero net wrench
    for i, j in pair_list(fno):
        f = np.zeros(m)
        e = geom.contact_positions[j] - geom.contact_positions[i]
        e /= np.linalg.norm(e)
        f[lay.col[i].start : lay.col[i].start + 3] = rot[0, i].T @ e
        f[lay.col[j].start : lay.col[j].start + 3] = -rot[0, j].T @ e
        assert np.abs(g[0] @ f).max() < 1e-12
    nb, name, nd2 = internal_basis(g, pos, rot, lay)
    assert nd2 == ndim
    assert name == ("pairwise-squeeze" if (not sf and fno in (2, 3, 4)) else "orthonormal")
    assert np.abs(g @ nb).max() < 1e-12
    assert np.linalg.matrix_rank(nb[0]) == ndim
    # with the rank the right inverse found (the batch's path), the same basis
    rank_g = right_inverse(g, column_scale=lay.column_scale, length=grip_length(pos))[1]
    nr, name_r, nd_r = internal_basis(g, pos, rot, lay, rank=rank_g)
    assert (name_r, nd_r) == (name, nd2)
    np.testing.assert_array_equal(nr, nb)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_right_inverse_and_rotation_invariance(seed):
    rng = np.random.default_rng(seed)
    geom, specs = random_grasp(rng, 3)
    g = grip_matrix(geom.contact_positions[None], geom.contact_rotations[None], specs)
    singular = np.linalg.svd(g[0], compute_uv=False)
    # a random draw can be a nearly degenerate grasp, which the rank threshold RCOND declares
    # rank-deficient on purpose (test_grip_rank_threshold): this property is about the others
    assume(singular[-1] > 10 * RCOND * singular[0])
    gs, rank = right_inverse(g)
    assert rank[0] == 6
    assert np.allclose(g[0] @ gs[0], np.eye(6), atol=1e-10)
    # spinning every contact frame about its normal leaves the wrench of a given physical force unchanged
    ang = rng.uniform(0, 2 * np.pi, 3)
    rz = np.array([[[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]] for a in ang])
    rot2 = geom.contact_rotations @ rz
    g2 = grip_matrix(geom.contact_positions[None], rot2[None], specs)
    f_obj = rng.normal(size=(3, 3))
    f1 = np.concatenate([geom.contact_rotations[i].T @ f_obj[i] for i in range(3)])
    f2 = np.concatenate([rot2[i].T @ f_obj[i] for i in range(3)])
    assert np.allclose(g[0] @ f1, g2[0] @ f2)


@pytest.mark.parametrize("method", ["lp", "hooke-jeeves", "planning", "socp"])
def test_equilibrium_of_reported_forces(method):
    rng = np.random.default_rng(5)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    aoh = q * np.sign(np.linalg.det(q))
    geom, specs = peg_grasp(mu=0.6, object_rotation=aoh)
    verts = peg_force_area(64, extra=True)
    actual = verts.mean(axis=0) + 0.3 * (verts[5] - verts.mean(axis=0))
    res = solve_step(geom, specs, verts, actual, method=method)
    assert res.feasible
    w_contacts = object_wrench_from_result(geom, res)
    scale = np.abs(res.forces_hand).max()
    assert np.abs(w_contacts + actual).max() <= 1e-9 * scale
    # external wrench reported in the hand frame, moment still about the object origin
    assert np.allclose(res.external_wrench_hand[:3], aoh @ actual[:3])
    assert np.allclose(res.external_wrench_hand[3:], aoh @ actual[3:])


def test_equilibrium_with_soft_fingers_and_point_contacts():
    rng = np.random.default_rng(11)
    geom, specs = random_grasp(rng, 4, ["SF", "PF", "P", "SF"], mu=0.8, f_max=20.0)
    w = np.array([[0.2, -0.1, 0.3, 0.002, 0.001, -0.003], [0.0, 0.0, -0.5, 0.0, 0.0, 0.0]])
    res = solve_step(geom, specs, w, w[0])
    assert res.lambda_basis == "orthonormal"
    w_c = object_wrench_from_result(geom, res)
    assert np.abs(w_c + w[0]).max() <= 1e-9 * max(1.0, np.abs(res.forces_hand).max())


def test_unbalanceable_wrench_is_reported_not_raised():
    # two PF contacts cannot resist a moment about the line through them
    pos = np.array([[0.02, 0, 0], [-0.02, 0, 0]])
    rots = np.array(
        [
            frame_from_normal(np.array([1.0, 0, 0]), np.array([0, 0, 1.0])),
            frame_from_normal(np.array([-1.0, 0, 0]), np.array([0, 0, 1.0])),
        ]
    )
    geom = StepGeometry(pos, rots, [np.zeros((6, 2)), np.zeros((6, 2))])
    specs = [ContactSpec("PF", 0.5, 0.0, 10.0)] * 2
    w = np.array([[0, 0, 0, 0.01, 0, 0.0]])
    res = solve_step(geom, specs, w, w[0])
    assert not res.feasible
    assert res.equilibrium_residual > 0.5
    assert "cannot balance" in res.message


def test_grip_rank_threshold():
    """Singular values of G below RCOND times the largest count as zero: a grip that could hold
    a wrench only with forces ~1/RCOND times larger is reported as unable to hold it."""
    rng = np.random.default_rng(0)
    geom, specs = random_grasp(rng, 3)
    g = grip_matrix(geom.contact_positions[None], geom.contact_rotations[None], specs)[0]
    u, sv, vt = np.linalg.svd(g)
    weak = (u * np.concatenate([sv[:5], [0.5 * RCOND * sv[0]]])) @ vt[:6]
    strong = (u * np.concatenate([sv[:5], [2.0 * RCOND * sv[0]]])) @ vt[:6]
    assert right_inverse(weak[None])[1][0] == 5
    assert right_inverse(strong[None])[1][0] == 6

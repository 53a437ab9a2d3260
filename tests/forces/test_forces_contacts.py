"""Contact models, cones, the force area (report sec. 4.1, 5, 6.1)."""

import numpy as np
import pytest

from dexlang.boxes import box_corners
from dexlang.contacts import ContactSpec
from dexlang.contacts.point_friction import linearised_mu
from dexlang.forces import prepare, solve_step
from dexlang.forces.examples import peg_force_area, peg_grasp, random_grasp
from dexlang.forces.force_area import interior_points


def in_true_cone(spec, f):
    return spec.kind.in_true_cone(spec, f)


def contact_forces_for(batch, lam, w):
    """Contact forces f = -G* w + N lambda for wrenches w (K, 6)."""
    return -np.einsum("mj,kj->km", batch.g_star[0], w) + batch.n[0] @ lam


def test_pyramid_is_inscribed_in_cone():
    rng = np.random.default_rng(0)
    spec = ContactSpec("PF", 0.7, 0.0, 5.0)
    fm, c = spec.kind.pyramid_rows(spec)
    f = rng.uniform([-4, -4, -5.5], [4, 4, 0.5], size=(20000, 3))
    in_pyr = (f @ fm.T >= c).all(axis=1)
    assert in_pyr.sum() > 1000
    assert in_true_cone(spec, f[in_pyr]).all()
    # the pyramid's corner direction touches the cone: |f_t| = mu' sqrt(2) |f_z| = mu |f_z|
    corner = np.array([linearised_mu(0.7), linearised_mu(0.7), -1.0])
    assert np.isclose(np.hypot(*corner[:2]), 0.7)


def test_sign_convention_pushing_is_negative_z():
    spec = ContactSpec("PF", 0.5, 0.0, 10.0)
    assert in_true_cone(spec, np.array([0.1, 0.0, -1.0]))
    assert not in_true_cone(spec, np.array([0.0, 0.0, 1.0]))  # pulling
    assert not in_true_cone(spec, np.array([0.0, 0.0, -11.0]))  # over f_max
    assert not in_true_cone(spec, np.array([0.6, 0.0, -1.0]))  # slipping
    sf = ContactSpec("SF", 0.5, 0.01, 10.0)
    assert in_true_cone(sf, np.array([0.0, 0.0, -2.0, 0.019]))
    assert not in_true_cone(sf, np.array([0.0, 0.0, -2.0, 0.021]))


def test_cone_distance_analytic():
    spec = ContactSpec("PF", 1.0, 0.0, 10.0)
    # normal force 2 N, tangential 1 N: side distance (1*2 - 1)/sqrt(2), bottom 8
    assert np.isclose(spec.kind.true_distance(spec, np.array([1.0, 0.0, -2.0])), 1 / np.sqrt(2))
    assert np.isclose(spec.kind.true_distance(spec, np.array([0.0, 0.0, -9.5])), 0.5)
    assert spec.kind.true_distance(spec, np.array([3.0, 0.0, -2.0])) == 0.0
    assert np.isclose(spec.kind.pyramid_distance(spec, np.array([0.0, 0.0, -9.5])), 0.5)


@pytest.mark.parametrize("nv", [8, 64])
def test_every_contact_in_cone_at_every_vertex_and_inside_hull(nv):
    geom, specs = peg_grasp(mu=0.5)
    verts = peg_force_area(nv, extra=(nv == 64))
    res = solve_step(geom, specs, verts, verts[0])
    assert res.feasible and res.margin > 0
    batch = prepare([geom], specs, verts, verts[0])
    rng = np.random.default_rng(3)
    pts = np.vstack([verts, interior_points(verts, 2000, rng)])
    f = contact_forces_for(batch, res.lambda_, pts)
    for i, spec in enumerate(specs):
        fi = f[:, 3 * i : 3 * i + 3]
        assert in_true_cone(spec, fi).all()
        fm, c = spec.kind.pyramid_rows(spec)
        # the vertices suffice: the linear rows hold (with the margin) at every interior point
        assert (fi @ fm.T - c >= 0).all()
        assert (-fi[:, 2] <= spec.f_max).all()
    # and the margin is attained at a vertex, not inside
    h, g = batch.h[0], batch.gvec[0]
    d_in = ((f @ h.T - g) / batch.system.norms[0]).min()
    d_v = ((f[:nv] @ h.T - g) / batch.system.norms[0]).min()
    assert np.isclose(d_v, res.margin, atol=1e-9)
    assert d_in >= d_v - 1e-9


def test_vertex_collapse_is_needed():
    """Check that the test above can fail: the internal force that is optimal for one
    vertex alone does not hold the whole area."""
    geom, specs = peg_grasp(mu=0.3, f_max=8.0)
    verts = peg_force_area(8)
    single = solve_step(geom, specs, verts[:1], verts[0])
    robust = solve_step(geom, specs, verts, verts[0])
    assert single.margin > robust.margin
    batch = prepare([geom], specs, verts, verts[0])
    f = contact_forces_for(batch, single.lambda_, verts)
    d = ((f @ batch.h[0].T - batch.gvec[0]) / batch.system.norms[0]).min()
    assert d < single.margin - 1e-6


def test_box_corners():
    v = box_corners(np.zeros(6), np.arange(1, 7))
    assert v.shape == (64, 6) and len(np.unique(v, axis=0)) == 64
    assert peg_force_area(8).shape == (8, 6)
    assert len(np.unique(peg_force_area(64), axis=0)) == 8


def test_duplicated_64_vertices_equal_8():
    geom, specs = peg_grasp(mu=0.5)
    a = solve_step(geom, specs, peg_force_area(8), np.zeros(6))
    b = solve_step(geom, specs, peg_force_area(64), np.zeros(6))
    assert np.isclose(a.margin, b.margin, atol=1e-12)


def test_contact_spec_validation():
    with pytest.raises(ValueError):
        ContactSpec("XX", 0.5, 0.0, 1.0)
    with pytest.raises(ValueError):
        ContactSpec("PF", -0.5, 0.0, 1.0)
    with pytest.raises(ValueError):
        ContactSpec("PF", 0.5, 0.0, 0.0)
    with pytest.raises(ValueError, match="mu_n > 0"):
        ContactSpec("SF", 0.5, 0.0, 1.0)


def test_random_grasps_contacts_in_cones():
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(30):
        geom, specs = random_grasp(rng, 3, mu=0.9, f_max=20.0)
        w = box_corners([-0.2, -0.2, -0.2, -0.002, -0.002, -0.002], [0.2, 0.2, 0.2, 0.002, 0.002, 0.002])
        res = solve_step(geom, specs, w, w[17])
        if not res.feasible:
            continue
        checked += 1
        for i, spec in enumerate(specs):
            assert in_true_cone(spec, res.contact_forces[i])
    assert checked >= 5

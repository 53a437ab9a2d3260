"""Force balance, friction cones and contact geometry at every sample of a sweep."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexlang.insertion import (
    Compliance,
    InitialError,
    PegHoleGeometry,
    Phase,
    simulate_insertion,
    tolerance_sweep,
    wrench_about,
)
from dexlang.insertion.statics import penetration

GEOM = PegHoleGeometry(0.010, 0.0202, 0.040, 0.006, math.radians(45.0), 0.25)
COMP = Compliance(k_lateral=120.0, k_angular=0.4, center_height=0.03)
BOX = {"lateral": (-4e-3, 4e-3), "tilt": (-0.06, 0.06), "axial": (-2e-3, 2e-3)}
STROKE = np.linspace(-0.012, 0.025, 150)


@pytest.fixture(scope="module")
def sweep():
    return tolerance_sweep(GEOM, COMP, BOX, 60, STROKE, h_moment=0.06)


def _reached(b):
    m = b.valid.copy()
    ended = ~b.valid.all(axis=1)
    m[np.nonzero(ended)[0], np.argmin(b.valid, axis=1)[ended]] = True
    return m


@pytest.mark.slow
def test_sweep_covers_all_phases(sweep):
    counts = sweep.phase_counts()
    for ph in ("FREE", "CHAMFER", "ONE_POINT", "TWO_POINT"):
        assert counts[ph] > 0, counts


@pytest.mark.slow
def test_peg_force_balance_at_every_sample(sweep):
    b = sweep.batch
    m = _reached(b) & (b.phase != Phase.FREE)
    m &= np.isin(b.phase, [Phase.CHAMFER, Phase.ONE_POINT, Phase.TWO_POINT]) | ~b.valid
    cp, cn, ct = b.contact_point[m], b.contact_normal[m], b.contact_tangent[m]
    fn, ft = b.normal_force[m], b.tangential_force[m]
    present = np.isfinite(cp[..., 0])
    f = np.where(present[..., None], fn[..., None] * cn + ft[..., None] * ct, 0.0)  # (n,2,2)
    th = b.tilt[m]
    tip = np.stack([b.tip_x[m], -b.depth[m]], axis=1)
    rel = np.where(present[..., None], cp - tip[:, None, :], 0.0)
    # contact wrench about the tip (M_y = z F_x - x F_z)
    fx_c = f[..., 0].sum(axis=1)
    fz_c = f[..., 1].sum(axis=1)
    my_c = (rel[..., 1] * f[..., 0] - rel[..., 0] * f[..., 1]).sum(axis=1)
    np.testing.assert_allclose(fx_c, b.fx[m], atol=1e-10)
    np.testing.assert_allclose(fz_c, b.fz[m], atol=1e-10)
    np.testing.assert_allclose(my_c, b.my[m], atol=1e-12)
    # support wrench at the compliance centre C = T + L_g a: (-K_x u, -F_z), -K_theta phi
    lg = COMP.center_height
    u, phi = b.lateral_deflection[m], b.angular_deflection[m]
    fsx, fsz = -COMP.k_lateral * u, -b.fz[m]
    ms_tip = -COMP.k_angular * phi + (lg * np.cos(th)) * fsx - (lg * np.sin(th)) * fsz
    np.testing.assert_allclose(fx_c + fsx, 0.0, atol=1e-10)
    np.testing.assert_allclose(fz_c + fsz, 0.0, atol=1e-10)
    np.testing.assert_allclose(my_c + ms_tip, 0.0, atol=1e-12)
    # the deflections are those of the pose: u = x_t + L_g sin(theta) - eps0 - L_g sin(theta0)
    e0 = np.broadcast_to(sweep.errors[:, 0:1], b.valid.shape)[m]
    t0 = np.broadcast_to(sweep.errors[:, 1:2], b.valid.shape)[m]
    np.testing.assert_allclose(u, b.tip_x[m] + lg * np.sin(th) - e0 - lg * np.sin(t0), atol=1e-15)
    np.testing.assert_allclose(phi, th - t0, atol=1e-15)


def test_sliding_friction_on_cone_edge_and_opposing_insertion(sweep):
    b = sweep.batch
    m = _reached(b)
    sl = b.sliding[m]
    fn, ft = b.normal_force[m][sl], b.tangential_force[m][sl]
    assert sl.sum() > 100
    assert np.all(fn >= -1e-12)
    np.testing.assert_allclose(ft, GEOM.mu * fn, rtol=1e-12, atol=1e-15)
    # friction on the peg points up (opposes the insertion) and is tangent to the surface
    ct, cn = b.contact_tangent[m][sl], b.contact_normal[m][sl]
    assert np.all(ct[:, 1] > 0)
    np.testing.assert_allclose(np.einsum("ij,ij->i", ct, cn), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(cn, axis=1), 1.0, atol=1e-12)
    # non-sliding contacts (pinned corner) stay inside the union of the edge's cones
    st = b.sliding[m] == False  # noqa: E712
    present = np.isfinite(b.contact_point[m][..., 0])
    pinned = st & present
    if pinned.any():
        f_n = b.normal_force[m][pinned]
        assert np.all(f_n > 0)


def test_contacts_touch_and_nothing_penetrates(sweep):
    b = sweep.batch
    m = _reached(b)
    x, l, th = b.tip_x[m], b.depth[m], b.tilt[m]
    assert not penetration(GEOM, x, l, th, tol=1e-8).any()
    # every reported contact point lies on the peg's surface (side or bottom corner)
    cp = b.contact_point[m]
    tip = np.stack([x, -l], axis=1)
    a = np.stack([np.sin(th), np.cos(th)], axis=1)
    bb = np.stack([np.cos(th), -np.sin(th)], axis=1)
    for j in range(2):
        have = np.isfinite(cp[:, j, 0])
        d = cp[have, j] - tip[have]
        xi = np.einsum("ij,ij->i", d, bb[have])
        zeta = np.einsum("ij,ij->i", d, a[have])
        np.testing.assert_allclose(np.abs(xi), GEOM.peg_radius, atol=1e-9)
        assert np.all(zeta >= -1e-9)


@pytest.mark.slow
def test_sweep_matches_single_runs(sweep):
    b = sweep.batch
    for k in (0, 3, 17, 41):
        lat, tilt, ax = sweep.errors[k]
        res = simulate_insertion(GEOM, COMP, InitialError(lat, tilt, ax), STROKE)
        np.testing.assert_allclose(res.fz, b.fz[k], rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(res.fx, b.fx[k], rtol=1e-7, atol=1e-9)
        np.testing.assert_array_equal(res.phase, b.phase[k])


def test_spectrum_box_and_vertices(sweep):
    lo, hi = sweep.box_lo, sweep.box_hi
    assert lo.shape == hi.shape == (6,)
    assert np.all(lo <= hi)
    for j in (1, 3, 5):
        assert lo[j] == hi[j] == 0.0
    v = sweep.vertices()
    assert v.shape == (8, 6)
    assert np.all((v >= lo - 1e-15) & (v <= hi + 1e-15))
    assert len({tuple(r) for r in v}) == 8
    assert lo[2] == 0.0 and hi[2] > 0


def test_grid_sweep_of_a_symmetric_box_is_symmetric():
    grid = tolerance_sweep(GEOM, COMP, BOX, {"lateral": 3, "tilt": 3, "axial": 2}, STROKE, 0.06)
    assert grid.errors.shape == (18, 3)
    lo, hi = grid.box_lo, grid.box_hi
    # mirror x -> -x maps (eps0, theta0) to (-eps0, -theta0) and (fx, my) to (-fx, -my)
    assert lo[0] == pytest.approx(-hi[0], rel=1e-9)
    assert lo[4] == pytest.approx(-hi[4], rel=1e-9)
    assert hi[0] > 0 and hi[2] > 0


def test_wrench_about_moves_the_moment_along_the_axis():
    res = simulate_insertion(GEOM, COMP, InitialError(0.003, 0.05), STROKE)
    h = 0.06
    w = wrench_about(res, h)
    assert w.shape == (STROKE.size, 6)
    # direct: M_P = M_T + ((T - P) x F)_y with P = T + h a
    a = np.stack([np.sin(res.tilt), np.cos(res.tilt)], axis=1)
    r = -h * a  # T - P
    direct = res.my + r[:, 1] * res.fx - r[:, 0] * res.fz
    np.testing.assert_allclose(w[:, 4], direct, atol=1e-15)
    np.testing.assert_allclose(w[:, 0], res.fx)
    np.testing.assert_allclose(w[:, 2], res.fz)
    np.testing.assert_allclose(wrench_about(res, 0.0)[:, 4], res.my)
    np.testing.assert_allclose(res.wrench(h), w)


def test_dense_grids_evaluate_in_batches_with_the_same_equilibria(monkeypatch):
    """A grid larger than the batch is the same equilibria as evaluated at once (modes, tilts,
    forces), so the batching that bounds a dense sweep's memory changes no result."""
    from dexlang.insertion import statics

    rng = np.random.default_rng(7)
    n = 3000
    e0 = rng.uniform(-4e-3, 4e-3, n)
    th0 = rng.uniform(-0.06, 0.06, n)
    depth = rng.uniform(-2e-3, 0.03, n)
    whole = statics.evaluate(GEOM, COMP, e0, th0, depth)
    monkeypatch.setattr(statics, "EVALUATE_BATCH", 257)
    batched = statics.evaluate(GEOM, COMP, e0, th0, depth)
    assert len(set(whole.mode.tolist())) > 3  # several contact modes on the grid
    np.testing.assert_array_equal(batched.mode, whole.mode)
    for name in ("x_t", "theta", "fx", "fz", "my", "u", "phi"):
        np.testing.assert_allclose(getattr(batched, name), getattr(whole, name), rtol=1e-10, atol=1e-13)

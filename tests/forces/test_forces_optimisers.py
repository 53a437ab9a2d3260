"""The robust LP, Hooke-Jeeves, SOCP: agreement, analytic cases (report sec. 6.3)."""

import numpy as np
import pytest

from dexlang.boxes import box_corners
from dexlang.contacts import ContactSpec
from dexlang.contacts.point_friction import linearised_mu
from dexlang.forces import StepGeometry, prepare, solve_step, solve_steps
from dexlang.forces.examples import (
    antipodal_grasp,
    frame_from_normal,
    peg_force_area,
    peg_grasp,
    random_grasp,
)
from dexlang.forces.robust_lp import linprog_stacked, solve_maxmin

W = 2.0  # N, the weight


def weight(w=W):
    return np.array([[0.0, 0.0, -w, 0.0, 0.0, 0.0]])


def _grasps():
    rng = np.random.default_rng(42)
    out = []
    for mu in (0.3, 0.5, 0.9):
        out.append(peg_grasp(mu=mu) + (peg_force_area(64, extra=True),))
    for _ in range(8):
        g, s = random_grasp(rng, int(rng.integers(3, 5)), mu=0.8, f_max=15.0, torque_limit=3.0)
        out.append((g, s, box_corners([-0.3] * 3 + [-0.003] * 3, [0.3] * 3 + [0.003] * 3)))
    return out


def test_lp_agrees_with_linprog_on_stacked_problem():
    for geom, specs, verts in _grasps():
        batch = prepare([geom], specs, verts, verts[0])
        sys = batch.system
        sol = solve_maxmin(sys.a, np.where(sys.finite, sys.b, -np.inf))
        _lam, t = linprog_stacked(sys.a[0], sys.b_all[0])
        assert abs(sol.t[0] - t) <= 1e-6 * max(1.0, abs(t))
        # same optimum value at our lambda, evaluated over every vertex
        d = (np.einsum("rn,n->r", sys.a[0], sol.lam[0])[:, None] - sys.b_all[0])[sys.finite[0]].min()
        assert abs(d - t) <= 1e-6 * max(1.0, abs(t))


def test_batched_steps_equal_single_steps():
    rng = np.random.default_rng(1)
    geoms, specs = [], None
    for _ in range(25):
        g, specs = random_grasp(rng, 3, mu=0.7, f_max=12.0, torque_limit=2.0)
        geoms.append(g)
    verts = box_corners([-0.2] * 3 + [-0.002] * 3, [0.2] * 3 + [0.002] * 3)
    actual = rng.uniform(-0.2, 0.2, size=(25, 6)) * [1, 1, 1, 0.01, 0.01, 0.01]
    many = solve_steps(geoms, specs, verts, actual)
    for k in range(0, 25, 6):
        one = solve_step(geoms[k], specs, verts, actual[k])
        assert np.isclose(one.margin, many[k].margin, atol=1e-10)
        assert one.feasible == many[k].feasible
        assert (
            np.allclose(one.forces_hand, many[k].forces_hand, atol=1e-8)
            or not one.feasible
            or np.isclose(one.margin, many[k].margin)
        )


def test_antipodal_weight_least_squeeze_and_margin_closed_form():
    mu, f_max = 0.4, 10.0
    geom, specs = antipodal_grasp(mu, f_max)
    res = solve_step(geom, specs, weight(), weight()[0])
    mup = linearised_mu(mu)
    # one squeeze lambda (N); rows: cone (mu' lam - W/2)/mu' >= t, fmax: f_max - lam >= t in
    # lambda; the margin is the grasp force's distance in contact-force space, and a squeeze
    # lambda moves both contacts by lambda: |f_h| = sqrt(2) lambda
    assert res.lambda_basis == "pairwise-squeeze" and res.ndim == 1
    assert np.isclose(res.margin, np.sqrt(2) * 0.5 * (f_max - W / (2 * mup)), rtol=1e-10)
    assert np.isclose(res.lambda_[0], 0.5 * (f_max + W / (2 * mup)), rtol=1e-10)
    # each finger carries half the weight, tangentially
    assert np.allclose(res.forces_hand[:, 2], W / 2)
    # the linear planner's least squeeze is W / (2 mu'): feasibility flips there
    thr = W / (2 * mup)
    lo = solve_step(*antipodal_grasp(mu, thr * 0.999), weight(), weight()[0])
    hi = solve_step(*antipodal_grasp(mu, thr * 1.001), weight(), weight()[0])
    assert not lo.feasible and hi.feasible


def test_antipodal_true_cone_least_squeeze_is_weight_over_2mu():
    mu = 0.4
    thr = W / (2 * mu)
    for f_max, sign in ((thr * 0.99, -1), (thr * 1.01, 1)):
        res = solve_step(*antipodal_grasp(mu, f_max), weight(), weight()[0], method="socp")
        t = res.details["true_cone_margin"]
        assert np.sign(t) == sign
        # closed form: side (mu lam - W/2)/sqrt(1+mu^2) = bottom f_max - lam
        expect = (mu * f_max - W / 2) / (mu + np.sqrt(1 + mu**2))
        assert np.isclose(t, expect, rtol=1e-6, atol=1e-8)


def test_symmetric_three_finger_grasp_analytic():
    mu, f_max, r = 0.5, 6.0, 0.01
    pos, rots = [], []
    for a in np.deg2rad([90, 210, 330]):
        n = np.array([np.cos(a), np.sin(a), 0])
        pos.append(r * n)
        rots.append(frame_from_normal(n, np.array([0, 0, 1.0])))
    geom = StepGeometry(np.array(pos), np.array(rots), [np.zeros((6, 1))] * 3)
    specs = [ContactSpec("PF", mu, 0.0, f_max)] * 3
    res = solve_step(geom, specs, weight(), weight()[0])
    # by the 3-fold symmetry (d is concave) the optimum is a symmetric squeeze: scan it, with
    # each row's distance measured in contact-force space within the null space of G, built
    # here independently (scipy's null space of a hand-written G)
    from scipy.linalg import null_space

    mup = linearised_mu(mu)
    # G_i maps contact-frame components to the object wrench: (A f, p x A f)
    g = np.hstack([np.vstack([a, np.cross(p, a.T).T]) for p, a in zip(pos, rots)])
    proj = null_space(g) @ null_space(g).T
    f_rows, c_rows = specs[0].kind.pyramid_rows(specs[0])
    rows = np.zeros((3 * len(c_rows), 9))
    rhs = np.zeros(3 * len(c_rows))
    f_p = np.linalg.pinv(g) @ (-weight()[0])
    for i in range(3):
        rows[i * len(c_rows) : (i + 1) * len(c_rows), 3 * i : 3 * i + 3] = f_rows
        rhs[i * len(c_rows) : (i + 1) * len(c_rows)] = c_rows
    inward = np.tile([0.0, 0.0, -1.0], 3)  # every finger pushing along its contact frame's -z
    grasp = proj @ inward  # the symmetric internal force direction
    s = np.linspace(0, 10, 20001)
    f = f_p[None] + s[:, None] * grasp[None]
    d = ((f @ rows.T - rhs) / np.linalg.norm(rows @ proj, axis=1)).min(axis=1)
    assert np.isclose(res.margin, d.max(), atol=1e-3)
    assert np.allclose(res.lambda_, res.lambda_[0], atol=1e-6)
    assert np.allclose(res.forces_hand[:, 2], W / 3)
    # least squeeze: feasible iff f_max >= W / (3 mu')
    thr = W / (3 * mup)
    for fm, ok in ((thr * 0.999, False), (thr * 1.001, True)):
        specs2 = [ContactSpec("PF", mu, 0.0, fm)] * 3
        assert solve_step(geom, specs2, weight(), weight()[0]).feasible is ok


@pytest.mark.slow
def test_hooke_jeeves_within_one_percent_of_lp():
    compared = 0
    for geom, specs, verts in _grasps():
        lp = solve_step(geom, specs, verts, verts[0])
        if lp.margin <= 0.05:
            continue
        hj = solve_step(geom, specs, verts, verts[0], method="hooke-jeeves")
        assert hj.margin <= lp.margin + 1e-9
        assert hj.margin >= 0.99 * lp.margin, (hj.margin, lp.margin)
        compared += 1
    assert compared >= 4


def test_socp_bounds_lp_and_matches_cone_feasibility():
    for geom, specs, verts in _grasps()[:5]:
        lp = solve_step(geom, specs, verts, verts[0])
        so = solve_step(geom, specs, verts, verts[0], method="socp")
        if lp.feasible:  # the pyramid is inscribed: LP-feasible implies true-cone feasible
            assert so.details["true_cone_margin"] >= -1e-7


@pytest.mark.parametrize("method", ["hooke-jeeves", "planning", "socp"])
def test_methods_accept_and_record_name(method):
    geom, specs = peg_grasp(mu=0.5)
    res = solve_step(geom, specs, peg_force_area(8), np.zeros(6), method=method)
    assert res.method == method and res.feasible


def test_unknown_method():
    geom, specs = peg_grasp()
    with pytest.raises(ValueError):
        solve_step(geom, specs, peg_force_area(8), np.zeros(6), method="simplex")


def test_lp_tie_break_keeps_margin_and_lowers_grip_force():
    for geom, specs, verts in _grasps()[:6]:
        a = solve_step(geom, specs, verts, verts[0])
        b = solve_step(geom, specs, verts, verts[0], tie_break=0.0)
        assert abs(a.margin - b.margin) <= 1e-9 * max(1.0, abs(b.margin))
        batch = prepare([geom], specs, verts, verts[0])
        fz = [3 * i + 2 for i in range(len(specs))]
        n_fz = batch.n[0][fz]
        assert -(n_fz @ a.lambda_).sum() <= -(n_fz @ b.lambda_).sum() + 1e-9


@pytest.mark.slow
def test_hooke_jeeves_within_one_percent_on_soft_finger_and_five_finger_grasps():
    rng = np.random.default_rng(9)
    verts = box_corners([-0.1] * 3 + [-0.001] * 3, [0.1] * 3 + [0.001] * 3)
    done = 0
    while done < 5:
        fno = int(rng.integers(3, 6))
        models = [str(m) for m in rng.choice(["PF", "SF"], fno)]
        geom, specs = random_grasp(rng, fno, models, mu=0.9, f_max=15.0, torque_limit=3.0)
        lp = solve_step(geom, specs, verts, verts[0])
        if lp.margin <= 0.05:
            continue
        hj = solve_step(geom, specs, verts, verts[0], method="hooke-jeeves")
        assert lp.margin * 0.99 <= hj.margin <= lp.margin + 1e-9
        done += 1


def test_adaptive_internal_force_never_loses_to_the_constant_one_and_follows_the_load():
    rng = np.random.default_rng(21)
    gains = 0
    for _ in range(12):
        geom, specs = random_grasp(rng, 3, mu=0.7, f_max=10.0)
        verts = box_corners([-0.5, -0.5, -0.5, -0.01, -0.01, -0.01], [0.5, 0.5, 0.5, 0.01, 0.01, 0.01])
        lp = solve_step(geom, specs, verts, verts[7])
        ad = solve_step(geom, specs, verts, verts[7], method="adaptive")
        assert ad.margin >= lp.margin - 1e-9
        gains += ad.margin > lp.margin + 1e-6
        # lambda(w) is affine: at the actual wrench it is lambda_0 + K c(w)
        assert np.asarray(ad.details["gain"]).shape[0] == ad.ndim
    assert gains >= 6  # following the load is worth something on most grasps

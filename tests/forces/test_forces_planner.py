"""The report's sec. 5 grasp force planner against the LP and analytic cases."""

import numpy as np
import pytest

from dexlang.forces import prepare, solve_step
from dexlang.forces.examples import antipodal_grasp, peg_force_area, peg_grasp
from dexlang.forces.methods.planning import (
    applicable_candidates,
    planner_tables,
    security_search,
    stability,
    stability_search,
)


def _cases():
    out = []
    for mu in (0.05, 0.2, 0.3, 0.5, 0.8):
        for fm in (1.0, 3.0, 8.0, 15.0):
            out.append(peg_grasp(mu=mu, f_max=fm) + (peg_force_area(8),))
    for mu in (0.1, 0.3, 0.6):
        for fm in (1.0, 4.0):
            g, s = antipodal_grasp(mu, fm)
            out.append((g, s, np.array([[0, 0, -1.0, 0, 0, 0], [0.2, 0, -1.0, 0, 0, 0.0]])))
    return out


@pytest.mark.slow
def test_planner_and_lp_agree_on_feasibility():
    agree = {True: 0, False: 0}
    for geom, specs, verts in _cases():
        lp = solve_step(geom, specs, verts, verts[0])
        if abs(lp.margin) < 0.03 * specs[0].f_max:
            continue  # too close to call on the planner's grid
        pl = solve_step(geom, specs, verts, verts[0], method="planning", cone="pyramid")
        assert pl.feasible == lp.feasible, (specs[0], lp.margin)
        agree[lp.feasible] += 1
    assert agree[True] >= 5 and agree[False] >= 5


@pytest.mark.slow
def test_true_cone_planner_success_implies_true_cone_feasible():
    for geom, specs, verts in _cases()[::2]:
        pl = solve_step(geom, specs, verts, verts[0], method="planning")
        so = solve_step(geom, specs, verts, verts[0], method="socp")
        if pl.feasible:
            assert so.details["true_cone_margin"] >= pl.details["stability"] - 1e-7
        batch = prepare([geom], specs, verts, verts[0])
        f_p = -(batch.g_star[0] @ verts.T).T
        f_h = batch.n[0] @ pl.lambda_
        psi = stability(batch, f_p + f_h)
        assert (psi > 0).all() == pl.feasible or not pl.feasible


def test_security_search_finds_least_squeeze_weight_over_2mu():
    mu, f_max, weight = 0.4, 10.0, 2.0
    geom, specs = antipodal_grasp(mu, f_max)
    w = np.array([[0.0, 0.0, -weight, 0.0, 0.0, 0.0]])
    batch = prepare([geom], specs, w, w[0])
    tb = planner_tables(batch, grid=4001)
    idx = security_search(tb, 0.0)
    assert idx[0] >= 0
    lam = tb.lam[idx[0], 0]
    step = (tb.box[0, 1] - tb.box[0, 0]) / 4000
    assert abs(lam - weight / (2 * mu)) <= step + 1e-12  # least squeeze W / (2 mu), true cones
    # the most stable one (Omega > 0): side distance = bottom distance
    j = stability_search(tb, 0.0)[0]
    lam_s = tb.lam[j, 0]
    expect = (f_max * np.sqrt(1 + mu**2) + weight / 2) / (mu + np.sqrt(1 + mu**2))
    assert abs(lam_s - expect) <= step + 1e-12


def test_rule1_mask_is_convex_intervals():
    geom, specs = peg_grasp(mu=0.5)
    batch = prepare([geom], specs, peg_force_area(8), peg_force_area(8)[0])
    lam, f_h, box = applicable_candidates(batch, grid=15)
    assert len(lam) > 0
    # per alpha0, the applicable beta values form one contiguous run of grid values (an interval)
    grid_b = np.linspace(box[1, 0], box[1, 1], 15)
    for a0 in np.unique(lam[:, 0]):
        bs = np.unique(lam[lam[:, 0] == a0, 1])
        pos = np.searchsorted(grid_b, bs - 1e-12)
        assert np.all(np.diff(pos) == 1)
    # every applicable grasp force is internal (zero net wrench)
    assert np.abs(batch.g[0] @ f_h.T).max() < 1e-10


def test_planner_vectorised_over_vertices_matches_loop():
    geom, specs = peg_grasp(mu=0.5)
    verts = peg_force_area(8)
    batch = prepare([geom], specs, verts, verts[0])
    tb = planner_tables(batch, grid=9)
    for k in range(len(verts)):
        f_p = -(batch.g_star[0] @ verts[k])
        direct = stability(batch, tb.f_h + f_p[None])
        assert np.allclose(direct, tb.psi[:, k])


def test_a_single_wrench_gets_a_secure_grip_not_the_least_one():
    """Rule 4's stability factor: with one wrench (a free move carrying its weight) the report's
    interval search alone would drive psi0 to 0 and return the least grip that holds at all;
    the planner keeps at least half the attainable stability, and its grip is secure by the
    LP's measure too (within a factor two of the optimum margin)."""
    geom, specs = peg_grasp(mu=0.4, f_max=10.0)
    weight = np.array([[0.0, 0.0, -0.49, 0.0, 0.0, 0.0]])
    pl = solve_step(geom, specs, weight, weight[0], method="planning")
    lp = solve_step(geom, specs, weight, weight[0])
    assert pl.feasible
    psi_max = pl.details["stability_interval"][1]
    assert pl.details["stability"] >= 0.5 * psi_max > 0
    assert pl.margin >= 0.4 * lp.margin
    unfloored = solve_step(geom, specs, weight, weight[0], method="planning", min_stability=0.0)
    assert unfloored.details["stability"] < 0.1 * psi_max  # the report's search as printed

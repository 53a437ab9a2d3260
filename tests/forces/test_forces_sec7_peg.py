"""The report's sec. 7 peg-in-hole case with a Karlsruhe-like three-finger grasp.

Setup (built in :func:`dexlang.forces.examples.peg_grasp`): three PF contacts at 90, 210 and
330 deg around a cylinder peg of radius 10 mm, axis = object z, in the plane z = 0 through the
object origin; contact frames z = outward normal, x = peg axis.  mu = 0.4, f_max = 10 N
(chosen so that the stability bound psi_max lands near the report's 1100 mN; the report states
neither), torque limits +-5 N m (not binding), Karlsruhe fingers (sec. 7 links and base
orientations) for the Jacobians.  Force area (object frame): fx in [0, 0.55] N,
fz in [0, 0.32] N, my in [-0.033, 0] N m; 8 vertices, the 2^6 = 64 box (same hull), and 64
with small extra ranges fy in +-0.02 N, mx, mz in +-0.001 N m.

Results (lambda in the pairwise-squeeze basis, pairs (1,2), (1,3), (2,3), mN):

==================  ======================  ============  =========================
area                sec. 5 planner lambda   psi_max       LP lambda (margin)
==================  ======================  ============  =========================
8 vertices          (4464, 4464, 4558)      1033 mN       (3471, 3723, 6065) (1671)
64 (duplicates)     identical to 8          1033 mN       identical to 8
64 (extra ranges)   (4452, 4481, 4552)      1004 mN       (3481, 3733, 6123) (1594)
==================  ======================  ============  =========================

True cones (SOCP): best stability over the area 1303 mN (8) / 1278 mN (64 extra) at
lambda ~ (4830, 4930, 4930) mN.  The interval search at accuracy eps0 = 0.01 (read as 1 % of
the interval, or as 0.01 N absolute: both 7 bisections; read as 0.01 mN: 17 bisections; the
same lambda every time): every bisection step fails (the mean of the per-vertex most secure
forces never compensates the whole area at that stability), so the interval shrinks onto
psi_max and f_h,opt stays the most stable grasp force.

Comparison with the report's (5400, 6300, 5200) mN and stability interval [0, 1100]:
same order and size (4-6 N per pair, 13-14 N in total against the report's 16.9 N) because
the load is dominated by my = -0.033 N m acting on a 10 mm grip radius: it needs about
3.3 N of differential friction along the peg axis, i.e. ~3.3 N / mu of normal force.  The
differences: the report gives neither mu, f_max, the contact angles nor the object origin
(the lever arm of my); its most-stable search *failed* ("on the strength of the defined
friction conditions") and its interval search then found a less stable, more secure force,
whereas with our parameters the most stable search succeeds and the bisection keeps it; and
the LP optimises a different criterion (the row-normalised distance to the linearised
pyramid with mu' = mu/sqrt 2, sec. 6; ties broken towards the least grip force), which loads
the pair (2,3) hardest: its contacts sit at x = -+8.7 mm and carry the moment my by axial
friction (contact 1, at x = 0, has no lever arm for it), much like the report's uneven
6300 mN entry.
"""

import numpy as np
import pytest

from dexlang.forces import solve_step
from dexlang.forces.examples import peg_force_area, peg_grasp

MU, FMAX = 0.4, 10.0


@pytest.fixture(scope="module")
def runs():
    geom, specs = peg_grasp(mu=MU, f_max=FMAX)
    out = {}
    for key, verts in (
        ("8", peg_force_area(8)),
        ("64", peg_force_area(64)),
        ("64x", peg_force_area(64, extra=True)),
    ):
        out[key] = {
            m: solve_step(geom, specs, verts, verts[-1], method=m, eps0=0.01)
            if m == "planning"
            else solve_step(geom, specs, verts, verts[-1], method=m)
            for m in ("planning", "lp", "socp", "hooke-jeeves")
        }
    return out


def test_stability_interval_and_interval_search(runs):
    for key in ("8", "64x"):
        p = runs[key]["planning"]
        assert p.feasible and p.lambda_basis == "pairwise-squeeze"
        lo, hi = p.details["stability_interval"]
        assert lo == 0.0 and 0.8 < hi < 1.2  # N; report: [0, 1100] mN
        assert hi < MU * FMAX  # the report's bound psi_max < mu_t f_max
        f_lo, f_hi = p.details["final_interval"]
        assert f_hi - f_lo < 0.01 * hi  # accuracy eps0 = 0.01
        assert np.all((p.lambda_ > 4.0) & (p.lambda_ < 5.0))  # N, squeezes
        # the true-cone optimum bounds the planner's stability from above
        assert runs[key]["socp"].details["true_cone_margin"] >= hi - 1e-9


def test_64_duplicate_vertices_equal_8(runs):
    for m in ("planning", "lp"):
        assert np.allclose(runs["8"][m].lambda_, runs["64"][m].lambda_, atol=1e-9)


def test_lp_and_hj_on_peg(runs):
    for key in ("8", "64x"):
        lp, hj = runs[key]["lp"], runs[key]["hooke-jeeves"]
        assert lp.feasible and 1.55 < lp.margin < 1.75  # N, distance of f_h in contact space
        assert hj.margin >= 0.99 * lp.margin
        # the contacts balance the actual wrench: forces sum to -f_ext (hand = object frame here)
        actual = (peg_force_area(8) if key == "8" else peg_force_area(64, extra=True))[-1]
        assert np.allclose(lp.forces_hand.sum(axis=0), -actual[:3], atol=1e-9)
        assert np.allclose(lp.external_wrench_hand, actual)


def test_margin_and_forces_do_not_depend_on_the_internal_force_basis(runs):
    """The margin is a distance of the grasp force in contact-force space: the squeeze and the
    orthonormal bases of the null space give the same optimum and the same contact forces."""
    geom, specs = peg_grasp(mu=MU, f_max=FMAX)
    verts = peg_force_area(8)
    squeeze = solve_step(geom, specs, verts, verts[-1])
    ortho = solve_step(geom, specs, verts, verts[-1], basis="orthonormal")
    assert squeeze.lambda_basis == "pairwise-squeeze" and ortho.lambda_basis == "orthonormal"
    assert ortho.margin == pytest.approx(squeeze.margin, rel=1e-9)
    np.testing.assert_allclose(ortho.forces_hand, squeeze.forces_hand, atol=1e-9)

"""A peg corner pinned on the mouth edge (chamfer phase) is pushed only within the edge's
friction cone: between the wall's and the chamfer's normals, widened by atan(mu)."""

import math

import numpy as np
import pytest

from dexlang.insertion import Compliance, InitialError, PegHoleGeometry, Phase, simulate_insertion

pytestmark = pytest.mark.slow


def test_pinned_corner_reactions_lie_in_the_edge_cone():
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(300):
        r = rng.uniform(0.005, 0.012)
        c = rng.uniform(0.005, 0.03)
        alpha = rng.uniform(np.deg2rad(20), np.deg2rad(65))
        mu = rng.uniform(0.05, 0.5)
        geom = PegHoleGeometry(r, 2 * r / (1 - c), 0.04, rng.uniform(0.002, 0.006), alpha, mu)
        comp = Compliance(rng.uniform(50, 500), rng.uniform(0.05, 5), rng.uniform(0, 0.15))
        error = InitialError(rng.uniform(-0.9, 0.9) * geom.capture_range, rng.uniform(-0.08, 0.08))
        res = simulate_insertion(geom, comp, error, np.linspace(-(geom.chamfer_height + 0.002), 0.01, 80))
        point = res.contact_point[:, 0]
        pinned = (
            np.isclose(np.abs(point[:, 0]), geom.hole_radius, atol=1e-9)
            & np.isclose(point[:, 1], 0.0, atol=1e-9)
            & res.valid
            & (res.phase == Phase.CHAMFER)
        )
        for k in np.nonzero(pinned)[0]:
            checked += 1
            assert math.atan2(abs(res.fx[k]), res.fz[k]) >= math.pi / 2 - alpha - math.atan(mu) - 1e-6
    assert checked > 0  # the mode occurs in the sample

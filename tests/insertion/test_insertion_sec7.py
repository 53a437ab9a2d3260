"""The report's sec. 7 tolerance sweep and the API the integrator relies on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexlang.errors import PhysicsError
from dexlang.insertion import (
    SEC7_BOX,
    SEC7_H_MOMENT,
    SEC7_REPORT_BOX,
    Compliance,
    InitialError,
    Phase,
    sec7_compliance,
    sec7_depths,
    sec7_geometry,
    sec7_sweep,
    simulate_insertion,
    tolerance_sweep,
)


@pytest.fixture(scope="module")
def sec7():
    return sec7_sweep(runs=40, n_depths=80)


def test_sec7_spectrum_matches_the_report(sec7):
    lo, hi = sec7.box_lo, sec7.box_hi
    rlo, rhi = SEC7_REPORT_BOX
    assert len(sec7.jammed_runs) == 0
    # magnitudes within 10 % of the report's force area
    assert hi[0] == pytest.approx(rhi[0], rel=0.10)
    assert hi[2] == pytest.approx(rhi[2], rel=0.10)
    assert -lo[4] == pytest.approx(-rlo[4], rel=0.10)
    assert lo[2] == 0.0
    # the report's one-sided quadrant: fx >= 0 goes with my <= 0 (moment about the centre)
    w = sec7.spectrum
    push = w[:, 0] > 0.05
    assert np.all(w[push, 4] < 0)


def test_sec7_half_box_is_the_reports_quadrant():
    g = sec7_geometry()
    box = dict(SEC7_BOX)
    box["lateral"] = (-5e-3, 0.0)
    res = tolerance_sweep(g, sec7_compliance(), box, 24, sec7_depths(80, g), SEC7_H_MOMENT)
    lo, hi = res.box_lo, res.box_hi
    assert hi[0] == pytest.approx(0.55, rel=0.10) and lo[0] > -0.05
    assert hi[2] == pytest.approx(0.32, rel=0.10)
    assert lo[4] == pytest.approx(-0.033, rel=0.10) and hi[4] < 0.005


def test_sec7_clearance_is_above_the_wedging_tilt():
    g = sec7_geometry()
    assert g.wedging_tilt > max(abs(t) for t in SEC7_BOX["tilt"])
    assert g.capture_range > SEC7_BOX["lateral"][1]


def test_runs_grid_and_validation():
    g = sec7_geometry()
    c = sec7_compliance()
    d = sec7_depths(30, g)
    res = tolerance_sweep(g, c, {"lateral": (-1e-3, 1e-3)}, {"lateral": 5}, d)
    assert res.errors.shape == (5, 3)
    np.testing.assert_allclose(res.errors[:, 0], np.linspace(-1e-3, 1e-3, 5))
    assert res.vertices().shape[0] == 2 ** int(np.sum(res.box_hi - res.box_lo > 1e-12))
    with pytest.raises(PhysicsError, match="unknown sweep axis"):
        tolerance_sweep(g, c, {"yaw": (0, 1)}, 4, d)
    with pytest.raises(PhysicsError, match="corners"):
        tolerance_sweep(g, c, SEC7_BOX, 4, d)
    with pytest.raises(PhysicsError, match="non-decreasing"):
        simulate_insertion(g, c, InitialError(0, 0), d[::-1])
    with pytest.raises(PhysicsError):
        Compliance(0.0, 1.0, 0.0)
    with pytest.raises(PhysicsError):
        type(g)(0.01, 0.019, 0.04, 0.005, math.radians(45), 0.1)


def test_reaching_the_bottom_ends_inserted():
    g = sec7_geometry()
    d = np.linspace(-0.02, 0.05, 141)
    res = simulate_insertion(g, sec7_compliance(), InitialError(2e-3, 0.05), d, insertion_speed=0.01)
    assert res.inserted and res.event is None and not res.jammed
    k = int(np.argmax(res.phase == Phase.INSERTED))
    assert not res.valid[k] and res.valid[k - 1]
    assert np.all(res.phase[k:] == Phase.INSERTED)
    lowest = res.depth[k:] + g.peg_radius * np.abs(np.sin(res.tilt[k:]))
    np.testing.assert_allclose(lowest, g.hole_depth, atol=1e-8)
    np.testing.assert_allclose(res.time, (d - d[0]) / 0.01)

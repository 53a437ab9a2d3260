"""Whitney's published relations, checked against the quasi-static insertion simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dexlang.errors import PhysicsError
from dexlang.insertion import (
    Compliance,
    InitialError,
    PegHoleGeometry,
    Phase,
    jamming_parallelogram,
    simulate_insertion,
)

GEOM = PegHoleGeometry(
    peg_radius=0.010,
    hole_diameter=0.0202,
    hole_depth=0.040,
    chamfer_width=0.006,
    chamfer_angle=math.radians(45.0),
    mu=0.2,
)
STROKE = np.linspace(-0.010, 0.030, 401)


def first(phase_arr: np.ndarray, phase: Phase) -> int:
    idx = np.nonzero(phase_arr == phase)[0]
    assert idx.size, f"phase {phase.name} never reached"
    return int(idx[0])


# --------------------------------------------------------------------------- two-point onset
@settings(max_examples=12, deadline=None)
@given(
    theta0=st.floats(0.01, 0.045),
    clearance=st.floats(0.1e-3, 0.4e-3),
    sign=st.sampled_from([1.0, -1.0]),
)
def test_two_point_contact_begins_where_l_theta_equals_cD(theta0, clearance, sign):
    geom = PegHoleGeometry(0.010, 0.020 + clearance, 0.100, 0.004, math.radians(45), 0.1)
    # stiff angular support about the tip: the tilt stays close to theta0 in one-point contact
    comp = Compliance(k_lateral=50.0, k_angular=200.0, center_height=0.0)
    cD = geom.clearance_ratio * geom.hole_diameter
    l2_expected = cD / theta0
    s = np.linspace(-0.002, 1.5 * l2_expected, 3001)
    res = simulate_insertion(geom, comp, InitialError(0.0, sign * theta0), s)
    assert res.event is None or res.event.depth > l2_expected
    k = first(res.phase, Phase.TWO_POINT)
    assert res.phase[k - 1] == Phase.ONE_POINT
    step = s[1] - s[0]
    # onset between samples k-1 and k; at the onset l * theta = c D
    assert res.depth[k - 1] * abs(res.tilt[k - 1]) < cD * (1 + 1e-3)
    assert res.depth[k] * abs(res.tilt[k]) == pytest.approx(cD, rel=2e-3)
    assert abs(res.depth[k] - l2_expected) < 0.02 * l2_expected + 2 * step
    # and theta = c D / l from then on (small angles)
    tp = res.phase == Phase.TWO_POINT
    np.testing.assert_allclose(np.abs(res.tilt[tp]) * res.depth[tp], cD, rtol=5e-3)
    # one-point contact began where the side first reaches the mouth edge: exactly
    # l tan(theta) = R - r / cos(theta), i.e. l theta = c D / 2 up to r theta^2 / 2
    k1 = first(res.phase, Phase.ONE_POINT)
    assert res.phase[k1 - 1] == Phase.FREE
    r, R = geom.peg_radius, geom.hole_radius
    l1 = (R - r / math.cos(theta0)) / math.tan(theta0)
    dl = 2e-9 / theta0  # the 1e-9 m contact tolerance, seen along the depth
    assert res.depth[k1 - 1] < l1 + dl and l1 <= res.depth[k1] + dl
    assert l1 * theta0 == pytest.approx(cD / 2, abs=r * theta0**2)


# ------------------------------------------------------------------------------- wedging
@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("factor, wedges", [(1.25, True), (0.8, False)])
def test_wedging_only_above_c_over_mu(factor, wedges, sign):
    comp = Compliance(k_lateral=50.0, k_angular=200.0, center_height=0.0)
    theta0 = factor * GEOM.wedging_tilt
    res = simulate_insertion(GEOM, comp, InitialError(0.0, sign * theta0), STROKE)
    if wedges:
        assert res.event is not None and res.event.kind == "wedge"
        assert res.event.phase == Phase.TWO_POINT
        assert res.event.depth / GEOM.hole_diameter < GEOM.mu
        assert abs(res.event.tilt) > GEOM.wedging_tilt
        assert res.jammed and not res.valid[-1]
        assert np.all(res.phase[~res.valid] == Phase.WEDGED)
        assert "wedged" in res.event.message
    else:
        assert res.event is None
        assert np.any(res.phase == Phase.TWO_POINT)
        k = first(res.phase, Phase.TWO_POINT)
        assert res.depth[k] / GEOM.hole_diameter > GEOM.mu
        assert res.valid.all()


# ---------------------------------------------------------------- insertion force profile
def test_insertion_force_rises_in_one_point_and_jumps_at_two_point():
    comp = Compliance(k_lateral=100.0, k_angular=0.3, center_height=0.0)
    s = np.linspace(-0.005, 0.012, 1701)
    res = simulate_insertion(GEOM, comp, InitialError(0.0, 0.04), s)
    one = np.nonzero(res.phase == Phase.ONE_POINT)[0]
    assert one.size > 20
    fz1 = res.fz[one]
    assert np.all(np.diff(fz1) > 0), "insertion force must rise through one-point contact"
    k = first(res.phase, Phase.TWO_POINT)
    slope_one = (res.fz[one[-1]] - res.fz[one[-10]]) / (res.depth[one[-1]] - res.depth[one[-10]])
    slope_two = (res.fz[k + 3] - res.fz[k]) / (res.depth[k + 3] - res.depth[k])
    assert slope_two > 50 * slope_one, (slope_one, slope_two)
    # a millimetre into two-point contact the force is many times the one-point peak
    k1mm = np.searchsorted(res.depth, res.depth[k] + 1e-3)
    assert res.fz[k1mm] > 20 * fz1.max()


# -------------------------------------------------------------------- compliance centre
def test_compliance_centre_near_tip_lowers_peak_force():
    err = InitialError(0.0, 0.03)
    peaks = []
    for lg in (0.0, 0.05, 0.1, 0.3):
        res = simulate_insertion(GEOM, Compliance(100.0, 1.0, lg), err, STROKE)
        assert res.event is None
        peaks.append(res.fz.max())
    assert peaks == sorted(peaks)
    assert peaks[-1] > 5 * peaks[0]


def test_compliance_centre_far_above_tip_jams():
    err = InitialError(0.003, 0.03)
    good = simulate_insertion(GEOM, Compliance(100.0, 1.0, 0.0), err, STROKE)
    assert good.event is None and good.valid.all()
    bad = simulate_insertion(GEOM, Compliance(100.0, 1.0, 0.5), err, STROKE)
    ev = bad.event
    assert ev is not None and ev.kind == "jam"
    assert ev.phase == Phase.TWO_POINT
    assert np.all(bad.phase[~bad.valid] == Phase.JAMMED)
    # Whitney: with the peg stopped, pushing harder drives the wrench ratio to
    # (0, -L_g sin(theta)/r), outside the parallelogram whose half-height at X = 0 is lambda
    lam = GEOM.jamming_lambda(ev.depth)
    assert abs(ev.limit_point[1]) > lam
    poly = ev.diagram_bounds
    np.testing.assert_allclose(poly, jamming_parallelogram(GEOM, ev.depth))
    # small-angle jam criterion l < 2 mu L_g theta at the two-point onset
    assert ev.depth < 2 * GEOM.mu * 0.5 * abs(ev.tilt) + 0.5 * ev.tilt**2
    assert "jammed" in ev.message
    # the depth stays at the jam for the rest of the stroke
    assert np.all(bad.depth[~bad.valid] == pytest.approx(ev.depth))


# --------------------------------------------------------------------------- basic facts
def test_zero_error_gives_zero_lateral_force():
    comp = Compliance(100.0, 0.5, 0.02)
    for axial in (-0.003, 0.0, 0.003):
        res = simulate_insertion(GEOM, comp, InitialError(0.0, 0.0, axial), STROKE)
        assert np.all(res.fx == 0.0)
        assert np.all(res.my == 0.0)
        assert np.all(res.phase == Phase.FREE)
        np.testing.assert_allclose(res.depth, STROKE + axial, atol=1e-12)


def test_chamfer_force_direction_and_mirror_symmetry():
    comp = Compliance(100.0, 0.5, 0.0)
    a, mu = GEOM.chamfer_angle, GEOM.mu
    r_pos = simulate_insertion(GEOM, comp, InitialError(0.003, 0.02), STROKE)
    r_neg = simulate_insertion(GEOM, comp, InitialError(-0.003, -0.02), STROKE)
    ch = r_pos.phase == Phase.CHAMFER
    assert ch.sum() > 5
    # sliding on the chamfer: F_x / F_z = -(cos a - mu sin a) / (sin a + mu cos a)
    ratio = -(math.cos(a) - mu * math.sin(a)) / (math.sin(a) + mu * math.cos(a))
    sl = ch & r_pos.sliding[:, 0]
    np.testing.assert_allclose(r_pos.fx[sl] / r_pos.fz[sl], ratio, rtol=1e-9)
    np.testing.assert_allclose(r_neg.fx, -r_pos.fx, atol=1e-12)
    np.testing.assert_allclose(r_neg.fz, r_pos.fz, atol=1e-12)
    np.testing.assert_allclose(r_neg.my, -r_pos.my, atol=1e-14)
    np.testing.assert_array_equal(r_neg.phase, r_pos.phase)


def test_commanded_axial_error_shifts_contact():
    comp = Compliance(100.0, 0.5, 0.0)
    early = simulate_insertion(GEOM, comp, InitialError(0.003, 0.0, 0.002), STROKE)
    late = simulate_insertion(GEOM, comp, InitialError(0.003, 0.0, -0.002), STROKE)
    k_e = first(early.phase, Phase.CHAMFER)
    k_l = first(late.phase, Phase.CHAMFER)
    step = STROKE[1] - STROKE[0]
    assert (k_l - k_e) * step == pytest.approx(0.004, abs=1.5 * step)


def test_missing_the_chamfer_is_an_error():
    comp = Compliance(100.0, 0.5, 0.0)
    with pytest.raises(PhysicsError, match="misses the chamfer"):
        simulate_insertion(GEOM, comp, InitialError(GEOM.capture_range + 1e-4, 0.0), STROKE)


def test_finite_axial_stiffness_lags_the_command():
    stiff = simulate_insertion(GEOM, Compliance(100.0, 0.3, 0.0), InitialError(0.0, 0.04), STROKE)
    soft = simulate_insertion(
        GEOM, Compliance(100.0, 0.3, 0.0, k_axial=500.0), InitialError(0.0, 0.04), STROKE
    )
    assert soft.event is None
    lag = stiff.depth - soft.depth
    assert np.all(lag >= -1e-9)
    # s = l + F_z / K_z (L_g = 0): the tip lags by the insertion force over the axial stiffness
    np.testing.assert_allclose(soft.command, soft.depth + soft.fz / 500.0, atol=2e-6)

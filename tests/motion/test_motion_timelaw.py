"""Time laws: end conditions, derivatives and peak rates."""

import numpy as np
import pytest

from dexlang.motion import dt_for_resolution, duration_for_speed, peak_rate, progress, sample_times

PROFILES = ["linear", "trapezoidal", "quintic"]


@pytest.mark.parametrize("profile", PROFILES)
def test_progress_runs_from_zero_to_one_monotonically(profile):
    t = np.linspace(0.0, 2.0, 401)
    sigma, rate = progress(profile, 2.0, t)
    assert sigma[0] == pytest.approx(0.0, abs=1e-15)
    assert sigma[-1] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.diff(sigma) >= -1e-15)
    assert np.all(rate >= 0)


@pytest.mark.parametrize("profile", PROFILES)
def test_rate_is_the_derivative(profile):
    t = np.linspace(0.013, 1.987, 97)
    h = 1e-6
    sigma_p, _ = progress(profile, 2.0, t + h)
    sigma_m, _ = progress(profile, 2.0, t - h)
    _, rate = progress(profile, 2.0, t)
    np.testing.assert_allclose((sigma_p - sigma_m) / (2 * h), rate, atol=1e-6)


@pytest.mark.parametrize("profile", PROFILES)
def test_peak_rate(profile):
    t = np.linspace(0.0, 1.0, 100001)
    _, rate = progress(profile, 1.0, t)
    assert rate.max() == pytest.approx(peak_rate(profile), rel=1e-6)


def test_quintic_starts_and_stops_at_rest():
    _, rate = progress("quintic", 3.0, np.array([0.0, 3.0]))
    np.testing.assert_allclose(rate, 0.0, atol=1e-15)


def test_duration_for_speed_uses_the_slower_axis():
    # 20 mm at 10 mm/s = 2 s; 90 deg at 90 deg/s = 1 s: translation decides
    assert duration_for_speed("linear", 0.02, np.pi / 2, 0.01, np.pi / 2) == pytest.approx(2.0)
    assert duration_for_speed("quintic", 0.02, 0.0, 0.01, None) == pytest.approx(2.0 * 15 / 8)


def test_resolution_and_sample_times():
    dt = dt_for_resolution(2.0, 0.02, np.deg2rad(7), 1e-4, np.deg2rad(0.1))
    assert dt == pytest.approx(2.0 / 200)
    times = sample_times(1.0, 0.3)
    assert times[-1] == 1.0 and len(times) == 5 and np.all(np.diff(times) <= 0.3)

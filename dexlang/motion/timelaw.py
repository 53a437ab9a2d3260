"""Time laws: how a move's progress ``sigma`` in [0, 1] runs over its duration.

The report (sec. 3.1) leaves the temporal relation of ``s(t)`` and ``phi(t)`` to the user
("if the temporal relationship of s(t) and phi(t) are both known"); dexlang offers three
profiles, applied to both at once (``phi = phi_ges sigma``, ``s = s_ges sigma``):

* ``linear``: constant speed, ``sigma = tau`` with ``tau = t / T``;
* ``trapezoidal``: constant acceleration for ``a T``, cruise, constant deceleration for
  ``a T`` (``a`` = ``accel_fraction``, 0 < a <= 1/2);
* ``quintic``: ``sigma = 10 tau^3 - 15 tau^4 + 6 tau^5``, zero velocity and acceleration at
  both ends.

Decision: a speed given in a program (``at 10 mm/s``) is the profile's *peak* speed; the
duration follows from it (:func:`duration_for_speed`).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["progress", "peak_rate", "duration_for_speed", "dt_for_resolution", "sample_times"]


def peak_rate(profile: str, accel_fraction: float = 0.25) -> float:
    """The largest ``d sigma / d tau`` of a profile (1 for linear, 15/8 for quintic)."""
    if profile == "linear":
        return 1.0
    if profile == "quintic":
        return 15.0 / 8.0
    if profile == "trapezoidal":
        return 1.0 / (1.0 - accel_fraction)
    raise ValueError(f"unknown time-law profile {profile!r}")


def progress(
    profile: str, duration: float, t: np.ndarray | float, accel_fraction: float = 0.25
) -> tuple[np.ndarray, np.ndarray]:
    """``(sigma(t), d sigma / dt (t))`` for times ``t`` in [0, duration] s (clipped)."""
    tau = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)
    if profile == "linear":
        return tau, np.full_like(tau, 1.0 / duration)
    if profile == "quintic":
        sigma = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        rate = 30.0 * tau**2 * (1.0 - tau) ** 2
        return sigma, rate / duration
    if profile == "trapezoidal":
        a = accel_fraction
        peak = 1.0 / (1.0 - a)
        rising, falling = tau < a, tau > 1.0 - a
        sigma = np.where(
            rising,
            peak * tau**2 / (2 * a),
            np.where(falling, 1.0 - peak * (1.0 - tau) ** 2 / (2 * a), peak * (tau - a / 2)),
        )
        rate = np.where(rising, peak * tau / a, np.where(falling, peak * (1.0 - tau) / a, peak))
        return sigma, rate / duration
    raise ValueError(f"unknown time-law profile {profile!r}")


def duration_for_speed(
    profile: str,
    distance: float,
    angle: float,
    linear_speed: float | None,
    angular_speed: float | None,
    accel_fraction: float = 0.25,
) -> float:
    """The duration (s) at which the faster of translation and rotation peaks at its speed.

    ``distance`` m, ``angle`` rad, speeds m/s and rad/s (``None`` = not limited).
    """
    peak = peak_rate(profile, accel_fraction)
    candidates = [
        peak * abs(amount) / speed
        for amount, speed in ((distance, linear_speed), (angle, angular_speed))
        if speed is not None and speed > 0 and amount != 0
    ]
    return max(candidates, default=0.0)


def dt_for_resolution(
    duration: float,
    distance: float,
    angle: float,
    linear_step: float | None,
    angular_step: float | None,
) -> float:
    """The time step (s) giving at most ``linear_step`` m and ``angular_step`` rad per step on
    average (the finer of the two wins)."""
    counts = [
        abs(amount) / step
        for amount, step in ((distance, linear_step), (angle, angular_step))
        if step is not None and step > 0
    ]
    n = max(1, math.ceil(max(counts, default=1.0) - 1e-9))
    return duration / n


def sample_times(duration: float, dt: float) -> np.ndarray:
    """Sample times 0 .. duration with a step of at most ``dt``; the last is exactly ``duration``."""
    n = max(1, math.ceil(duration / dt - 1e-9))
    return np.linspace(0.0, duration, n + 1)

"""Randomised invariants: balance, no penetration, phase order, for random pegs and supports."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dexlang.insertion import Compliance, PegHoleGeometry, Phase
from dexlang.insertion.simulator import simulate_batch
from dexlang.insertion.statics import penetration

pytestmark = pytest.mark.slow


@settings(max_examples=15, deadline=None)
@given(
    r=st.floats(0.004, 0.015),
    c=st.floats(0.003, 0.04),
    alpha_deg=st.floats(20.0, 50.0),
    mu=st.floats(0.0, 0.3),
    kx=st.floats(30.0, 1000.0),
    kt=st.floats(0.02, 5.0),
    lg=st.floats(0.0, 0.15),
    seed=st.integers(0, 2**16),
)
def test_random_insertions_balance_and_touch(r, c, alpha_deg, mu, kx, kt, lg, seed):
    g = PegHoleGeometry(r, 2 * r / (1 - c), 3 * r, 0.6 * r, math.radians(alpha_deg), mu)
    comp = Compliance(kx, kt, lg)
    rng = np.random.default_rng(seed)
    n = 8
    tilt = rng.uniform(-0.1, 0.1, n)
    lat = rng.uniform(-1, 1, n) * 0.9 * (g.capture_range - r * (1 - np.cos(tilt)))
    ax = rng.uniform(-1e-3, 1e-3, n)
    s = np.linspace(-(g.chamfer_height + 2e-3), 2.5 * r, 60)
    b = simulate_batch(g, comp, lat, tilt, ax, s)
    m = b.valid
    # nothing penetrates at a reached sample
    assert not penetration(g, b.tip_x[m], b.depth[m], b.tilt[m], tol=1e-8).any()
    # balance: contact wrench = -support wrench, moment about the tip
    present = np.isfinite(b.contact_point[..., 0])
    f = np.where(
        present[..., None],
        b.normal_force[..., None] * b.contact_normal + b.tangential_force[..., None] * b.contact_tangent,
        0.0,
    )
    tip = np.stack([b.tip_x, -b.depth], axis=-1)
    rel = np.where(present[..., None], b.contact_point - tip[..., None, :], 0.0)
    fx = f[..., 0].sum(-1)
    fz = f[..., 1].sum(-1)
    my = (rel[..., 1] * f[..., 0] - rel[..., 0] * f[..., 1]).sum(-1)
    scale = 1.0 + np.abs(b.fz) + np.abs(b.fx)
    assert np.all(np.abs(fx - b.fx)[m] <= 1e-9 * scale[m])
    assert np.all(np.abs(fz - b.fz)[m] <= 1e-9 * scale[m])
    assert np.all(np.abs(my - b.my)[m] <= 1e-10 * scale[m])
    th = b.tilt
    ms = -kt * b.angular_deflection - lg * np.cos(th) * kx * b.lateral_deflection + lg * np.sin(th) * b.fz
    assert np.all(np.abs(my + ms)[m] <= 1e-10 * scale[m])
    assert np.all(np.abs(fx - kx * b.lateral_deflection)[m] <= 1e-9 * scale[m])
    # the push is never a pull, normal forces are compressive
    assert np.all(b.fz[m] >= -1e-12)
    assert np.all(b.normal_force[m] >= -1e-9 * scale[m][:, None])
    # phases: FREE only before the first contact or inside the bore; two-point never above
    # the mouth; invalid samples carry a terminal phase
    tp = m & (b.phase == Phase.TWO_POINT)
    assert np.all(b.depth[tp] > 0)
    assert np.all(np.isin(b.phase[~m], [Phase.JAMMED, Phase.WEDGED, Phase.INSERTED]))
    ch = m & (b.phase == Phase.CHAMFER)
    assert np.all(b.depth[ch] < g.peg_radius)

"""The force law does not depend on the unit of length (issue 9, item 2).

Computing in another unit of length multiplies every length by ``k``: contact positions, the
linear rows of the finger Jacobians (m/rad), soft-finger ``mu_n``, every moment (external
wrenches, torque limits, joint torques).  The force core must give the same margins, internal
forces and contact forces (N), and moments scaled by ``k``, for every method.

With ``k`` a power of two the scaling is exact in floating point, so a unit-consistent force
law gives the same numbers to rounding, and the comparison can be strict (1e-9 relative for
margins, internal and contact forces).  With ``k = 1000`` the inputs differ in their last bits;
where the optimum is a whole face of internal forces (degenerate LPs: four soft fingers have a
10-dimensional null space), a pivot may then choose another point of the same face, so only the
margin is compared there.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dexlang.boxes import box_corners
from dexlang.contacts import ContactSpec
from dexlang.forces import StepGeometry, solve_step
from dexlang.forces.examples import frame_from_normal, random_grasp
from dexlang.forces.grip import grip_matrix, right_inverse
from dexlang.forces.methods import method_names


def rescaled(
    geom: StepGeometry, specs: list[ContactSpec], k: float
) -> tuple[StepGeometry, list[ContactSpec]]:
    """The same grasp with lengths in units ``1/k`` of a metre (``k = 1000``: millimetres)."""
    jac = [np.vstack([j[:3] * k, j[3:]]) for j in geom.jacobians]
    tl = [t * k for t in geom.torque_limits]
    g2 = StepGeometry(geom.contact_positions * k, geom.contact_rotations, jac, geom.object_rotation, tl)
    return g2, [ContactSpec(s.model, s.mu, s.mu_n * k, s.f_max, s.finger) for s in specs]


def scale_wrenches(w: np.ndarray, k: float) -> np.ndarray:
    out = np.array(w, dtype=float)
    out[..., 3:] *= k
    return out


def four_soft_fingers_on_a_ball(radius: float = 0.045, mu: float = 0.5, mu_n: float = 0.003):
    """Four SF contacts around the equator of a 90 mm ball, x axes along the ball's z."""
    geom, _ = random_grasp(np.random.default_rng(0), 4, ["SF"] * 4, mu=mu, f_max=10.0, radius=radius)
    normals = np.array([[np.cos(a), np.sin(a), 0.0] for a in np.deg2rad([0, 90, 180, 270])])
    rots = np.array([frame_from_normal(n, np.array([0.0, 0.0, 1.0])) for n in normals])
    geom = StepGeometry(radius * normals, rots, geom.jacobians, np.eye(3), geom.torque_limits)
    return geom, [ContactSpec("SF", mu, mu_n, 10.0) for _ in range(4)]


def test_soft_finger_ball_holds_its_box_with_the_unit_consistent_inverse():
    geom, specs = four_soft_fingers_on_a_ball()
    area = box_corners([-0.2] * 3 + [-0.005] * 3, [0.2] * 3 + [0.005] * 3)
    res = solve_step(geom, specs, area, np.zeros(6))
    assert res.feasible and res.margin > 1.0
    # with the plain pseudo-inverse (N·m weighed like N) the same grasp looks far worse: the
    # manipulation forces carry the moments as torsions instead of as forces
    g = grip_matrix(geom.contact_positions[None], geom.contact_rotations[None], specs)
    plain, _ = right_inverse(g)
    weighted, _ = right_inverse(g, column_scale=np.tile([1.0, 1.0, 1.0, 0.003], 4), length=np.array([0.045]))
    torsion = [3, 7, 11, 15]
    mz = np.array([0, 0, 0, 0, 0, 0.005])
    assert np.abs(plain[0][torsion] @ mz).sum() > 2 * np.abs(weighted[0][torsion] @ mz).sum()


@pytest.mark.parametrize("method", method_names())
@pytest.mark.parametrize("k", [2.0**-10, 2.0**10, 32.0])
def test_every_method_is_unit_invariant(method, k):
    geom, specs = four_soft_fingers_on_a_ball()
    area = box_corners([-0.2, -0.2, -0.2, -0.005, -0.005, -0.005], [0.2, 0.3, 0.2, 0.005, 0.005, 0.004])
    actual = area[5]
    a = solve_step(geom, specs, area, actual, method=method)
    g2, s2 = rescaled(geom, specs, k)
    b = solve_step(g2, s2, scale_wrenches(area, k), scale_wrenches(actual, k), method=method)
    assert b.feasible == a.feasible
    assert b.margin == pytest.approx(a.margin, rel=1e-9, abs=1e-12)
    assert np.allclose(b.lambda_, a.lambda_, rtol=1e-9, atol=1e-12)
    assert np.allclose(b.forces_hand, a.forces_hand, rtol=1e-9, atol=1e-12)
    assert np.allclose(b.torque_normal, a.torque_normal * k, rtol=1e-9, atol=1e-12 * k)
    for ta, tb in zip(a.joint_torques, b.joint_torques, strict=True):
        assert np.allclose(tb, ta * k, rtol=1e-9, atol=1e-12 * k)


@pytest.mark.parametrize("method", ["lp", "adaptive", "socp"])
def test_margins_are_unit_invariant_in_millimetres(method):
    geom, specs = four_soft_fingers_on_a_ball()
    area = box_corners([-0.2, -0.2, -0.2, -0.005, -0.005, -0.005], [0.2, 0.3, 0.2, 0.005, 0.005, 0.004])
    a = solve_step(geom, specs, area, area[5], method=method)
    g2, s2 = rescaled(geom, specs, 1000.0)
    b = solve_step(g2, s2, scale_wrenches(area, 1000.0), scale_wrenches(area[5], 1000.0), method=method)
    assert b.margin == pytest.approx(a.margin, rel=1e-7)


@settings(max_examples=25)
@given(seed=st.integers(0, 10_000), k=st.sampled_from([2.0**-10, 2.0**10, 8.0]), fno=st.integers(2, 5))
def test_lp_is_unit_invariant_on_random_mixed_grasps(seed, k, fno):
    rng = np.random.default_rng(seed)
    models = list(rng.choice(["P", "PF", "SF"], size=fno))
    geom, specs = random_grasp(rng, fno, models, mu=0.7, f_max=10.0, torque_limit=2.0)
    area = box_corners(
        -rng.uniform(0, 0.3, 6) * [1, 1, 1, 0.01, 0.01, 0.01],
        rng.uniform(0, 0.3, 6) * [1, 1, 1, 0.01, 0.01, 0.01],
    )
    a = solve_step(geom, specs, area, area[0])
    g2, s2 = rescaled(geom, specs, k)
    b = solve_step(g2, s2, scale_wrenches(area, k), scale_wrenches(area[0], k))
    assert b.margin == pytest.approx(a.margin, rel=1e-9, abs=1e-12)
    assert np.allclose(b.lambda_, a.lambda_, rtol=1e-9, atol=1e-12)
    assert np.allclose(b.forces_hand, a.forces_hand, rtol=1e-9, atol=1e-12)


def test_rescaled_mu_n_with_torsion_rescaled_gives_the_same_margins():
    """Two soft fingers on the x axis can resist a moment about x only by torsion: with every
    ``mu_n`` doubled and the twisting load doubled the grasp is the same problem (torsions
    counted in newtons through 1/mu_n): the same margin and internal force, torsions doubled."""
    geom, specs = four_soft_fingers_on_a_ball()
    keep = [0, 2]  # the contacts with normals +x and -x
    pair = StepGeometry(
        geom.contact_positions[keep],
        geom.contact_rotations[keep],
        [geom.jacobians[i] for i in keep],
        geom.object_rotation,
        [geom.torque_limits[i] for i in keep],
    )
    two = [specs[i] for i in keep]
    twist = box_corners([0, 0, -0.3, -0.002, 0, 0], [0, 0, 0.3, 0.002, 0, 0])
    a = solve_step(pair, two, twist, twist[0])
    doubled = [ContactSpec(s.model, s.mu, 2 * s.mu_n, s.f_max) for s in two]
    twice = np.array(twist)
    twice[:, 3] *= 2
    b = solve_step(pair, doubled, twice, twice[0])
    assert a.margin > 0
    assert b.margin == pytest.approx(a.margin, rel=1e-9)
    assert np.allclose(b.lambda_, a.lambda_, rtol=1e-9, atol=1e-12)
    assert np.allclose(b.torque_normal, 2 * a.torque_normal, rtol=1e-9, atol=1e-12)

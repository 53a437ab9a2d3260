"""Joint torques tau = J^T f (report sec. 4.2) against a finger built here, and torque limits."""

import numpy as np

from dexlang.contacts import ContactSpec
from dexlang.forces import StepGeometry, solve_step
from dexlang.forces.examples import frame_from_normal

LINKS = (0.05, 0.04, 0.03)


def planar_fk(base: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Tip of a planar 3-link finger moving in the hand's x-z plane (joint axes along -y)."""
    ang = np.cumsum(theta)
    x = base[0] + sum(l * np.cos(a) for l, a in zip(LINKS, ang))
    z = base[2] + sum(l * np.sin(a) for l, a in zip(LINKS, ang))
    return np.array([x, base[1], z])


def planar_jacobian_analytic(theta: np.ndarray) -> np.ndarray:
    ang = np.cumsum(theta)
    j = np.zeros((6, 3))
    for k in range(3):
        j[0, k] = -sum(l * np.sin(a) for l, a in list(zip(LINKS, ang))[k:])
        j[2, k] = sum(l * np.cos(a) for l, a in list(zip(LINKS, ang))[k:])
        j[4, k] = -1.0  # rotation about -y turns +x into +z
    return j


def fd_jacobian(base, theta, h=1e-7):
    j = np.zeros((3, 3))
    for k in range(3):
        d = np.zeros(3)
        d[k] = h
        j[:, k] = (planar_fk(base, theta + d) - planar_fk(base, theta - d)) / (2 * h)
    return j


def two_finger_planar(theta_r, theta_l, half_width=0.02):
    pos = np.array([[half_width, 0, 0], [-half_width, 0, 0]], float)
    rots = np.array(
        [
            frame_from_normal(np.array([1.0, 0, 0]), np.array([0, 0, 1.0])),
            frame_from_normal(np.array([-1.0, 0, 0]), np.array([0, 0, 1.0])),
        ]
    )
    bases = [pos[0] - planar_fk(np.zeros(3), theta_r), pos[1] - planar_fk(np.zeros(3), theta_l)]
    jac = [planar_jacobian_analytic(theta_r), planar_jacobian_analytic(theta_l)]
    return pos, rots, bases, jac


def test_joint_torques_match_finite_difference_jacobian():
    th_r = np.array([0.3, 0.9, 0.6])
    th_l = np.array([2.6, -0.8, -0.5])
    pos, rots, bases, jac = two_finger_planar(th_r, th_l)
    for k, th in enumerate((th_r, th_l)):
        assert np.allclose(planar_fk(bases[k], th), pos[k], atol=1e-12)
        assert np.allclose(fd_jacobian(bases[k], th), jac[k][:3], atol=1e-7)
    geom = StepGeometry(pos, rots, jac)
    specs = [ContactSpec("PF", 0.6, 0.0, 10.0)] * 2
    w = np.array([[0.0, 0.0, -1.0, 0.0, 0.0, 0.0], [0.3, 0.0, -1.0, 0.0, 0.0, 0.0]])
    res = solve_step(geom, specs, w, w[1])
    assert res.feasible
    for k, th in enumerate((th_r, th_l)):
        tau_fd = fd_jacobian(bases[k], th).T @ res.forces_hand[k]
        assert np.allclose(res.joint_torques[k], tau_fd, atol=1e-6 * np.abs(tau_fd).max())
        # virtual work: tau . dtheta = F . dp for a small joint motion
        dth = np.array([1e-6, -2e-6, 1.5e-6])
        dp = planar_fk(bases[k], th + dth) - planar_fk(bases[k], th)
        assert np.isclose(res.joint_torques[k] @ dth, res.forces_hand[k] @ dp, rtol=1e-4)


def test_torque_limits_are_held_and_reported():
    th_r = np.array([0.3, 0.9, 0.6])
    th_l = np.array([2.6, -0.8, -0.5])
    pos, rots, _bases, jac = two_finger_planar(th_r, th_l)
    specs = [ContactSpec("PF", 0.6, 0.0, 10.0)] * 2
    w = np.array([[0.0, 0.0, -1.0, 0.0, 0.0, 0.0], [0.3, 0.0, -1.0, 0.0, 0.0, 0.0]])
    free = solve_step(StepGeometry(pos, rots, jac), specs, w, w[1])
    lim = 0.5 * max(np.abs(t).max() for t in free.joint_torques)
    tl = [np.tile([-lim, lim], (3, 1))] * 2
    geom = StepGeometry(pos, rots, jac, np.eye(3), tl)
    res = solve_step(geom, specs, w, w[1])
    assert res.feasible
    assert res.margin < free.margin
    from dexlang.forces import prepare

    batch = prepare([geom], specs, w, w[0])
    for vk in range(len(w)):
        f = -batch.g_star[0] @ w[vk] + batch.n[0] @ res.lambda_
        for i in range(2):
            tau = batch.d_maps[i][0] @ f[3 * i : 3 * i + 3]
            assert (np.abs(tau) <= lim + 1e-9).all()
    # far too tight: infeasible, binding constraint is a torque row, reported in N·m, and the
    # advice names the joint
    tl = [np.tile([-1e-4, 1e-4], (3, 1))] * 2
    tight = StepGeometry(pos, rots, jac, np.eye(3), tl)
    bad = solve_step(tight, specs, w, w[1])
    assert not bad.feasible
    assert bad.binding["row_name"].startswith("tau_")
    torque_rows = [v for v in bad.violations if v.constraint.startswith("tau_")]
    assert torque_rows and all(v.unit == "N*m" and v.excess > 0 for v in torque_rows)
    from dexlang.forces import advise

    advice = advise(prepare([tight], specs, w, w[1]))
    assert any("higher torque limit on finger" in p for p in advice.phrases())

"""Finger inverse kinematics for the fingertip centre (report sec. 3.2).

Sec. 3.2: "the joint angles theta_i can be computed from the actual finger positions
h r_f,h ... which is very fast" when the direct kinematics is invertible.  Two methods:

* the direct (closed-form) method for fingers of the Karlsruhe type,
  ``base Rz(th1) Tx(l1) Rx(90 deg) Rz(th2) Tx(l2) Rz(th3) Tx(l3)`` (sec. 7), detected from the
  Pinocchio model: ``th1 = atan2(y, x)`` (or opposite), then the planar two-link solution;
* otherwise a Pinocchio-based damped least-squares iteration on the position of ``C_f``
  within the joint limits, from several deterministic starting points.

Both return every solution found (within the joint limits), so the caller can choose the one
whose fingertip hemisphere actually faces the contact.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from msgspec import Struct

from dexlang.kinematics.hand_model import HandModel

__all__ = [
    "KarlsruheChain",
    "karlsruhe_chain",
    "direct_solutions",
    "numerical_solutions",
    "IKResult",
    "reach_shortfall",
]

_TOL = 1e-12


class KarlsruheChain(Struct, frozen=True):
    """A finger of the sec. 7 type: base transform (4, 4) in ``C_h`` and link lengths (m)."""

    base: np.ndarray
    l1: float
    l2: float
    l3: float


class IKResult(Struct, frozen=True):
    """Finger joint solutions reaching the target (each (jno,)), and the best distance missed (m)."""

    solutions: list[np.ndarray]
    distance: float


_RX90 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def karlsruhe_chain(hand: HandModel, i: int) -> KarlsruheChain | None:
    """The finger's sec. 7 parameters if its chain has exactly the Karlsruhe structure, else None."""
    model = hand.model
    ids = hand.joint_ids[i]
    if len(ids) != 3:
        return None
    if any(model.joints[j].shortname() != "JointModelRZ" for j in ids):
        return None
    p2 = model.jointPlacements[ids[1]]
    p3 = model.jointPlacements[ids[2]]
    tip = hand.tip_placements[i]
    l1, l2, l3 = float(p2.translation[0]), float(p3.translation[0]), float(tip[0, 3])
    ok = (
        np.allclose(p2.translation, [l1, 0, 0], atol=_TOL)
        and np.allclose(p2.rotation, _RX90, atol=_TOL)
        and np.allclose(p3.translation, [l2, 0, 0], atol=_TOL)
        and np.allclose(p3.rotation, np.eye(3), atol=_TOL)
        and np.allclose(tip[:3, 3], [l3, 0, 0], atol=_TOL)
        and np.allclose(tip[:3, :3], np.eye(3), atol=_TOL)
        and l2 > 0.0
        and l3 > 0.0
    )
    if not ok:
        return None
    return KarlsruheChain(model.jointPlacements[ids[0]].homogeneous.copy(), l1, l2, l3)


def _wrap_into(angle: float, lo: float, hi: float) -> float | None:
    """``angle + 2 pi k`` inside [lo, hi] (the one nearest the middle), or None."""
    mid = 0.5 * (lo + hi)
    a = angle + 2.0 * np.pi * np.round((mid - angle) / (2.0 * np.pi))
    for cand in (a, a - 2.0 * np.pi, a + 2.0 * np.pi):
        if lo - _TOL <= cand <= hi + _TOL:
            return float(min(max(cand, lo), hi))
    return None


def direct_solutions(chain: KarlsruheChain, target: np.ndarray, limits: np.ndarray) -> IKResult:
    """Closed-form joint angles putting ``C_f``'s origin at ``target`` (hand frame), sec. 7.

    ``b r_f,b = (c1 (l3 c23 + l2 c2 + l1), s1 (l3 c23 + l2 c2 + l1), l3 s23 + l2 s2)``.
    """
    rot = chain.base[:3, :3]
    x, y, z = rot.T @ (np.asarray(target, dtype=float) - chain.base[:3, 3])
    l1, l2, l3 = chain.l1, chain.l2, chain.l3
    rho_abs = float(np.hypot(x, y))
    sols: list[np.ndarray] = []
    best = np.inf
    branches = (
        [(np.arctan2(y, x), rho_abs), (np.arctan2(-y, -x), -rho_abs)]
        if rho_abs > _TOL
        else [(0.0, 0.0), (np.pi, 0.0)]
    )
    for th1, rho in branches:
        u = rho - l1
        d = float(np.hypot(u, z))
        best = min(best, max(d - (l2 + l3), abs(l2 - l3) - d, 0.0))
        c3 = (d * d - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
        if c3 > 1.0 + 1e-12 or c3 < -1.0 - 1e-12:
            continue
        c3 = min(1.0, max(-1.0, c3))
        for th3 in {float(np.arccos(c3)), float(-np.arccos(c3))}:
            th2 = float(np.arctan2(z, u) - np.arctan2(l3 * np.sin(th3), l2 + l3 * np.cos(th3)))
            wrapped = [_wrap_into(a, lim[0], lim[1]) for a, lim in zip((th1, th2, th3), limits, strict=True)]
            if all(w is not None for w in wrapped):
                sols.append(np.array(wrapped, dtype=float))
    return IKResult(sols, 0.0 if sols else float(best))


def numerical_solutions(
    hand: HandModel,
    i: int,
    target: np.ndarray,
    q_rest: np.ndarray,
    starts: int = 12,
    tol: float = 1e-13,
    max_iter: int = 200,
) -> IKResult:
    """Damped least-squares IK of ``C_f_i``'s origin onto ``target`` within the joint limits.

    One ``computeJointJacobians`` per iteration; ``q_rest`` gives the other fingers' joints.
    Starting points: the middle of the limits and a fixed pseudo-random set.
    """
    model, data = hand.model, hand.data
    sl = hand.joint_slices[i]
    lim = hand.limits[i]
    lo, hi = lim[:, 0], lim[:, 1]
    rng = np.random.default_rng(12345)
    seeds = [0.5 * (lo + hi), np.clip(np.zeros_like(lo), lo, hi)]
    seeds += [lo + (hi - lo) * rng.uniform(0.05, 0.95, size=lo.shape) for _ in range(starts)]
    target = np.asarray(target, dtype=float)
    q = np.array(q_rest, dtype=float)
    sols: list[np.ndarray] = []
    best = np.inf
    scale = float(hand.reach[i])
    for seed in seeds:
        q[sl] = seed
        lam = 1e-3 * scale
        err_norm = np.inf
        for _ in range(max_iter):
            pin.computeJointJacobians(model, data, q)
            pos, _ = hand.tip_poses_from_data([i])
            err = target - pos[0]
            err_norm = float(np.linalg.norm(err))
            if err_norm < tol:
                break
            jac = hand.point_jacobians_from_data([i], pos)[0][:3]
            jjt = jac @ jac.T + lam * lam * np.eye(3)
            dq = jac.T @ np.linalg.solve(jjt, err)
            new = np.clip(q[sl] + dq, lo, hi)
            if np.allclose(new, q[sl], rtol=0.0, atol=1e-15):
                break
            q[sl] = new
        best = min(best, err_norm)
        if err_norm < max(tol, 1e-10 * scale):
            cand = q[sl].copy()
            if not any(np.allclose(cand, s, atol=1e-7) for s in sols):
                sols.append(cand)
    return IKResult(sols, 0.0 if sols else float(best))


def reach_shortfall(hand: HandModel, i: int, target: np.ndarray, q_rest: np.ndarray, grid: int = 4) -> float:
    """How far (m) finger ``i``'s fingertip centre stays from ``target`` at best, with every
    joint within its limits: ``min_q |C_f(q) - target|`` over the joint box.

    The IK's leftover error is a local value (where the damped iteration stopped); this is the
    distance to the reachable set, found by bounded quasi-Newton minimisation (L-BFGS-B, gradient
    ``J^T (p - target)`` from Pinocchio) from every point of a ``grid``-per-joint grid over the
    limits, the best kept."""
    from scipy.optimize import minimize

    model, data = hand.model, hand.data
    sl = hand.joint_slices[i]
    lim = hand.limits[i]
    q = np.array(q_rest, dtype=float)
    target = np.asarray(target, dtype=float)

    def cost(x: np.ndarray) -> tuple[float, np.ndarray]:
        q[sl] = x
        pin.computeJointJacobians(model, data, q)
        pos, _ = hand.tip_poses_from_data([i])
        err = pos[0] - target
        jac = hand.point_jacobians_from_data([i], pos)[0][:3]
        return 0.5 * float(err @ err), jac.T @ err

    axes = [np.linspace(lo, hi, grid) for lo, hi in lim]
    starts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(lim))
    best = np.inf
    for x0 in starts:
        res = minimize(cost, x0, jac=True, method="L-BFGS-B", bounds=[tuple(b) for b in lim])
        best = min(best, float(res.fun))
    return float(np.sqrt(2.0 * best))

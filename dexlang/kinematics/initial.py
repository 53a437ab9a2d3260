"""The initial grasp configuration from pre-selected contact points (report sec. 3, 3.2).

For each contact the object point ``p = h r_o,h + A_o,h o r_o_i,o(xi_i)`` and outward normal
``n_o`` are known; the fingertip touches there with the antiparallel normal ``n_t = -n_o``, so
its hemisphere centre (origin of ``C_f``) must be at ``p + r n_o``.  The finger's joint angles
come from the direct method where the chain allows it (sec. 3.2, 7), else from Pinocchio-based
numerical IK; ``eta_i`` follows from the required tip normal in ``C_f``:
``n_t^f = A_f,h^T n_t = (cos e1 cos e2, sin e1 cos e2, sin e2)``.  Among several solutions the
one with the largest margin to the joint limits and the hemisphere rim is taken.  Contacts
that cannot be reached raise ``PhysicsError("contact out of reach", finger=..., distance=...)``
with the true shortfall: the distance from the required fingertip centre to the set the finger
reaches within its joint limits (:func:`~.inverse_kinematics.reach_shortfall`).
"""

from __future__ import annotations

import numpy as np

from dexlang.compiled.ir import GraspDef, ObjectDef, Transform
from dexlang.errors import PhysicsError
from dexlang.kinematics.grasp_geometry import GraspGeometry
from dexlang.kinematics.hand_model import HandModel
from dexlang.kinematics.inverse_kinematics import (
    direct_solutions,
    karlsruhe_chain,
    numerical_solutions,
    reach_shortfall,
)
from dexlang.kinematics.state import KinematicState
from dexlang.quantities import Physical

__all__ = ["initial_state", "tip_parameters"]


def tip_parameters(n_tip_finger: np.ndarray) -> np.ndarray:
    """``eta = (e1, e2)`` of the hemisphere point with unit normal ``n`` in ``C_f`` (m, 3) -> (m, 2)."""
    n = np.atleast_2d(np.asarray(n_tip_finger, dtype=float))
    return np.column_stack([np.arctan2(n[:, 1], n[:, 0]), np.arcsin(np.clip(n[:, 2], -1.0, 1.0))])


def initial_state(
    hand_model: HandModel,
    obj: ObjectDef,
    obj_pose: tuple[np.ndarray, np.ndarray] | Transform,
    grasp: GraspDef,
    q_guess: np.ndarray | None = None,
    t: float = 0.0,
) -> KinematicState:
    """The grasp's configuration at the object pose (fingers without contact at ``q_guess``
    or at :meth:`HandModel.neutral`), twist zero, contact residual polished below 1e-12 m."""
    if isinstance(obj_pose, Transform):
        position, rotation = obj_pose.position, obj_pose.rotation
    else:
        position, rotation = obj_pose
    position = np.asarray(position, dtype=float).reshape(3)
    rotation = np.asarray(rotation, dtype=float).reshape(3, 3)
    geo = GraspGeometry(hand_model, obj, grasp)
    q = hand_model.neutral() if q_guess is None else np.array(q_guess, dtype=float)
    pack = geo.object_pack(geo.xi0)
    points = position + pack[:, :, 0] @ rotation.T
    normals = pack[:, :, 3] @ rotation.T
    for k, c in enumerate(geo.contacts):
        margin = float(geo.surfaces[k].margin(geo.xi0[k : k + 1])[0])
        if margin < 0.0:
            raise PhysicsError(
                f"contact point outside the object surface '{c.surface}'",
                finger=c.finger,
                value=margin,
                span=c.span,
            )
    eta = np.zeros((geo.n, 2))
    for k, i in enumerate(geo.contact_fingers):
        contact = geo.contacts[k]
        target = points[k] + geo.radius[k] * normals[k]
        chain = karlsruhe_chain(hand_model, i)
        if chain is not None:
            result = direct_solutions(chain, target, hand_model.limits[i])
            if not result.solutions:
                numeric = numerical_solutions(hand_model, i, target, q)
                result = numeric if numeric.solutions else result
        else:
            result = numerical_solutions(hand_model, i, target, q)
        if not result.solutions:
            missed = reach_shortfall(hand_model, i, target, q)
            raise PhysicsError(
                f"contact out of reach: within its joint limits the fingertip centre stays "
                f"{Physical(missed, 'length')} away from where this contact needs it",
                hint="choose a contact point nearer the finger, or move the object towards it",
                finger=contact.finger,
                distance=Physical(missed, "length"),
                span=contact.span,
            )
        sl = hand_model.joint_slices[i]
        lim = hand_model.limits[i]
        best: tuple[float, np.ndarray, np.ndarray] | None = None
        for sol in result.solutions:
            q[sl] = sol
            _, rot = hand_model.fingertip_pose(q, i)
            n_f = rot.T @ (-normals[k])
            e = tip_parameters(n_f)
            tip_margin = float(geo.tips[k].margin(e)[0])
            joint_margin = float(
                np.min(np.minimum(sol - lim[:, 0], lim[:, 1] - sol) / (lim[:, 1] - lim[:, 0]))
            )
            score = min(tip_margin / np.pi, joint_margin)
            if tip_margin >= 0.0 and (best is None or score > best[0]):
                best = (score, sol.copy(), e[0])
        if best is None:
            raise PhysicsError(
                "contact out of reach: the fingertip hemisphere cannot face the contact",
                finger=contact.finger,
                distance=0.0,
                span=contact.span,
            )
        q[hand_model.joint_slices[i]] = best[1]
        eta[k] = best[2]
    ev = geo.evaluate(q, eta, geo.xi0.copy(), position, rotation)
    for _ in range(3):
        res = geo.residual(ev)
        if np.max(np.abs(res)) < 1e-13:
            break
        dq, de, dx = geo.newton_correction(ev)
        ev = geo.evaluate(ev.q + dq, ev.eta + de, ev.xi + dx, position, rotation)
    return geo.make_state(ev, t, np.zeros(6))

"""The geometry of a grasp: contacts bound to fingers and surfaces, and the rolling system M', R'.

For one configuration ``(theta, eta, xi)`` and object pose ``(h r_o,h, A_o,h)`` this module
evaluates, for all contacts at once (report sec. 3.3):

* the fingertip pose ``C_f`` (one ``pinocchio.computeJointJacobians`` for the whole hand);
* the fingertip and object contact points, normals and surface Jacobians, rotated into ``C_h``;
* the (9 x (jno_i + 4)) matrix ``M'_i`` and the right-hand side ``R'_i (v, w)``:

  ``M'_i = [[J_c,               0,          0        ],``
  ``        [0,                 A_f J_r^t, -A_o J_r^o],``
  ``        [-S(n_t) J_w,       A_f J_n^t,  A_o J_n^o]]``
  ``R'_i (v, w) = (v - S(A_o r_o) w, 0, S(n_o) w)``

  where ``J_c = J_v - S(A_f r_t) J_w`` is the Jacobian of the fingertip body point at the
  contact and ``n_t = A_f n_t^f``, ``n_o = A_o n_o^o`` are hand-frame normals.  The report
  writes ``A_f S(r) J_w``; with ``J_w`` in the hand frame the consistent operator is
  ``S(A_f r) = A_f S(r) A_f^T``, which is what is used.

The system is solved in dimensionless form: rows 0-5 (velocities, m/s) are divided by the
finger's characteristic length ``L_i`` (:attr:`HandModel.reach`) and length-valued object
parameters are measured in their natural scale (:attr:`Surface.param_scale`).  The solution
is the least-squares one, the left generalised inverse ``*M' = (M'^T M')^-1 M'^T`` of the
report, evaluated batched over fingers with equal ``jno`` (normal equations; a finger with
more unknowns than the system's rank 7 gets the minimum-norm rate, truncated SVD at rank 7).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from dexlang.compiled.ir import GraspDef, ObjectDef
from dexlang.errors import DexError
from dexlang.kinematics.contact_frames import contact_angles, contact_rotation_ot, normal_frames
from dexlang.kinematics.hand_model import HandModel
from dexlang.kinematics.spatial import skew_batch
from dexlang.kinematics.state import KinematicState
from dexlang.kinematics.surfaces import HemisphereTip, Surface, object_surface, unit_sphere_pack

__all__ = ["GraspGeometry", "Evaluation", "FingerGroup", "truncated_lstsq", "ROLLING_RANK", "CONTACT_RANK"]


@dataclass(frozen=True)
class FingerGroup:
    """Contacts whose fingers have the same number of joints ``jno`` (solved as one batch)."""

    rows: np.ndarray | slice  # contact rows of this group
    jno: int
    v_index: np.ndarray  # (n_g, jno) columns of data.J (= q indices) per contact
    q_index: np.ndarray  # (n_g * jno,) flattened q indices
    weights: np.ndarray  # (n_g, 9, jno + 4) row * column scale
    row_scale: np.ndarray  # (n_g, 9)
    col_scale: np.ndarray  # (n_g, jno + 4)
    underdetermined: bool
    radius: np.ndarray  # (n_g, 1, 1) fingertip radii
    all_rows: bool  # the group holds every contact (no row selection needed)


@dataclass(eq=False, slots=True)
class Evaluation:
    """Geometry and the rolling system at one configuration and object pose (all contacts)."""

    q: np.ndarray
    eta: np.ndarray
    xi: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    tip_pos: np.ndarray  # (n, 3) C_f origins of the contact fingers
    tip_rot: np.ndarray  # (n, 3, 3)
    tip_pack: np.ndarray  # (n, 3, 3) [n_t, dn_t/de1, dn_t/de2] in C_f
    tip_normal: np.ndarray  # (n, 3) hand
    tip_point: np.ndarray  # (n, 3) hand, contact point on the fingertip
    obj_pack: np.ndarray  # (n, 3, 6) object surface pack in C_o
    obj_point: np.ndarray  # (n, 3) hand, contact point on the object
    obj_vec: np.ndarray  # (n, 3) A_o o r_o_i,o (hand-frame vector from the object origin)
    obj_normal: np.ndarray  # (n, 3) hand
    skews: np.ndarray  # (2, n, 3, 3): S(A_o r_o), S(n_o) for R'
    lin: list[np.ndarray]  # per group (n_g, 3, jno) contact-point linear Jacobian
    ang: list[np.ndarray]  # per group (n_g, 3, jno) angular Jacobian
    M: list[np.ndarray]  # per group (n_g, 9, jno + 4), in SI


class GraspGeometry:
    """A grasp's contacts bound to a hand model and an object (report sec. 3.3).

    ``contact_fingers``: finger index of each contact row (rows in the grasp's order, as the
    program lists its contacts); ``surfaces``: the object surface of each contact; ``tips``:
    fingertip hemispheres.  Fingers without a contact keep their joint angles.
    """

    def __init__(self, hand: HandModel, obj: ObjectDef, grasp: GraspDef) -> None:
        self.hand = hand
        self.obj = obj
        self.grasp = grasp
        order: list[int] = []
        for c in grasp.contacts:
            i = hand.finger_index(c.finger)
            if i in order:
                raise DexError(f"grasp '{grasp.name}': finger '{c.finger}' has two contacts")
            order.append(i)
        if not order:
            raise DexError(f"grasp '{grasp.name}' has no contacts")
        self.contact_fingers: tuple[int, ...] = tuple(order)
        self.contacts = tuple(grasp.contacts)
        self.contact_finger_names: tuple[str, ...] = tuple(hand.finger_names[i] for i in order)
        self.n = len(order)
        self.surfaces: tuple[Surface, ...] = tuple(object_surface(obj, c.surface) for c in self.contacts)
        self.tips: tuple[HemisphereTip, ...] = tuple(HemisphereTip(hand.tip_radius[i]) for i in order)
        self.radius = hand.tip_radius[list(order)].copy()
        self.xi0 = np.array([c.params for c in self.contacts], dtype=float).reshape(self.n, 2)
        self.tip_joint_ids = [hand.tip_joint_ids[i] for i in order]
        self.tip_H = hand.tip_placements[list(order)].copy()
        # Every finger in contact: fingertip poses of the hand are the contact rows, permuted.
        self._all_fingers = sorted(order) == list(range(hand.fno))
        self._finger_rows = np.argsort(np.asarray(order))  # hand finger -> contact row
        self._zeros3 = np.zeros((self.n, 3))
        self._radius_col = self.radius[:, None].copy()
        # Object surfaces grouped by identity of kind (one pack call per distinct surface).
        groups: dict[int, list[int]] = {}
        keys: list[Surface] = []
        for k, s in enumerate(self.surfaces):
            for gi, ref in enumerate(keys):
                if ref is s or _same_surface(ref, s):
                    groups[gi].append(k)
                    break
            else:
                keys.append(s)
                groups[len(keys) - 1] = [k]
        self.surface_groups: list[tuple[Surface, np.ndarray | slice]] = [
            (keys[g], slice(None) if len(rows) == self.n else np.asarray(rows)) for g, rows in groups.items()
        ]
        # Finger groups by jno.
        by_jno: dict[int, list[int]] = {}
        for k, i in enumerate(order):
            by_jno.setdefault(hand.jno[i], []).append(k)
        self.groups: list[FingerGroup] = []
        reach = hand.reach[list(order)]
        for jno, rows in sorted(by_jno.items()):
            rows_a = np.asarray(rows)
            vidx = np.array(
                [np.arange(hand.joint_slices[order[k]].start, hand.joint_slices[order[k]].stop) for k in rows]
            ).reshape(len(rows), jno)
            row_scale = np.ones((len(rows), 9))
            row_scale[:, :6] = 1.0 / reach[rows_a, None]
            col_scale = np.ones((len(rows), jno + 4))
            col_scale[:, jno + 2 :] = np.array([self.surfaces[k].param_scale for k in rows])
            self.groups.append(
                FingerGroup(
                    rows=slice(None) if len(rows) == self.n else rows_a,
                    jno=jno,
                    v_index=vidx,
                    q_index=vidx.ravel(),
                    weights=row_scale[:, :, None] * col_scale[:, None, :],
                    row_scale=row_scale,
                    col_scale=col_scale,
                    underdetermined=jno + 4 > 7,
                    radius=self.radius[rows_a, None, None].copy(),
                    all_rows=len(rows) == self.n,
                )
            )
        self.reach = reach

    # ------------------------------------------------------------------ evaluation
    def object_pack(self, xi: np.ndarray) -> np.ndarray:
        """(n, 3, 6) object surface packs ``[r, J_r, n, J_n]`` in ``C_o`` at ``xi``."""
        if len(self.surface_groups) == 1:
            s, _ = self.surface_groups[0]
            return s.pack(xi)
        out = np.empty((self.n, 3, 6))
        for s, rows in self.surface_groups:
            out[rows] = s.pack(xi[rows])
        return out

    def evaluate(
        self, q: np.ndarray, eta: np.ndarray, xi: np.ndarray, position: np.ndarray, rotation: np.ndarray
    ) -> Evaluation:
        """Everything at one configuration: one Pinocchio call, then batched numpy."""
        hand = self.hand
        pin.computeJointJacobians(hand.model, hand.data, q)
        omi = hand.data.oMi
        tip_h = np.array([omi[j].homogeneous for j in self.tip_joint_ids]) @ self.tip_H
        tip_rot = tip_h[:, :3, :3]
        tip_pos = tip_h[:, :3, 3]
        tip_pack = unit_sphere_pack(eta)
        h_t = tip_rot @ tip_pack  # hand-frame [n_t, A_f dn/de1, A_f dn/de2]
        tip_normal = h_t[:, :, 0]
        tip_point = tip_pos + self._radius_col * tip_normal
        obj_pack = self.object_pack(xi)
        h_o = rotation @ obj_pack  # hand-frame [A r, A J_r, A n, A J_n]
        obj_vec = h_o[:, :, 0]
        obj_normal = h_o[:, :, 3]
        obj_point = position + obj_vec
        n = self.n
        sk = skew_batch(np.concatenate([tip_point, tip_normal, obj_vec, obj_normal])).reshape(4, n, 3, 3)
        jw = np.asarray(hand.data.J)
        lins: list[np.ndarray] = []
        angs: list[np.ndarray] = []
        ms: list[np.ndarray] = []
        for g in self.groups:
            cols = jw[:, g.v_index]  # (6, n_g, jno)
            ang = cols[3:].transpose(1, 0, 2)
            if g.all_rows:
                sa = sk[0:2] @ ang  # S(p_c) J_w, S(n_t) J_w
                ht, ho = h_t, h_o
            else:
                sa = sk[0:2, g.rows] @ ang
                ht, ho = h_t[g.rows], h_o[g.rows]
            lin = cols[:3].transpose(1, 0, 2) - sa[0]
            jno = g.jno
            m = np.zeros((ang.shape[0], 9, jno + 4))
            m[:, 0:3, :jno] = lin
            m[:, 6:9, :jno] = -sa[1]
            m[:, 3:6, jno : jno + 2] = g.radius * ht[:, :, 1:3]
            m[:, 6:9, jno : jno + 2] = ht[:, :, 1:3]
            m[:, 3:6, jno + 2 :] = -ho[:, :, 1:3]
            m[:, 6:9, jno + 2 :] = ho[:, :, 4:6]
            lins.append(lin)
            angs.append(ang)
            ms.append(m)
        return Evaluation(
            q, eta, xi, position, rotation, tip_pos, tip_rot, tip_pack, tip_normal, tip_point,
            obj_pack, obj_point, obj_vec, obj_normal, sk[2:4], lins, angs, ms,
        )

    def rhs(self, ev: Evaluation, twist: np.ndarray) -> np.ndarray:
        """``R'_i (v, w)`` for all contacts: (n, 9)."""
        sw = ev.skews @ twist[3:]  # (2, n, 3)
        return np.concatenate([twist[:3] - sw[0], self._zeros3, sw[1]], axis=1)

    def split(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Views ``(q, eta, xi)`` of a stacked state vector ``y = (q, eta, xi)``."""
        nq, n = self.hand.nq, self.n
        return y[:nq], y[nq : nq + 2 * n].reshape(n, 2), y[nq + 2 * n :].reshape(n, 2)

    def stack(self, q: np.ndarray, eta: np.ndarray, xi: np.ndarray) -> np.ndarray:
        """The stacked state vector ``y = (q, eta, xi)``."""
        return np.concatenate([q, np.ravel(eta), np.ravel(xi)])

    def rates_y(self, ev: Evaluation, twist: np.ndarray) -> np.ndarray:
        """``y_dot = (theta_dot, eta_dot, xi_dot)`` stacked, from ``*M'_i R'_i (v, w)`` (sec. 3.3)."""
        b = self.rhs(ev, twist)
        nq, n = self.hand.nq, self.n
        ydot = np.zeros(nq + 4 * n)
        if len(self.groups) == 1:
            g = self.groups[0]
            x = _lsq(ev.M[0] * g.weights, b * g.row_scale, g.underdetermined) * g.col_scale
            jno = g.jno
            ydot[g.q_index] = x[:, :jno].ravel()
            ydot[nq:] = x[:, jno:].reshape(n, 2, 2).transpose(1, 0, 2).ravel()  # (eta, xi) blocks
            return ydot
        etadot = np.empty((n, 2))
        xidot = np.empty((n, 2))
        for g, m in zip(self.groups, ev.M, strict=True):
            x = _lsq(m * g.weights, b[g.rows] * g.row_scale, g.underdetermined) * g.col_scale
            jno = g.jno
            ydot[g.q_index] = x[:, :jno].ravel()
            etadot[g.rows] = x[:, jno : jno + 2]
            xidot[g.rows] = x[:, jno + 2 :]
        ydot[nq : nq + 2 * n] = etadot.ravel()
        ydot[nq + 2 * n :] = xidot.ravel()
        return ydot

    def rates(self, ev: Evaluation, twist: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(theta_dot (nq,), eta_dot (n, 2), xi_dot (n, 2))`` from ``*M'_i R'_i (v, w)`` (sec. 3.3)."""
        qd, ed, xd = self.split(self.rates_y(ev, twist))
        return qd, ed.copy(), xd.copy()

    def sigma_min(self, ev: Evaluation) -> np.ndarray:
        """Smallest singular value (n,) of each dimensionless ``M'_i`` (singularity measure)."""
        out = np.empty(self.n)
        for g, m in zip(self.groups, ev.M, strict=True):
            ms = m * g.weights
            if g.underdetermined:
                s = np.linalg.svd(ms, compute_uv=False)
                out[g.rows] = s[:, 6]  # rank 7 is the full rank of the rolling system
            else:
                ev_ = np.linalg.eigvalsh(ms.transpose(0, 2, 1) @ ms)
                out[g.rows] = np.sqrt(np.maximum(ev_[:, 0], 0.0))
        return out

    def residual(self, ev: Evaluation) -> np.ndarray:
        """Contact residual (n, 6): point mismatch (fingertip - object, m) and ``n_t + n_o``."""
        return np.concatenate([ev.tip_point - ev.obj_point, ev.tip_normal + ev.obj_normal], axis=1)

    def newton_correction(self, ev: Evaluation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One Gauss-Newton projection step back onto the contact manifold, object held fixed.

        The residual's Jacobian in ``(theta, eta, xi)`` is ``M'`` with its first two row blocks
        added: ``[[J_c, A_f J_r^t, -A_o J_r^o], [-S(n_t) J_w, A_f J_n^t, A_o J_n^o]]``.  The
        minimum-norm (dimensionless) correction is returned as ``(dq, deta, dxi)``.
        """
        res = self.residual(ev)
        dq = np.zeros(self.hand.nq)
        deta = np.empty((self.n, 2))
        dxi = np.empty((self.n, 2))
        for g, m in zip(self.groups, ev.M, strict=True):
            k = np.concatenate([m[:, 0:3] + m[:, 3:6], m[:, 6:9]], axis=1)
            rs = np.concatenate([g.row_scale[:, 0:3], g.row_scale[:, 6:9]], axis=1)
            ks = k * rs[:, :, None] * g.col_scale[:, None, :]
            x = -truncated_lstsq(ks, res[g.rows] * rs, CONTACT_RANK) * g.col_scale
            jno = g.jno
            dq[g.q_index] = x[:, :jno].ravel()
            deta[g.rows] = x[:, jno : jno + 2]
            dxi[g.rows] = x[:, jno + 2 :]
        return dq, deta, dxi

    # ------------------------------------------------------------------ states
    def make_state(self, ev: Evaluation, t: float, twist: np.ndarray, sigma: np.ndarray | None = None) -> KinematicState:
        """The :class:`KinematicState` of ``ev`` (derived contact data computed on first use)."""
        return KinematicState(t, twist, self.sigma_min(ev) if sigma is None else sigma, self, ev)

    def derive(self, states: Sequence[KinematicState]) -> list[dict[str, Any]]:
        """Contact frames ``A_o_i,o``, ``A_t_i,f`` (sec. 3.3), ``gamma_i``, ``A_o,t`` (sec. 3.4),
        gaps, fingertip poses and contact Jacobians of many states at once (vectorised)."""
        hand = self.hand
        evs = [st.cache for st in states]
        big, n = len(evs), self.n
        obj_n = np.array([e.obj_pack[:, :, 3] for e in evs]).reshape(-1, 3)
        tip_n = np.array([e.tip_pack[:, :, 0] for e in evs]).reshape(-1, 3)
        frames = normal_frames(np.concatenate([obj_n, tip_n])).reshape(2, big, n, 3, 3)
        a_oi, a_ti = frames[0], frames[1]
        rot = np.array([e.rotation for e in evs])
        tip_rot = np.array([e.tip_rot for e in evs])
        tip_pos = np.array([e.tip_pos for e in evs])
        x_o = a_oi[..., 0] @ rot.transpose(0, 2, 1)
        ht = tip_rot @ a_ti
        gamma = contact_angles(ht[..., 0].reshape(-1, 3), ht[..., 1].reshape(-1, 3), x_o.reshape(-1, 3))
        a_ot = contact_rotation_ot(gamma).reshape(big, n, 3, 3)
        gamma = gamma.reshape(big, n)
        obj_point = np.array([e.obj_point for e in evs])
        tip_point = np.array([e.tip_point for e in evs])
        obj_normal = np.array([e.obj_normal for e in evs])
        gap = ((tip_pos - obj_point) * obj_normal).sum(axis=2) - self.radius
        d = tip_point - obj_point
        mismatch = np.sqrt((d * d).sum(axis=2))
        jac_rows: list[list[np.ndarray]] = [[np.empty(0)] * n for _ in range(big)]
        for gi, g in enumerate(self.groups):
            lin = np.array([e.lin[gi] for e in evs])
            ang = np.array([e.ang[gi] for e in evs])
            jac = np.concatenate([lin, ang], axis=2)  # (big, n_g, 6, jno)
            rows = np.arange(n)[g.rows]
            for k in range(big):
                for r, jj in zip(rows, jac[k], strict=True):
                    jac_rows[k][int(r)] = jj
        if self._all_fingers:
            fps, frs = tip_pos[:, self._finger_rows], tip_rot[:, self._finger_rows]
        else:
            fps = np.empty((big, hand.fno, 3))
            frs = np.empty((big, hand.fno, 3, 3))
            for k, e in enumerate(evs):
                pin.forwardKinematics(hand.model, hand.data, e.q)
                fps[k], frs[k] = hand.tip_poses_from_data(range(hand.fno))
        return [
            {
                "gamma": gamma[k],
                "A_ot": a_ot[k],
                "contact_rotations": a_oi[k],
                "tip_contact_rotations": a_ti[k],
                "gap": gap[k],
                "mismatch": mismatch[k],
                "fingertip_positions": fps[k],
                "fingertip_rotations": frs[k],
                "jacobians": tuple(jac_rows[k]),
            }
            for k in range(big)
        ]


ROLLING_RANK = 7
"""Rank of each finger's rolling system M': 3 velocity, 2 tangency and 2 normal conditions."""

CONTACT_RANK = 5
"""Rank of the contact conditions (coincident points: 3, antiparallel unit normals: 2)."""


def truncated_lstsq(m: np.ndarray, b: np.ndarray, rank: int) -> np.ndarray:
    """Minimum-norm least squares through the ``rank`` largest singular values, batched.

    (k, r, u), (k, r) -> (k, u).  Truncating at the known rank (rather than at a relative
    tolerance) keeps rows that are dependent only up to the contact residual from being
    inverted.
    """
    u, s, vt = np.linalg.svd(m, full_matrices=False)
    coef = (u[:, :, :rank].transpose(0, 2, 1) @ b[:, :, None])[:, :, 0] / s[:, :rank]
    return (vt[:, :rank].transpose(0, 2, 1) @ coef[:, :, None])[:, :, 0]


def _lsq(m: np.ndarray, b: np.ndarray, underdetermined: bool) -> np.ndarray:
    """Batched least-squares solution of ``m x = b``: (k, 9, u), (k, 9) -> (k, u).

    Full column rank (u = 7): the left generalised inverse ``(m^T m)^-1 m^T`` (normal
    equations).  More unknowns than the rolling rank: the minimum-norm solution.
    """
    if underdetermined:
        return truncated_lstsq(m, b, ROLLING_RANK)
    mt = m.transpose(0, 2, 1)
    return np.linalg.solve(mt @ m, mt @ b[:, :, None])[:, :, 0]


def _same_surface(a: Surface, b: Surface) -> bool:
    """Whether two surfaces evaluate identically (same class, name and parameters)."""
    if type(a) is not type(b) or a.name != b.name:
        return False
    va, vb = vars(a), vars(b)
    if va.keys() != vb.keys():
        return False
    return all(np.array_equal(np.asarray(va[k]), np.asarray(vb[k])) for k in va)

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
When every finger has full column rank, all ``M'_i`` and ``R'_i`` are filled into one
block-diagonal matrix (one scatter) and the normal equations of all fingers are one Cholesky
solve.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from msgspec import Struct

from dexlang.compiled.ir import GraspDef, ObjectDef
from dexlang.errors import DexError
from dexlang.kinematics.contact_frames import (
    contact_angles,
    contact_rotation_ot,
    normal_frames,
)
from dexlang.kinematics.hand_model import HandModel
from dexlang.kinematics.state import KinematicState
from dexlang.kinematics.surfaces import (
    _SPH_A8,
    _SPH_B8,
    _SPH_SIGN,
    HemisphereTip,
    Surface,
    object_surface,
)

__all__ = ["GraspGeometry", "Evaluation", "FingerGroup", "truncated_lstsq", "ROLLING_RANK", "CONTACT_RANK"]


def _dposv(a: np.ndarray, b: np.ndarray) -> Any:
    """LAPACK ``dposv`` (Cholesky solve) from ``scipy.linalg.lapack``, imported at the first
    solve: scipy.linalg costs 0.1-0.2 s to import, which the commands that load a hand without
    rolling it (``dex check --kinematics``, ``dex show``, a plan's preview) need not pay.  The
    first call puts scipy's function in this name's place, so later solves call it directly."""
    global _dposv  # noqa: PLW0603 - the name the solver calls, replaced once
    from scipy.linalg.lapack import dposv

    _dposv = dposv
    return dposv(a, b)


class FingerGroup(Struct, frozen=True):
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


class Evaluation:
    """Geometry and the rolling system at one configuration and object pose (all contacts).

    Holds the arrays the grasp's system was filled into (:meth:`GraspGeometry._system`: the
    packs, the scatter's sources, the stacked system and the fingertip placements); what every
    step reads is viewed at once, the rest on access, through the grasp's layout (the same
    views that :meth:`GraspGeometry.derive` makes of many evaluations at once).
    """

    __slots__ = (
        "buf",
        "eta",
        "geometry",
        "gram",
        "obj_normal",
        "obj_point",
        "obj_vec",
        "packs",
        "position",
        "q",
        "rotation",
        "src",
        "system",
        "tip_h",
        "tip_normal",
        "tip_point",
        "xi",
        "y",
    )

    def __init__(
        self,
        geometry: GraspGeometry,
        q: np.ndarray,
        eta: np.ndarray,
        xi: np.ndarray,
        position: np.ndarray,
        rotation: np.ndarray,
        raw: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
        y: np.ndarray | None,
    ) -> None:
        self.geometry = geometry
        self.q, self.eta, self.xi = q, eta, xi
        self.position, self.rotation = position, rotation
        self.packs, self.src, self.buf, self.tip_h = raw  # (34 n,), (src,), (buf,), (n, 4, 4)
        self.y = y  # the stacked (q, eta, xi) when q, eta, xi are views of it
        self.gram: np.ndarray | None = None  # the dimensionless system's Gram matrix, once computed
        # what every step reads (the residual, the next step's rates) is made at once
        ht, h_o = geometry._ht(self.src), geometry._h_o(self.src)
        self.tip_point = ht[:, :3, 0]  # (n, 3) the contact point on the fingertip, hand frame
        self.tip_normal = ht[:, :3, 1]  # (n, 3) the fingertip normal, hand frame
        self.obj_vec = h_o[:, :, 0]  # (n, 3) A_o o r_o_i,o, hand-frame vector from the object origin
        self.obj_point = position + self.obj_vec  # (n, 3) the contact point on the object, hand frame
        self.obj_normal = h_o[:, :, 3]  # (n, 3) the object's outward normal, hand frame
        self.system = geometry._system_of(self.buf)  # (9 n, cols + 6): M' (SI) and R' stacked

    @property
    def tip_pos(self) -> np.ndarray:
        """(n, 3) ``C_f`` origins of the contact fingers."""
        return self.tip_h[:, :3, 3]

    @property
    def tip_rot(self) -> np.ndarray:
        """(n, 3, 3) ``C_f`` orientations."""
        return self.tip_h[:, :3, :3]

    @property
    def tip_pack(self) -> np.ndarray:
        """(n, 3, 3) ``[n_t, dn_t/de1, dn_t/de2]`` in ``C_f``."""
        return self.geometry._tip4(self.packs)[:, :3, 1:4]

    @property
    def obj_pack(self) -> np.ndarray:
        """(n, 3, 6) the object surface pack in ``C_o``."""
        return self.geometry._obj_pack(self.packs)

    @property
    def skews(self) -> np.ndarray:
        """(2, n, 3, 3) ``S(A_o r_o)``, ``S(n_o)`` for ``R'``."""
        return self.geometry._skews(self.buf)

    @property
    def lin(self) -> list[np.ndarray]:
        """Per group (n_g, 3, jno): the contact point's linear Jacobian."""
        return self.geometry._lins(self.src)

    @property
    def ang(self) -> list[np.ndarray]:
        """Per group (n_g, 3, jno): the angular Jacobian."""
        return self.geometry._angs(self.buf)

    @property
    def M(self) -> list[np.ndarray]:  # noqa: N802 - the report's name
        """Per group (n_g, 9, jno + 4): ``M'_i`` in SI."""
        return [self.buf[idx] for idx in self.geometry._m_index]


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
        self._tip_frames = [hand.tip_frame_ids[i] for i in order]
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
        self._init_system()

    def _init_system(self) -> None:
        """Index tables of the stacked system, filled by one scatter per evaluation.

        All contacts' ``M'_i`` form one block-diagonal matrix (row blocks in group order, the
        unknowns' columns in the order of ``y``), the ``R'_i`` are its last six columns;
        ``Evaluation.M`` are its blocks gathered out of it.
        """
        n, hand = self.n, self.hand
        nv = hand.model.nv
        blocks = [
            (int(k), gi, p) for gi, g in enumerate(self.groups) for p, k in enumerate(np.arange(n)[g.rows])
        ]
        # The unknowns' columns in the order of y = (theta, eta, xi) (contact fingers' joints only).
        nq = hand.nq
        ypos = []
        for k, gi, p in blocks:
            g = self.groups[gi]
            ypos.append(
                np.concatenate([g.v_index[p], nq + 2 * k + np.arange(2), nq + 2 * n + 2 * k + np.arange(2)])
            )
        order = np.sort(np.concatenate(ypos))
        colmap = [np.searchsorted(order, yp) for yp in ypos]
        nc = int(order.size)
        nt = nc + 6
        self._nc, self._nt = nc, nt
        size_c = 9 * n * nt
        # Hidden region after the matrix: skews (2, n, 3, 3), then each group's J_w (n_g, 3, jno).
        off_skew = size_c
        off_ang = []
        pos = off_skew + 18 * n
        for g in self.groups:
            n_g = g.v_index.shape[0]
            off_ang.append(pos)
            pos += n_g * 3 * g.jno
        self._buf_size = pos
        self._off_skew = off_skew
        self._off_ang = off_ang
        # Source vector: each group's L = K @ Q (n_g, jno, 3, 2), HT (n, 4, 4), H_o (3, n, 6) (the
        # contacts side by side: one 2-D product A_o [packs]) and J (6, nv) flattened column-major.
        src_l = []
        p0 = 0
        for g in self.groups:
            src_l.append(p0)
            p0 += g.v_index.shape[0] * g.jno * 6
        src_ht = p0
        src_ho = src_ht + 16 * n
        src_j = src_ho + 18 * n
        self._src_ht, self._src_ho, self._src_j = src_ht, src_ho, src_j
        self._src_len = src_j + 6 * nv
        self._src_parts = [
            (o, (g.v_index.shape[0], g.jno * 3)) for o, g in zip(src_l, self.groups, strict=True)
        ]
        dst: list[int] = []
        src: list[int] = []
        coef: list[float] = []

        def put(d: int, s_: int, c: float = 1.0) -> None:
            dst.append(d)
            src.append(s_)
            coef.append(c)

        skew_entries = (
            (0, 1, 2, -1.0),
            (0, 2, 1, 1.0),
            (1, 0, 2, 1.0),
            (1, 2, 0, -1.0),
            (2, 0, 1, -1.0),
            (2, 1, 0, 1.0),
        )
        template = np.zeros(self._buf_size)
        for b, (k, gi, p) in enumerate(blocks):
            g = self.groups[gi]
            jno, r0, cm = g.jno, 9 * b, colmap[b]

            def at(i: int, j: int, r0: int = r0) -> int:
                return (r0 + i) * nt + j

            for i in range(3):
                for j in range(jno):
                    base = src_l[gi] + ((p * jno + j) * 3 + i) * 2
                    put(at(i, cm[j]), base)
                    put(at(6 + i, cm[j]), base + 1)
                for a in range(2):
                    put(at(3 + i, cm[jno + a]), src_ht + k * 16 + i * 4 + 2 + a, float(self.radius[k]))
                    put(at(6 + i, cm[jno + a]), src_ht + k * 16 + i * 4 + 2 + a)
                    put(at(3 + i, cm[jno + 2 + a]), src_ho + (i * n + k) * 6 + 1 + a, -1.0)
                    put(at(6 + i, cm[jno + 2 + a]), src_ho + (i * n + k) * 6 + 4 + a)
                template[at(i, nc + i)] = 1.0
            for rr, cc, comp, sign in skew_entries:
                put(at(rr, nc + 3 + cc), src_ho + (comp * n + k) * 6 + 0, -sign)  # -S(A_o r_o)
                put(at(6 + rr, nc + 3 + cc), src_ho + (comp * n + k) * 6 + 3, sign)  # S(n_o)
                put(off_skew + (0 * n + k) * 9 + rr * 3 + cc, src_ho + (comp * n + k) * 6 + 0, sign)
                put(off_skew + (1 * n + k) * 9 + rr * 3 + cc, src_ho + (comp * n + k) * 6 + 3, sign)
            for i in range(3):
                for j in range(jno):
                    put(off_ang[gi] + (p * 3 + i) * jno + j, src_j + int(g.v_index[p, j]) * 6 + 3 + i)
        self._dst = np.array(dst, dtype=np.intp)
        self._src = np.array(src, dtype=np.intp)
        self._coef = np.array(coef)
        self._template = template
        # K = [S(w_j) | v_j] (n_g, jno, 3, 4) gathered from J with signs.
        self._kidx = []
        self._ksign = []
        for g in self.groups:
            n_g, jno = g.v_index.shape
            kidx = np.zeros((n_g, jno, 3, 4), dtype=np.intp)
            ksign = np.zeros((n_g, jno, 3, 4))
            for p in range(n_g):
                for j in range(jno):
                    col = int(g.v_index[p, j])
                    for rr, cc, comp, sign in skew_entries:
                        kidx[p, j, rr, cc] = col * 6 + 3 + comp
                        ksign[p, j, rr, cc] = sign
                    for rr in range(3):
                        kidx[p, j, rr, 3] = col * 6 + rr
                        ksign[p, j, rr, 3] = 1.0
            self._kidx.append(kidx.reshape(n_g, jno * 3, 4))
            self._ksign.append(ksign.reshape(n_g, jno * 3, 4))
        # Each group's M blocks: flat indices (n_g, 9, jno + 4) into the stacked system.
        self._m_index = []
        for gi in range(len(self.groups)):
            self._m_index.append(
                np.array(
                    [
                        (9 * b + np.arange(9))[:, None] * nt + colmap[b][None, :]
                        for b, (_, gj, _) in enumerate(blocks)
                        if gj == gi
                    ]
                )
            )

        # Tip pack (n, 4, 4): rows 0-2 [r n, n, dn/de1, dn/de2], row 3 [1, 0, 0, 0], and, when
        # every object surface has a product form, the object packs (n, 3, 6) after them: one
        # gather from F = [cos z, sin z, z, 1, 0], z = (eta, xi) flattened.
        def f_index(t8: np.ndarray, base: int) -> np.ndarray:
            table = np.array(
                [
                    base,
                    base + 1,
                    4 * n + base,
                    4 * n + base + 1,
                    8 * n + base,
                    8 * n + base + 1,
                    12 * n,
                    12 * n + 1,
                ]
            )
            return table[t8]

        sph8_a, sph8_b = _SPH_A8, _SPH_B8
        ta, tb, ts = [], [], []
        for k in range(n):
            e = np.array([i * 3 + max(cc - 1, 0) for i in range(3) for cc in range(4)])
            a16 = np.concatenate([sph8_a[e], [6, 7, 7, 7]])
            b16 = np.concatenate([sph8_b[e], [6, 7, 7, 7]])
            s16 = np.concatenate(
                [_SPH_SIGN[e] * np.tile([self.radius[k], 1.0, 1.0, 1.0], 3), [1.0, 0.0, 0.0, 0.0]]
            )
            ta.append(f_index(a16, 2 * k))
            tb.append(f_index(b16, 2 * k))
            ts.append(s16)
        forms = [sf.product_form() for sf in self.surfaces]
        self._obj_in_gather = all(f is not None for f in forms)
        if self._obj_in_gather:  # object packs as (3, n, 6)
            oa, ob, oc = [], [], []
            for k, (a18, b18, c18) in enumerate(forms):  # type: ignore[misc]
                oa.append(f_index(np.asarray(a18), 2 * n + 2 * k).reshape(3, 6))
                ob.append(f_index(np.asarray(b18), 2 * n + 2 * k).reshape(3, 6))
                oc.append(np.asarray(c18, dtype=float).reshape(3, 6))
            ta.append(np.stack(oa, axis=1).ravel())
            tb.append(np.stack(ob, axis=1).ravel())
            ts.append(np.stack(oc, axis=1).ravel())
        self._trig_a = np.concatenate(ta).astype(np.intp)
        self._trig_b = np.concatenate(tb).astype(np.intp)
        self._trig_s = np.concatenate(ts)
        # F's scratch (consumed at once by the gather): [cos z, sin z, z, 1, 0].
        self._f = np.empty(12 * n + 2)
        self._f[12 * n :] = (1.0, 0.0)
        self._f_cos, self._f_sin, self._f_z = (
            self._f[: 4 * n],
            self._f[4 * n : 8 * n],
            self._f[8 * n : 12 * n],
        )
        # Dimensionless weights of the stacked system and the scatter of its solution into y_dot.
        wmat = np.zeros((9 * n, nt))
        xscale = np.zeros(nc)
        ydst = np.zeros(nc, dtype=np.intp)
        for b, (_, gi, p) in enumerate(blocks):
            g = self.groups[gi]
            cm = colmap[b]
            wmat[9 * b : 9 * b + 9, cm] = g.weights[p]
            wmat[9 * b : 9 * b + 9, nc:] = g.row_scale[p][:, None]
            xscale[cm] = g.col_scale[p]
            ydst[cm] = ypos[b]
        self._wmat = wmat
        wflat = np.ones(self._buf_size)
        wflat[: wmat.size] = wmat.ravel()
        self._coef_w = self._coef * wflat[self._dst]
        self._template_w = self._template * wflat
        self._xscale = xscale
        self._ydst = ydst
        self._ny = nq + 4 * n
        self._y_order = nc == self._ny  # the solution is y_dot itself (every finger in contact)
        self._fast = not any(g.underdetermined for g in self.groups)
        # Diagonal blocks of the Gram matrix, per group: flat indices (n_g, w, w).
        self._gram_blocks = []
        for gi in range(len(self.groups)):
            idx = []
            for b, (_, gj, _) in enumerate(blocks):
                if gj == gi:
                    cols = colmap[b]
                    idx.append(cols[:, None] * nt + cols[None, :])
            self._gram_blocks.append(np.array(idx))
        self._ws = self._workspace()
        self._buf, self._buf_w = self._template.copy(), self._template_w.copy()  # SI, dimensionless
        self._ws_system = self._system_of(self._buf_w)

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

    def _system(
        self, q: np.ndarray, z: np.ndarray, position: np.ndarray, rotation: np.ndarray, scaled: bool = False
    ) -> tuple[np.ndarray, ...]:
        """One Pinocchio call, then the stacked system (see :meth:`_init_system`) by one scatter.

        ``z``: (4 n,) the flattened ``eta`` then ``xi``; ``scaled``: fill the dimensionless system.
        """
        hand = self.hand
        model, data = hand.model, hand.data
        pin.computeJointJacobians(model, data, q)
        ufp = pin.updateFramePlacement
        tip_h = np.array([ufp(model, data, f).homogeneous for f in self._tip_frames])  # C_f in C_h
        # Every system is filled into one workspace: a stage's is consumed at once, an
        # evaluation copies its arrays (_evaluation).
        packs, src, tip4, obj_pack, obj_2d, ht, h_o, h_o_2d, j_dst, parts, qms = self._ws
        f = self._f
        np.cos(z, out=self._f_cos)
        np.sin(z, out=self._f_sin)
        self._f_z[:] = z
        if self._obj_in_gather:
            np.multiply(f[self._trig_a], f[self._trig_b], out=packs)
            packs *= self._trig_s
        else:
            tips = packs[: 16 * self.n]
            np.multiply(f[self._trig_a], f[self._trig_b], out=tips)
            tips *= self._trig_s
            obj_pack[:] = self.object_pack(z[2 * self.n :].reshape(self.n, 2))
        # The scatter's sources side by side: each group's K Q, then ht, h_o and J.
        np.matmul(tip_h, tip4, out=ht)  # hand frame [[p_c, n_t, A_f dn/de1, A_f dn/de2], [1, 0, 0, 0]]
        np.dot(rotation, obj_2d, out=h_o_2d)  # hand-frame [A r, A J_r, A n, A J_n]
        jflat = j_dst  # J (6, nv) column-major, J[r, c] at 6 c + r
        np.copyto(j_dst.reshape(-1, 6), data.J.T)
        for g, kidx, ksign, part, qm in zip(self.groups, self._kidx, self._ksign, parts, qms, strict=True):
            # [S(w_j) | v_j] [p_c; 1] = J_c column, [S(w_j) | v_j] [n_t; 0] = -S(n_t) w_j
            np.matmul(jflat[kidx] * ksign, ht[g.rows][:, :, 0:2] if qm is None else qm, out=part)
        # the stacked system: its constant entries are in place (each buffer was filled with
        # its template once, and only the scatter's entries change)
        buf = self._buf_w if scaled else self._buf
        buf[self._dst] = src[self._src] * (self._coef_w if scaled else self._coef)
        return tip_h, tip4, ht, obj_pack, h_o, parts, buf

    def _workspace(self) -> tuple[Any, ...]:
        """The workspace of :meth:`_system` (made once): its packs and sources and the views it
        fills (the stacked systems are ``_buf`` and ``_buf_w``)."""
        n = self.n
        packs = np.empty(34 * n)
        src = np.empty(self._src_len)
        ht = self._ht(src)
        return (
            packs,
            src,
            self._tip4(packs),
            self._obj_pack(packs),
            packs[16 * n :].reshape(3, 6 * n),
            ht,
            self._h_o(src),
            src[self._src_ho : self._src_ho + 18 * n].reshape(3, 6 * n),
            src[self._src_j :],
            self._parts(src),
            [ht[:, :, 0:2] if g.all_rows else None for g in self.groups],
        )

    # The layout of the system's arrays: views of one evaluation's (packs (34 n,), src, buf) or,
    # with leading axes, of many stacked (derive).
    def _tip4(self, packs: np.ndarray) -> np.ndarray:
        """(..., n, 4, 4) the fingertip packs (rows 0-2 ``[r n, n, dn/de1, dn/de2]``)."""
        return packs[..., : 16 * self.n].reshape(packs.shape[:-1] + (self.n, 4, 4))

    def _obj_pack(self, packs: np.ndarray) -> np.ndarray:
        """(..., n, 3, 6) the object packs ``[r, J_r, n, J_n]`` in ``C_o``."""
        n = self.n
        return np.swapaxes(packs[..., 16 * n :].reshape(packs.shape[:-1] + (3, n, 6)), -3, -2)

    def _ht(self, src: np.ndarray) -> np.ndarray:
        """(..., n, 4, 4) hand-frame ``[[p_c, n_t, A_f dn/de1, A_f dn/de2], [1, 0, 0, 0]]``."""
        return src[..., self._src_ht : self._src_ht + 16 * self.n].reshape(src.shape[:-1] + (self.n, 4, 4))

    def _h_o(self, src: np.ndarray) -> np.ndarray:
        """(..., n, 3, 6) hand-frame ``[A r, A J_r, A n, A J_n]``."""
        n, o = self.n, self._src_ho
        return np.swapaxes(src[..., o : o + 18 * n].reshape(src.shape[:-1] + (3, n, 6)), -3, -2)

    def _parts(self, src: np.ndarray) -> list[np.ndarray]:
        """Per group (..., n_g, 3 jno, 2) the products ``K Q``."""
        return [
            src[..., o : o + a * b * 2].reshape(src.shape[:-1] + (a, b, 2)) for o, (a, b) in self._src_parts
        ]

    def _lins(self, src: np.ndarray) -> list[np.ndarray]:
        """Per group (..., n_g, 3, jno) the contact point's linear Jacobian."""
        return [
            np.swapaxes(p.reshape(p.shape[:-3] + (p.shape[-3], g.jno, 3, 2))[..., 0], -1, -2)
            for p, g in zip(self._parts(src), self.groups, strict=True)
        ]

    def _angs(self, buf: np.ndarray) -> list[np.ndarray]:
        """Per group (..., n_g, 3, jno) the angular Jacobian."""
        return [
            buf[..., o : o + g.v_index.shape[0] * 3 * g.jno].reshape(buf.shape[:-1] + (-1, 3, g.jno))
            for g, o in zip(self.groups, self._off_ang, strict=True)
        ]

    def _skews(self, buf: np.ndarray) -> np.ndarray:
        """(..., 2, n, 3, 3) ``S(A_o r_o)``, ``S(n_o)``."""
        n = self.n
        return buf[..., self._off_skew : self._off_skew + 18 * n].reshape(buf.shape[:-1] + (2, n, 3, 3))

    def _system_of(self, buf: np.ndarray) -> np.ndarray:
        """(..., 9 n, nt) the stacked system."""
        return buf[..., : 9 * self.n * self._nt].reshape(buf.shape[:-1] + (9 * self.n, self._nt))

    def evaluate(
        self, q: np.ndarray, eta: np.ndarray, xi: np.ndarray, position: np.ndarray, rotation: np.ndarray
    ) -> Evaluation:
        """Everything at one configuration: one Pinocchio call, then batched numpy."""
        z = np.concatenate((np.ravel(eta), np.ravel(xi)))
        return self._evaluation(q, eta, xi, z, position, rotation, None)

    def _evaluate_y(self, y: np.ndarray, position: np.ndarray, rotation: np.ndarray) -> Evaluation:
        """:meth:`evaluate` at the stacked state ``y`` (``q``, ``eta``, ``xi`` are views of it)."""
        q, eta, xi = self.split(y)
        return self._evaluation(q, eta, xi, y[self.hand.nq :], position, rotation, y)

    def _evaluation(
        self,
        q: np.ndarray,
        eta: np.ndarray,
        xi: np.ndarray,
        z: np.ndarray,
        position: np.ndarray,
        rotation: np.ndarray,
        y: np.ndarray | None,
    ) -> Evaluation:
        tip_h = self._system(q, z, position, rotation)[0]
        packs, src, buf = self._ws[0], self._ws[1], self._buf
        return Evaluation(
            self, q, eta, xi, position, rotation, (packs.copy(), src.copy(), buf.copy(), tip_h), y
        )

    def _stage_rates(
        self, y: np.ndarray, position: np.ndarray, rotation: np.ndarray, twist: np.ndarray
    ) -> np.ndarray:
        """``rates_y`` at the stacked state ``y`` without building an :class:`Evaluation`
        (only when every finger has full column rank); LinAlgError when exactly singular."""
        nq = self.hand.nq
        self._system(y[:nq], y[nq:], position, rotation, scaled=True)
        cs = self._ws_system
        return self._solve(cs, cs.T @ cs, twist)

    def _gram(self, ev: Evaluation) -> np.ndarray:
        """The Gram matrix of the dimensionless stacked system (cached on ``ev``)."""
        a = ev.gram
        if a is None:
            assert ev.system is not None  # every evaluation builds its system
            cs = ev.system * self._wmat
            a = ev.gram = cs.T @ cs
        return a

    def _solve(self, system: np.ndarray, gram: np.ndarray | None, twist: np.ndarray) -> np.ndarray:
        """``y_dot`` from the stacked system: the normal equations of all fingers at once."""
        nc = self._nc
        if gram is None:
            cs = system * self._wmat
            gram = cs.T @ cs
        rhs = gram[:nc, nc:] @ twist
        nrm = gram[:nc, :nc]
        x, info = _dposv(nrm.T, rhs)[1:]
        if info != 0:
            x = np.linalg.solve(nrm, rhs)
        if self._y_order:
            return x * self._xscale
        ydot = np.zeros(self._ny)
        ydot[self._ydst] = x * self._xscale
        return ydot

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
        if self._fast and ev.system is not None:
            return self._solve(ev.system, self._gram(ev), twist)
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
        gram = None if ev.system is None else self._gram(ev).ravel()
        if gram is not None and len(self.groups) == 1 and not self.groups[0].underdetermined:
            lam = np.linalg.eigvalsh(gram[self._gram_blocks[0]])
            return np.sqrt(np.maximum(lam[:, 0], 0.0))
        out = np.empty(self.n)
        for g, m, blocks in zip(self.groups, ev.M, self._gram_blocks, strict=True):
            if g.underdetermined:
                s = np.linalg.svd(m * g.weights, compute_uv=False)
                out[g.rows] = s[:, 6]  # rank 7 is the full rank of the rolling system
            else:
                if gram is None:
                    ms = m * g.weights
                    a = ms.transpose(0, 2, 1) @ ms
                else:
                    a = gram[blocks]  # the diagonal blocks (M'_i^T M'_i, dimensionless)
                ev_ = np.linalg.eigvalsh(a)
                out[g.rows] = np.sqrt(np.maximum(ev_[:, 0], 0.0))
        return out

    def singular_free(self, evs: Sequence[Evaluation], threshold: float) -> bool:
        """Whether no finger of any of ``evs`` has ``sigma_min`` below ``threshold`` (sure when
        True; when False at least one may, and :meth:`sigma_min` tells): the diagonal Gram
        blocks minus a little more than ``threshold**2`` have a Cholesky factor, one batched
        call (no eigenvalues).  Every group must have full column rank.  The margin (1 % of
        ``threshold**2``) must exceed the rounding of the blocks (about 1e-16 of their norm, of
        order 1): it does for the default threshold 1e-3, not for thresholds below about 1e-6."""
        if not evs:
            return True
        if any(g.underdetermined for g in self.groups) or any(ev.system is None for ev in evs):
            return False
        grams = np.array([self._gram(ev) for ev in evs]).reshape(len(evs), -1)
        # the margin keeps rounding (about 1e-16 of the blocks' norm) from deciding the boundary
        shift = 1.01 * threshold**2
        try:
            for blocks in self._gram_blocks:
                a = grams[:, blocks]
                a -= shift * np.eye(a.shape[-1])
                np.linalg.cholesky(a)
        except np.linalg.LinAlgError:
            return False
        return True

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
    def make_state(
        self, ev: Evaluation, t: float, twist: np.ndarray, sigma: np.ndarray | None = None
    ) -> KinematicState:
        """The :class:`KinematicState` of ``ev`` (``sigma`` and the derived contact data computed
        on first use when not given)."""
        return KinematicState(t, twist, sigma, self, ev)

    def derive(self, states: Sequence[KinematicState]) -> dict[str, Any]:
        """Contact frames ``A_o_i,o``, ``A_t_i,f`` (sec. 3.3), ``gamma_i``, ``A_o,t`` (sec. 3.4),
        gaps, fingertip poses and contact Jacobians of many states at once (vectorised), as
        arrays with the states on the leading axis (``jacobians``: per contact (S, 6, jno_i)),
        together with the states' own evaluated data stacked the same way (:class:`StateStack`
        fields)."""
        hand = self.hand
        evs = [st.cache for st in states]
        big, n = len(evs), self.n
        # the evaluations' arrays stacked, and the views of them for all at once
        packs = np.array([e.packs for e in evs])
        src = np.array([e.src for e in evs])
        buf = np.array([e.buf for e in evs])
        tip_h = np.array([e.tip_h for e in evs])
        obj_pack = self._obj_pack(packs)
        h_o = self._h_o(src)
        obj_n = obj_pack[..., 3].reshape(-1, 3)
        tip_n = self._tip4(packs)[..., :3, 1].reshape(-1, 3)
        frames = normal_frames(np.concatenate([obj_n, tip_n])).reshape(2, big, n, 3, 3)
        a_oi, a_ti = frames[0], frames[1]
        rot = np.array([e.rotation for e in evs])
        tip_rot = np.ascontiguousarray(tip_h[..., :3, :3])
        tip_pos = np.ascontiguousarray(tip_h[..., :3, 3])
        x_o = a_oi[..., 0] @ rot.transpose(0, 2, 1)
        ht = tip_rot @ a_ti
        gamma = contact_angles(ht[..., 0].reshape(-1, 3), ht[..., 1].reshape(-1, 3), x_o.reshape(-1, 3))
        a_ot = contact_rotation_ot(gamma).reshape(big, n, 3, 3)
        gamma = gamma.reshape(big, n)
        position = np.array([e.position for e in evs])
        obj_point = position[:, None, :] + h_o[..., 0]
        tip_point = np.ascontiguousarray(self._ht(src)[..., :3, 0])
        obj_normal = np.ascontiguousarray(h_o[..., 3])
        gap = ((tip_pos - obj_point) * obj_normal).sum(axis=2) - self.radius
        d = tip_point - obj_point
        mismatch = np.sqrt((d * d).sum(axis=2))
        jacobians: list[np.ndarray] = [np.empty(0)] * n
        for g, lin, ang in zip(self.groups, self._lins(src), self._angs(buf), strict=True):
            jac = np.concatenate([lin, ang], axis=2)  # (big, n_g, 6, jno)
            for j, r in enumerate(np.arange(n)[g.rows]):
                jacobians[int(r)] = jac[:, j]
        if self._all_fingers:
            fps, frs = tip_pos[:, self._finger_rows], tip_rot[:, self._finger_rows]
        else:
            fps = np.empty((big, hand.fno, 3))
            frs = np.empty((big, hand.fno, 3, 3))
            for k, e in enumerate(evs):
                pin.forwardKinematics(hand.model, hand.data, e.q)
                fps[k], frs[k] = hand.tip_poses_from_data(range(hand.fno))
        return {
            "gamma": gamma,
            "A_ot": a_ot,
            "contact_rotations": a_oi,
            "tip_contact_rotations": a_ti,
            "gap": gap,
            "mismatch": mismatch,
            "fingertip_positions": fps,
            "fingertip_rotations": frs,
            "jacobians": tuple(jacobians),
            "t": np.array([st.t for st in states]),
            "q": np.array([e.q for e in evs]),
            "eta": np.array([e.eta for e in evs]),
            "xi": np.array([e.xi for e in evs]),
            "object_position": position,
            "object_rotation": rot,
            "contact_points": obj_point,
            "normals": obj_normal,
            "tip_centers": tip_pos,
            "contact_points_object": np.ascontiguousarray(obj_pack[..., 0]),
        }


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

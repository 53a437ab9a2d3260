"""A hand as one Pinocchio model: fingers are serial branches from the universe frame ``C_h``.

Report sec. 3.2: the fingertip frame of finger *i* in the hand frame is
``h r_f,h = h r_b,h + A_b,h b r_f,b(theta)`` and ``A_f,h = A_b,h A_f,b(theta)``.  Here those
products are Pinocchio's forward kinematics of a model whose universe frame is ``C_h``: every
finger's first joint is placed at ``base * joints[0].origin``, each further joint at its own
``origin`` after the previous one, and the fingertip frame ``C_f`` is an operational frame at
``tip_origin`` after the last joint (IR conventions in :mod:`dexlang.compiled.ir`).  URDF hands
are loaded with ``pinocchio.buildModelFromUrdf`` and placed as the program says: the URDF's
root link sits at ``urdf_root`` in ``C_h`` (every joint and frame hanging from the universe is
moved by it, so forward kinematics, Jacobians and the URDF's visuals all follow), each finger is
the chain of joints from the universe to its tip link, ``C_f`` is an operational frame at the
finger's ``tip_origin`` in that link, and a joint's torque limits are the URDF's
``[-effort, effort]`` unless ``urdf_torque`` replaces them.

Only revolute one-degree-of-freedom joints are supported (the report's hands); a hand whose
fingers share a joint (a wrist) is rejected.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from dexlang.compiled.ir import HandDef, JointDef, Transform
from dexlang.errors import DexError

__all__ = ["HandModel"]

_AXIS_TOL = 1e-12


def _se3(t: Transform) -> pin.SE3:
    return pin.SE3(np.asarray(t.rotation, dtype=float), np.asarray(t.position, dtype=float))


def _joint_model(joint: JointDef) -> pin.JointModel:
    """The cheapest Pinocchio revolute joint model for ``joint.axis``."""
    axis = np.asarray(joint.axis, dtype=float)
    norm = float(np.linalg.norm(axis))
    if not np.isfinite(norm) or norm < 1e-9:
        raise DexError(f"joint '{joint.name}': rotation axis {axis.tolist()} is not a direction")
    axis = axis / norm
    for k, cls in enumerate((pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ)):
        unit = np.zeros(3)
        unit[k] = 1.0
        if np.allclose(axis, unit, atol=_AXIS_TOL, rtol=0.0):
            return cls()
    return pin.JointModelRevoluteUnaligned(axis)


def _place_root(model: pin.Model, root: pin.SE3) -> None:
    """Put the URDF's root link at ``root`` in ``C_h`` (the universe): every joint and frame
    attached to the universe is moved by it (the universe frame itself stays ``C_h``)."""
    for j in range(1, model.njoints):
        if model.parents[j] == 0:
            model.jointPlacements[j] = root * model.jointPlacements[j]
    for f in range(1, len(model.frames)):
        if model.frames[f].parentJoint == 0:
            model.frames[f].placement = root * model.frames[f].placement


def _chain(model: pin.Model, frame_id: int) -> list[int]:
    """The joints from the universe down to the joint carrying frame ``frame_id``, base first."""
    chain: list[int] = []
    j = int(model.frames[frame_id].parentJoint)
    while j != 0:
        chain.append(j)
        j = int(model.parents[j])
    chain.reverse()
    return chain


class HandModel:
    """The Pinocchio model of a hand and per-finger bookkeeping.

    Attributes (per finger lists are in the hand definition's finger order):

    * ``model``, ``data`` - the Pinocchio model (universe = ``C_h``) and its data;
    * ``name``, ``finger_names``, ``nq`` (= nv: all joints revolute);
    * ``joint_slices`` - slice of each finger's joints in ``q``; ``joint_names`` (as the hand
      definition names them; the Pinocchio model's joints are ``<finger>_<joint>``, URDF names
      are kept);
    * ``limits`` / ``torque_limits`` - (jno_i, 2) arrays of [lo, hi] rad / N·m;
    * ``tip_radius`` (fno,) m; ``tip_frame_ids``; ``tip_joint_ids`` (the joint carrying ``C_f``);
    * ``tip_placements`` (fno, 4, 4) - ``C_f`` in its parent joint frame;
    * ``jno`` - joints per finger; ``reach`` (fno,) - sum of link offsets plus tip radius, m,
      the characteristic length used to make the rolling equations dimensionless;
    * ``sources`` - where each part of a URDF hand came from (the plan's ``hand.sources``).
    """

    def __init__(
        self,
        model: pin.Model,
        name: str,
        finger_names: Sequence[str],
        tip_frame_ids: Sequence[int],
        tip_radius: Sequence[float],
        torque_limits: Sequence[np.ndarray],
        joint_names: Sequence[Sequence[str]] | None = None,
        sources: Mapping[str, str] | None = None,
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.name = name
        self.sources: dict[str, str] = dict(sources or {})
        self.finger_names: tuple[str, ...] = tuple(finger_names)
        self.nq: int = int(model.nq)
        if model.nq != model.nv:
            raise DexError(f"hand '{name}': only revolute one-axis joints are supported")
        self.tip_frame_ids: tuple[int, ...] = tuple(int(f) for f in tip_frame_ids)
        self.tip_radius = np.asarray(tip_radius, dtype=float)
        fno = len(self.finger_names)
        if len(self.tip_frame_ids) != fno or self.tip_radius.shape != (fno,):
            raise DexError(f"hand '{name}': one fingertip frame and radius per finger needed")
        if np.any(self.tip_radius <= 0.0):
            raise DexError(f"hand '{name}': fingertip radii must be positive")

        self.tip_joint_ids: tuple[int, ...] = tuple(
            int(model.frames[f].parentJoint) for f in self.tip_frame_ids
        )
        self.tip_placements = np.stack([model.frames[f].placement.homogeneous for f in self.tip_frame_ids])
        chains = [_chain(model, f) for f in self.tip_frame_ids]
        for i, chain in enumerate(chains):
            if not chain:
                raise DexError(f"hand '{name}': finger '{self.finger_names[i]}' has no joints")
        used: dict[int, str] = {}
        for i, chain in enumerate(chains):
            for j in chain:
                if j in used:
                    raise DexError(
                        f"hand '{name}': fingers '{used[j]}' and '{self.finger_names[i]}' share "
                        f"joint '{model.names[j]}'; fingers must be separate branches from C_h"
                    )
                used[j] = self.finger_names[i]
        self.joint_ids: tuple[tuple[int, ...], ...] = tuple(tuple(c) for c in chains)
        slices: list[slice] = []
        for i, chain in enumerate(chains):
            idx = [int(model.idx_qs[j]) for j in chain]
            if any(int(model.nqs[j]) != 1 for j in chain):
                raise DexError(
                    f"hand '{name}': finger '{self.finger_names[i]}' has a joint that is not a "
                    "bounded revolute joint (continuous and multi-axis joints are not supported)"
                )
            if idx != list(range(idx[0], idx[0] + len(idx))):
                raise DexError(
                    f"hand '{name}': finger '{self.finger_names[i]}' joints are not contiguous in q"
                )
            slices.append(slice(idx[0], idx[0] + len(idx)))
        self.joint_slices: tuple[slice, ...] = tuple(slices)
        self.jno: tuple[int, ...] = tuple(len(c) for c in chains)
        self.joint_names: tuple[tuple[str, ...], ...] = (
            tuple(tuple(str(model.names[j]) for j in c) for c in chains)
            if joint_names is None
            else tuple(tuple(str(n) for n in names) for names in joint_names)
        )
        if tuple(len(n) for n in self.joint_names) != tuple(len(c) for c in chains):
            raise DexError(f"hand '{name}': one joint name per joint needed")
        lo = np.asarray(model.lowerPositionLimit, dtype=float)
        hi = np.asarray(model.upperPositionLimit, dtype=float)
        self.limits: tuple[np.ndarray, ...] = tuple(
            np.column_stack([lo[s], hi[s]]) for s in self.joint_slices
        )
        self.torque_limits: tuple[np.ndarray, ...] = tuple(
            np.asarray(t, dtype=float).reshape(n, 2) for t, n in zip(torque_limits, self.jno, strict=True)
        )
        for i, lim in enumerate(self.limits):
            if not np.all(np.isfinite(lim)) or np.any(lim[:, 0] >= lim[:, 1]):
                raise DexError(
                    f"hand '{name}': finger '{self.finger_names[i]}' needs finite joint limits lo < hi"
                )
        self.lower = lo.copy()
        self.upper = hi.copy()
        # Characteristic length per finger: distance sum along the chain plus the tip radius.
        reach = []
        for i, chain in enumerate(chains):
            length = sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in chain[1:])
            length += float(np.linalg.norm(self.tip_placements[i][:3, 3]))
            reach.append(length + float(self.tip_radius[i]))
        self.reach = np.asarray(reach)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_def(cls, hand: HandDef, base_dir: Path | None = None) -> HandModel:
        """Build the model of a compiled :class:`HandDef` (joint chains or a URDF file)."""
        if hand.urdf is not None:
            return cls._from_urdf(hand, base_dir)
        model = pin.Model()
        model.name = hand.name
        tip_ids: list[int] = []
        torque: list[np.ndarray] = []
        for finger in hand.fingers:
            if not finger.joints:
                raise DexError(f"hand '{hand.name}': finger '{finger.name}' has no joints")
            parent = 0
            placement = _se3(finger.base)
            for joint in finger.joints:
                jp = placement * _se3(joint.origin)
                lo, hi = (float(v) for v in joint.limits)
                tlo, thi = (float(v) for v in joint.torque_limits)
                parent = model.addJoint(
                    parent,
                    _joint_model(joint),
                    jp,
                    f"{finger.name}_{joint.name}",
                    np.array([max(abs(tlo), abs(thi))]),
                    np.array([1e3]),
                    np.array([lo]),
                    np.array([hi]),
                )
                model.appendBodyToJoint(
                    parent, pin.Inertia(1e-3, np.zeros(3), 1e-7 * np.eye(3)), pin.SE3.Identity()
                )
                placement = pin.SE3.Identity()
            tip_ids.append(
                model.addFrame(
                    pin.Frame(f"{finger.name}_tip", parent, _se3(finger.tip_origin), pin.FrameType.OP_FRAME)
                )
            )
            torque.append(np.array([j.torque_limits for j in finger.joints], dtype=float))
        return cls(
            model,
            hand.name,
            [f.name for f in hand.fingers],
            tip_ids,
            [f.tip_radius for f in hand.fingers],
            torque,
            [[j.name for j in f.joints] for f in hand.fingers],
        )

    @classmethod
    def _from_urdf(cls, hand: HandDef, base_dir: Path | None) -> HandModel:
        assert hand.urdf is not None
        path = Path(hand.urdf)
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        if not path.is_file():
            raise DexError(f"hand '{hand.name}': URDF file '{path}' not found")
        if len(hand.urdf_tip_frames) != len(hand.fingers):
            raise DexError(f"hand '{hand.name}': name one fingertip frame per finger")
        model = pin.buildModelFromUrdf(str(path))
        _place_root(model, _se3(hand.urdf_root))
        tip_ids: list[int] = []
        for finger, frame in zip(hand.fingers, hand.urdf_tip_frames, strict=True):
            if not model.existFrame(frame, pin.FrameType.BODY):  # a link (a joint may share its name)
                names = sorted({f.name for f in model.frames if f.type == pin.FrameType.BODY})
                raise DexError(
                    f"hand '{hand.name}': finger '{finger.name}': no link '{frame}' in {path.name} "
                    f"(links: {', '.join(names)})"
                )
            link_id = int(model.getFrameId(frame, pin.FrameType.BODY))
            link = model.frames[link_id]
            tip = pin.Frame(
                f"{finger.name}_tip",
                link.parentJoint,
                link_id,
                link.placement * _se3(finger.tip_origin),
                pin.FrameType.OP_FRAME,
            )
            tip_ids.append(int(model.addFrame(tip)))
        chains = [_chain(model, fid) for fid in tip_ids]
        finger_joints = {str(model.names[j]) for chain in chains for j in chain}
        stray = sorted(set(hand.urdf_torque) - finger_joints)
        if stray:
            raise DexError(
                f"hand '{hand.name}': torque limits for '{stray[0]}', which is not a joint of any finger"
            )
        torque = [cls._urdf_torque(model, hand, chain) for chain in chains]
        return cls(
            model,
            hand.name,
            [f.name for f in hand.fingers],
            tip_ids,
            [f.tip_radius for f in hand.fingers],
            torque,
            sources=hand.sources,
        )

    @staticmethod
    def _urdf_torque(model: pin.Model, hand: HandDef, chain: list[int]) -> np.ndarray:
        """(jno, 2) torque limits of a URDF finger's ``chain``: ``[-effort, effort]`` from the
        URDF, or the program's ``urdf_torque``; ``model.effortLimit`` is kept in step."""
        effort = np.array(model.effortLimit, dtype=float)
        rows = []
        for j in chain:
            k = int(model.idx_vs[j])
            lo, hi = hand.urdf_torque.get(str(model.names[j]), (-effort[k], effort[k]))
            effort[k] = max(abs(lo), abs(hi))
            rows.append((float(lo), float(hi)))
        model.effortLimit = effort
        return np.array(rows, dtype=float).reshape(len(chain), 2)

    # ------------------------------------------------------------------ queries
    @property
    def fno(self) -> int:
        """Number of fingers (report: ``fno``)."""
        return len(self.finger_names)

    def finger_index(self, name: str) -> int:
        """Index of the finger called ``name``."""
        try:
            return self.finger_names.index(name)
        except ValueError:
            raise DexError(f"hand '{self.name}' has no finger '{name}'") from None

    def neutral(self) -> np.ndarray:
        """A default configuration: zero clipped into the joint limits."""
        return np.clip(np.zeros(self.nq), self.lower, self.upper)

    def fingertip_poses(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``h r_f,h`` (fno, 3) and ``A_f,h`` (fno, 3, 3) of every finger (report sec. 3.2)."""
        pin.forwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.tip_poses_from_data(range(self.fno))

    def tip_poses_from_data(self, fingers: Sequence[int] | range) -> tuple[np.ndarray, np.ndarray]:
        """``C_f`` positions (k, 3) and rotations (k, 3, 3) of ``fingers`` from ``self.data``
        (after a Pinocchio forward-kinematics pass on the configuration of interest)."""
        omi = self.data.oMi
        idx = list(fingers)
        rj = np.stack([omi[self.tip_joint_ids[i]].rotation for i in idx])
        pj = np.stack([omi[self.tip_joint_ids[i]].translation for i in idx])
        tp = self.tip_placements[idx]
        rot = rj @ tp[:, :3, :3]
        pos = pj + (rj @ tp[:, :3, 3:4])[..., 0]
        return pos, rot

    def fingertip_pose(self, q: np.ndarray, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) and rotation (3, 3) of ``C_f_i`` in ``C_h``."""
        pin.forwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        pos, rot = self.tip_poses_from_data([i])
        return pos[0], rot[0]

    def point_jacobian(self, q: np.ndarray, i: int, point_hand: np.ndarray) -> np.ndarray:
        """(6, jno_i) Jacobian of the finger-*i* body point now at ``point_hand`` (hand frame).

        Rows 0-2: linear velocity of that point, rows 3-5: angular velocity, both in ``C_h``
        (Pinocchio's ``LOCAL_WORLD_ALIGNED`` at that point): ``(v, w) = J theta_dot``.
        """
        pin.computeJointJacobians(self.model, self.data, np.asarray(q, dtype=float))
        return self.point_jacobians_from_data([i], np.asarray(point_hand, dtype=float)[None])[0]

    def point_jacobians(
        self, q: np.ndarray, fingers: Sequence[int], points_hand: np.ndarray
    ) -> list[np.ndarray]:
        """Point Jacobians (6, jno_i) for several fingers with one Pinocchio call."""
        pin.computeJointJacobians(self.model, self.data, np.asarray(q, dtype=float))
        return self.point_jacobians_from_data(fingers, np.asarray(points_hand, dtype=float))

    def point_jacobians_from_data(self, fingers: Sequence[int], points_hand: np.ndarray) -> list[np.ndarray]:
        """As :meth:`point_jacobians` after ``computeJointJacobians`` has run on ``self.data``.

        ``data.J`` is the spatial Jacobian in the universe frame (velocity of the body point at
        the origin of ``C_h``); the point ``p`` moves with ``v_p = v_0 + w x p``.
        """
        jw = np.asarray(self.data.J)
        out = []
        for k, i in enumerate(fingers):
            cols = jw[:, self.joint_slices[i]]
            lin = cols[:3] - np.cross(points_hand[k], cols[3:].T).T
            out.append(np.vstack([lin, cols[3:]]))
        return out

    def clip_to_limits(self, q: np.ndarray) -> np.ndarray:
        """``q`` clipped into the joint limits."""
        return np.clip(q, self.lower, self.upper)

"""The kinematic state of a grasp at one instant: integrated variables and derived contact data.

Integrated (report sec. 3.3): the joint angles ``theta`` (all fingers, ``q``), the fingertip
contact parameters ``eta_i`` and the object contact parameters ``xi_i``.  Derived every step:
contact points, normals, tip centres, the contact frames ``A_o_i,o`` / ``A_t_i,f`` (sec. 3.3),
the contact angle ``gamma_i`` and ``A_o,t`` (sec. 3.4), the gap, fingertip poses and the
contact-point Jacobians the force core needs (sec. 4.2: ``tau_i = J_i^T (f_i, m_i)``).

Per-contact arrays have one row per contact of the grasp, ordered like the hand's fingers
(``contact_fingers`` gives each row's finger index); everything is in the hand frame ``C_h``
and SI units unless the name says otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["KinematicState"]


@dataclass(eq=False, slots=True)
class KinematicState:
    """One instant of a rolling grasp (treat as immutable: the arrays are shared, not copied).

    * ``t`` s; ``q`` (nq,) rad; ``eta`` (n, 2) rad; ``xi`` (n, 2) in the object surface's units;
    * ``object_position`` (3,) ``h r_o,h``; ``object_rotation`` (3, 3) ``A_o,h``; ``twist`` (6,)
      object (v of its origin, w), hand frame;
    * ``contact_points`` (n, 3): the contact point on the object, ``h r_o_i,h``;
      ``tip_contact_points`` (n, 3): the tracked point on the fingertip, ``h r_t_i,h``;
    * ``normals`` (n, 3): the object's outward unit normal; ``tip_normals`` (n, 3): the
      fingertip's outward normal (antiparallel to ``normals`` in contact);
    * ``tip_centers`` (n, 3): fingertip hemisphere centres (origins of ``C_f``);
    * ``contact_points_object`` (n, 3): ``o r_o_i,o``, object frame; ``tip_points_finger``
      (n, 3): ``f r_t_i,f``, fingertip frame;
    * ``contact_rotations`` (n, 3, 3): ``A_o_i,o`` (columns x, y, z of ``C_o_i`` in ``C_o``,
      z the outward normal); ``tip_contact_rotations`` (n, 3, 3): ``A_t_i,f``;
    * ``gamma`` (n,) rad and ``A_ot`` (n, 3, 3): the contact angle and ``A_o,t`` (sec. 3.4);
    * ``gap`` (n,) m: signed normal distance of the fingertip sphere from the object surface
      at the contact, ``(tip_center - contact_point) . normal - r`` (positive = apart);
      ``mismatch`` (n,) m: distance between the two tracked contact points;
    * ``fingertip_positions`` (fno, 3), ``fingertip_rotations`` (fno, 3, 3): ``C_f`` of every
      finger of the hand;
    * ``jacobians``: per contact, the (6, jno) Jacobian of the fingertip body point at the
      contact (linear rows 0-2, angular rows 3-5, hand frame);
    * ``sigma_min`` (n,): the smallest singular value of each finger's dimensionless ``M'_i``.
    """

    t: float
    q: np.ndarray
    eta: np.ndarray
    xi: np.ndarray
    gamma: np.ndarray
    contact_fingers: tuple[int, ...]
    contact_finger_names: tuple[str, ...]
    joint_slices: tuple[slice, ...]
    object_position: np.ndarray
    object_rotation: np.ndarray
    twist: np.ndarray
    contact_points: np.ndarray
    tip_contact_points: np.ndarray
    normals: np.ndarray
    tip_normals: np.ndarray
    tip_centers: np.ndarray
    contact_points_object: np.ndarray
    tip_points_finger: np.ndarray
    contact_rotations: np.ndarray
    tip_contact_rotations: np.ndarray
    A_ot: np.ndarray
    gap: np.ndarray
    mismatch: np.ndarray
    fingertip_positions: np.ndarray
    fingertip_rotations: np.ndarray
    jacobians: tuple[np.ndarray, ...]
    sigma_min: np.ndarray
    cache: Any = field(default=None, repr=False, compare=False)

    @property
    def joints(self) -> list[np.ndarray]:
        """Joint angles per finger of the hand (rad)."""
        return [self.q[s] for s in self.joint_slices]

    @property
    def n_contacts(self) -> int:
        return int(self.eta.shape[0])

    def to_step_json(self, t_offset: float = 0.0) -> dict[str, Any]:
        """This state as one ``steps`` entry of the plan format ``dexlang.plan/1`` (SI, hand frame).

        ``t`` is ``self.t + t_offset`` (the plan counts time from its start, a path from its
        move's start).
        """
        return {
            "t": float(self.t + t_offset),
            "object_pose": {
                "position": self.object_position.tolist(),
                "rotation": self.object_rotation.tolist(),
            },
            "joints": [j.tolist() for j in self.joints],
            "fingertips": [
                {"position": p.tolist(), "rotation": r.tolist()}
                for p, r in zip(self.fingertip_positions, self.fingertip_rotations, strict=True)
            ],
            "contacts": [
                {
                    "finger": self.contact_finger_names[k],
                    "point": self.contact_points[k].tolist(),
                    "normal": self.normals[k].tolist(),
                    "tip_center": self.tip_centers[k].tolist(),
                    "eta": self.eta[k].tolist(),
                    "xi": self.xi[k].tolist(),
                    "gamma": float(self.gamma[k]),
                    "gap": float(self.gap[k]),
                }
                for k in range(self.n_contacts)
            ],
        }

"""The kinematic state of a grasp at one instant: integrated variables and derived contact data.

Integrated (report sec. 3.3): the joint angles ``theta`` (all fingers, ``q``), the fingertip
contact parameters ``eta_i`` and the object contact parameters ``xi_i``.  Derived at every
step: contact points, normals, tip centres, the contact frames ``A_o_i,o`` / ``A_t_i,f``
(sec. 3.3), the contact angle ``gamma_i`` and ``A_o,t`` (sec. 3.4), the gap, fingertip poses
and the contact-point Jacobians the force core needs (sec. 4.2: ``tau_i = J_i^T (f_i, m_i)``).

Points, normals and Jacobians are views of the evaluation the integrator made anyway; the
contact frames, angles and gaps are computed on first access, for a whole
:class:`~dexlang.kinematics.run.KinematicRun` at once (vectorised over steps and contacts), and
a state's derived data is its row of those arrays.  :class:`StateStack` gives consecutive
states as those arrays (views when they come from one derivation), for the force core and the
plan's recorder.

Per-contact arrays have one row per contact of the grasp, in the grasp's order
(``contact_fingers`` gives each row's finger index); everything is in the hand frame ``C_h``
and SI units unless the name says otherwise.  Treat states as immutable: arrays are shared.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from msgspec import Struct

if TYPE_CHECKING:
    from dexlang.kinematics.grasp_geometry import Evaluation, GraspGeometry

__all__ = ["KinematicState", "StateStack", "DERIVED_FIELDS"]

DERIVED_FIELDS = (
    "gamma",
    "A_ot",
    "contact_rotations",
    "tip_contact_rotations",
    "gap",
    "mismatch",
    "fingertip_positions",
    "fingertip_rotations",
    "jacobians",
)
"""The fields computed on first access by :meth:`GraspGeometry.derive`."""


class KinematicState:
    """One instant of a rolling grasp.

    * ``t`` s (the path's time); ``q`` (nq,) rad; ``eta`` (n, 2) rad; ``xi`` (n, 2) in the
      object surface's units;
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
    * ``sigma_min`` (n,): the smallest singular value of each finger's dimensionless ``M'_i``
      (computed on first access when the state was made without it: a run decides that no
      step is singular without the singular values themselves).
    """

    __slots__ = (
        "_derived",
        "_sigma_min",
        "cache",
        "eta",
        "geometry",
        "object_position",
        "object_rotation",
        "q",
        "t",
        "twist",
        "xi",
    )

    def __init__(
        self,
        t: float,
        twist: np.ndarray,
        sigma_min: np.ndarray | None,
        geometry: GraspGeometry,
        cache: Evaluation,
    ) -> None:
        self.t = float(t)
        self.q = cache.q
        self.eta = cache.eta
        self.xi = cache.xi
        self.object_position = cache.position
        self.object_rotation = cache.rotation
        self.twist = np.asarray(twist, dtype=float)
        self._sigma_min = sigma_min
        self.geometry = geometry
        self.cache = cache
        self._derived: tuple[dict[str, Any], int] | None = None  # (derivation's arrays, row)

    @property
    def sigma_min(self) -> np.ndarray:
        """(n,) the smallest singular value of each finger's dimensionless ``M'_i``."""
        if self._sigma_min is None:
            self._sigma_min = self.geometry.sigma_min(self.cache)
        return self._sigma_min

    # ------------------------------------------------------------------ bookkeeping
    @property
    def contact_fingers(self) -> tuple[int, ...]:
        return self.geometry.contact_fingers

    @property
    def contact_finger_names(self) -> tuple[str, ...]:
        return self.geometry.contact_finger_names

    @property
    def joint_slices(self) -> tuple[slice, ...]:
        return self.geometry.hand.joint_slices

    @property
    def joints(self) -> list[np.ndarray]:
        """Joint angles per finger of the hand (rad)."""
        return [self.q[s] for s in self.joint_slices]

    @property
    def n_contacts(self) -> int:
        return int(self.eta.shape[0])

    # ------------------------------------------------------------------ views of the evaluation
    @property
    def contact_points(self) -> np.ndarray:
        return self.cache.obj_point

    @property
    def tip_contact_points(self) -> np.ndarray:
        return self.cache.tip_point

    @property
    def normals(self) -> np.ndarray:
        return self.cache.obj_normal

    @property
    def tip_normals(self) -> np.ndarray:
        return self.cache.tip_normal

    @property
    def tip_centers(self) -> np.ndarray:
        return self.cache.tip_pos

    @property
    def contact_points_object(self) -> np.ndarray:
        return self.cache.obj_pack[:, :, 0]

    @property
    def tip_points_finger(self) -> np.ndarray:
        return self.geometry.radius[:, None] * self.cache.tip_pack[:, :, 0]

    # ------------------------------------------------------------------ derived on first access
    def _get(self, name: str) -> Any:
        if self._derived is None:
            self._derived = (self.geometry.derive([self]), 0)
        arrays, k = self._derived
        if name == "jacobians":
            return tuple(j[k] for j in arrays[name])
        return arrays[name][k]

    @property
    def derived_ready(self) -> bool:
        """Whether the derived contact data has been computed."""
        return self._derived is not None

    def set_derived(self, arrays: dict[str, Any], row: int) -> None:
        """This state is row ``row`` of a batched derivation (:meth:`GraspGeometry.derive`)."""
        self._derived = (arrays, row)

    @property
    def gamma(self) -> np.ndarray:
        return self._get("gamma")

    @property
    def A_ot(self) -> np.ndarray:  # noqa: N802 - the report's name
        return self._get("A_ot")

    @property
    def contact_rotations(self) -> np.ndarray:
        return self._get("contact_rotations")

    @property
    def tip_contact_rotations(self) -> np.ndarray:
        return self._get("tip_contact_rotations")

    @property
    def gap(self) -> np.ndarray:
        return self._get("gap")

    @property
    def mismatch(self) -> np.ndarray:
        return self._get("mismatch")

    @property
    def fingertip_positions(self) -> np.ndarray:
        return self._get("fingertip_positions")

    @property
    def fingertip_rotations(self) -> np.ndarray:
        return self._get("fingertip_rotations")

    @property
    def jacobians(self) -> tuple[np.ndarray, ...]:
        return self._get("jacobians")

    # ------------------------------------------------------------------ plan format
    def to_step_json(self, t_offset: float = 0.0) -> dict[str, Any]:
        """This state as one ``steps`` entry of the plan format ``dexlang.plan/1`` (SI, hand frame).

        ``t`` is ``self.t + t_offset`` (the plan counts time from its start, a path from its
        move's start).
        """
        names = self.contact_finger_names
        points, normals, centers = self.contact_points, self.normals, self.tip_centers
        gamma, gap = self.gamma, self.gap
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
                    "finger": names[k],
                    "point": points[k].tolist(),
                    "normal": normals[k].tolist(),
                    "tip_center": centers[k].tolist(),
                    "eta": self.eta[k].tolist(),
                    "xi": self.xi[k].tolist(),
                    "gamma": float(gamma[k]),
                    "gap": float(gap[k]),
                }
                for k in range(self.n_contacts)
            ],
        }


class StateStack(Struct, frozen=True):
    """Consecutive :class:`KinematicState` s as arrays, one row per state (``S`` rows, the
    states' fields of the same names): ``t`` (S,), ``q`` (S, nq), ``eta``, ``xi`` (S, n, 2),
    ``object_position`` (S, 3), ``object_rotation`` (S, 3, 3), ``contact_points``, ``normals``,
    ``tip_centers``, ``contact_points_object`` (S, n, 3), ``contact_rotations`` (S, n, 3, 3),
    ``gamma``, ``gap`` (S, n), ``fingertip_positions`` (S, F, 3), ``fingertip_rotations``
    (S, F, 3, 3) and ``jacobians``, per contact (S, 6, jno_i)."""

    t: np.ndarray
    q: np.ndarray
    eta: np.ndarray
    xi: np.ndarray
    object_position: np.ndarray
    object_rotation: np.ndarray
    contact_points: np.ndarray
    normals: np.ndarray
    tip_centers: np.ndarray
    contact_points_object: np.ndarray
    contact_rotations: np.ndarray
    gamma: np.ndarray
    gap: np.ndarray
    fingertip_positions: np.ndarray
    fingertip_rotations: np.ndarray
    jacobians: tuple[np.ndarray, ...]

    @classmethod
    def of(cls, states: Sequence[KinematicState]) -> StateStack:
        """The states as arrays: slices of their derivation's arrays when they are its
        consecutive rows (a run's states), else derived and stacked anew."""
        first = states[0]._derived if states else None
        if first is not None and all(
            s._derived is not None and s._derived[0] is first[0] and s._derived[1] == first[1] + k
            for k, s in enumerate(states)
        ):
            arrays, rows = first[0], slice(first[1], first[1] + len(states))
        else:
            arrays, rows = states[0].geometry.derive(list(states)), slice(None)
        values = {name: arrays[name] for name in cls.__struct_fields__}
        values["jacobians"] = tuple(j[rows] for j in values["jacobians"])
        return cls(**{k: v if k == "jacobians" else v[rows] for k, v in values.items()})

    def __len__(self) -> int:
        return len(self.t)

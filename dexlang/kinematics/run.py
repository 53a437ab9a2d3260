"""The result of integrating one move: the kinematic states at every step (report sec. 3.3)."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from msgspec import Struct

from dexlang.kinematics.state import KinematicState

__all__ = ["KinematicRun", "JointLimitMargin"]


class JointLimitMargin(NamedTuple):
    """The joint that came closest to a limit: finger name, joint name and margin (rad, >= 0)."""

    finger: str
    joint: str
    margin: float


class KinematicRun(Struct, frozen=True, eq=False):
    """States of one move, ``states[k]`` at plan step ``first_step + k``.

    ``finger_names`` / ``joint_names`` / ``limits`` describe the hand (as in
    :class:`~dexlang.kinematics.hand_model.HandModel`); ``move`` is the move index, if given.
    """

    states: tuple[KinematicState, ...]
    first_step: int
    move: int | None
    finger_names: tuple[str, ...]
    joint_names: tuple[tuple[str, ...], ...]
    limits: tuple[np.ndarray, ...]

    def __post_init__(self) -> None:
        # Derived contact data (frames, gamma, A_o,t, gaps, Jacobians) for all steps at once.
        todo = [s for s in self.states if not s.derived_ready]
        if todo:
            arrays = todo[0].geometry.derive(todo)
            for k, s in enumerate(todo):
                s.set_derived(arrays, k)

    def __len__(self) -> int:
        return len(self.states)

    @property
    def last_step(self) -> int:
        return self.first_step + len(self.states) - 1

    @property
    def times(self) -> np.ndarray:
        """(N,) step times, s."""
        return np.array([s.t for s in self.states])

    @property
    def q(self) -> np.ndarray:
        """(N, nq) joint angles, rad."""
        return np.array([s.q for s in self.states])

    @property
    def eta(self) -> np.ndarray:
        """(N, n, 2) fingertip contact parameters."""
        return np.array([s.eta for s in self.states])

    @property
    def xi(self) -> np.ndarray:
        """(N, n, 2) object contact parameters."""
        return np.array([s.xi for s in self.states])

    @property
    def gaps(self) -> np.ndarray:
        """(N, n) signed normal gaps, m."""
        return np.array([s.gap for s in self.states])

    @property
    def max_gap(self) -> float:
        """The largest ``|gap|`` over all steps and contacts, m."""
        return float(np.max(np.abs(self.gaps))) if self.states else 0.0

    @property
    def max_mismatch(self) -> float:
        """The largest distance between the tracked fingertip and object contact points, m."""
        return float(max(np.max(s.mismatch) for s in self.states)) if self.states else 0.0

    @property
    def max_normal_error(self) -> float:
        """The largest ``|n_t + n_o|`` (antiparallel normals give 0)."""
        return float(max(np.max(np.linalg.norm(s.tip_normals + s.normals, axis=1)) for s in self.states))

    @property
    def min_sigma(self) -> float:
        """The smallest singularity measure ``sigma_min(M'_i)`` met over the move."""
        return float(min(np.min(s.sigma_min) for s in self.states))

    @property
    def closest_joint_limit(self) -> JointLimitMargin:
        """The joint of a contact finger that came closest to one of its limits over the move."""
        q = self.q
        contact = self.states[0].contact_fingers
        best = JointLimitMargin("", "", float("inf"))
        for i in contact:
            s = self.states[0].joint_slices[i]
            lim = self.limits[i]
            margin = np.minimum(q[:, s] - lim[:, 0], lim[:, 1] - q[:, s]).min(axis=0)
            j = int(np.argmin(margin))
            if margin[j] < best.margin:
                best = JointLimitMargin(self.finger_names[i], self.joint_names[i][j], float(margin[j]))
        return best

    def to_steps_json(self, t_offset: float = 0.0) -> list[dict[str, Any]]:
        """The ``steps`` entries of plan format ``dexlang.plan/1``: ``t`` (+ ``t_offset``, the
        move's start in plan time), ``move``, ``object_pose``, ``joints``, ``fingertips``,
        ``contacts`` with ``finger point normal tip_center eta xi gamma gap`` (SI, hand frame)."""
        out = []
        for s in self.states:
            d = s.to_step_json(t_offset)
            if self.move is not None:
                d["move"] = self.move
            out.append(d)
        return out

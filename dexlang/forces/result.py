"""The result of a force computation for one motion step."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["ForceResult"]


def _plain(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return _plain(v.tolist())
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if np.isfinite(f) else (None if np.isnan(f) else ("inf" if f > 0 else "-inf"))
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


@dataclass
class ForceResult:
    """Forces, torques and the quality of one step's grasp (SI units).

    ``lambda_`` (ndim,) internal forces in basis ``lambda_basis`` (see
    :mod:`dexlang.forces.internal_basis`); ``margin`` the optimum ``d(lambda)`` of sec. 6.3
    over the whole force area (row-normalised, N; negative when infeasible); ``binding`` the
    constraint that attains it: ``{"finger", "row", "row_name", "vertex"}`` (``row`` within
    the finger's block of ``H``); ``forces_hand`` (n, 3) force exerted BY each finger ON the
    object, hand frame, N; ``torque_normal`` (n,) SF torsional moment about the outward
    normal (0 for P, PF); ``joint_torques`` per finger ``tau_i = D_i f_i`` N m;
    ``external_wrench_hand`` (6,) the step's actual external wrench in hand-frame components,
    moment about the object origin; ``contact_forces`` per finger the contact-frame
    components ``f_i``; ``actual_margin`` the same distance measure for the actual wrench only;
    ``equilibrium_residual`` ``|G f + w_ext|`` scaled (0 when the wrench can be balanced);
    ``details`` method-specific numbers (iterations, stability interval, ...).

    ``margin`` always means the sec. 6.3 measure evaluated at the method's ``lambda``; for
    ``"planning"`` and ``"socp"``, which work with the true cones, ``feasible`` is the method's
    own verdict (every vertex strictly inside the true cones) and ``margin`` can then be
    slightly negative (the pyramid is inscribed in the cone); their own optimum is in
    ``details`` (``"stability"`` / ``"true_cone_margin"``).
    """

    method: str
    feasible: bool
    lambda_: np.ndarray
    lambda_basis: str
    margin: float
    binding: dict[str, Any]
    forces_hand: np.ndarray
    torque_normal: np.ndarray
    joint_torques: list[np.ndarray]
    external_wrench_hand: np.ndarray
    message: str
    contact_forces: list[np.ndarray] = field(default_factory=list)
    actual_margin: float = float("nan")
    equilibrium_residual: float = 0.0
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def ndim(self) -> int:
        return int(np.asarray(self.lambda_).size)

    def to_plan(self, contacts: Sequence[Any], finger_names: Sequence[str] | None = None) -> dict[str, Any]:
        """The step fields of ``dexlang.plan/1`` (issue 4) as plain JSON values.

        ``contacts`` are the step's :class:`~dexlang.forces.contact_models.ContactSpec` s;
        ``finger_names`` label contacts, joint torques and the binding finger (default ``"0"``,
        ``"1"``, ...)."""
        names = list(finger_names) if finger_names is not None else [str(i) for i in range(len(contacts))]
        per_contact = []
        for i, spec in enumerate(contacts):
            c = {
                "finger": names[i],
                "force": self.forces_hand[i],
                "model": spec.model,
                "mu": spec.mu,
                "mu_n": spec.mu_n,
                "fmax": spec.f_max,
            }
            if spec.model == "SF":
                c["torque_normal"] = self.torque_normal[i]
            per_contact.append(c)
        binding = dict(self.binding)
        binding["finger"] = names[binding["finger"]] if 0 <= binding.get("finger", -1) < len(names) else None
        return _plain(
            {
                "method": self.method,
                "feasible": bool(self.feasible),
                "external_wrench": self.external_wrench_hand,
                "contacts": per_contact,
                "lambda": self.lambda_,
                "lambda_basis": self.lambda_basis,
                "margin": self.margin,
                "binding": binding,
                "joint_torques": {names[i]: t for i, t in enumerate(self.joint_torques)},
                "message": self.message,
            }
        )

    def to_json(self) -> dict[str, Any]:
        """Plain lists, floats, ints, strings (SI units); infinities as ``"inf"``/``"-inf"``."""
        return _plain(
            {
                "method": self.method,
                "feasible": bool(self.feasible),
                "lambda": self.lambda_,
                "lambda_basis": self.lambda_basis,
                "margin": self.margin,
                "binding": self.binding,
                "forces_hand": self.forces_hand,
                "torque_normal": self.torque_normal,
                "joint_torques": self.joint_torques,
                "external_wrench": self.external_wrench_hand,
                "contact_forces": self.contact_forces,
                "actual_margin": self.actual_margin,
                "equilibrium_residual": self.equilibrium_residual,
                "message": self.message,
                "details": self.details,
            }
        )

"""The one writer of ``dexlang.plan/1``: a :class:`~dexlang.plan.records.Plan` as JSON.

:func:`plan_to_json` gives the whole plan as plain JSON data; :func:`write_plan` streams it to a
file step by step (a 100,000-step plan is never one list of dicts in memory).  Both refuse to
write a NaN or an infinity: every number of a plan must be finite (a move without steps has a
``least_margin`` of ``null``).  The format is documented in ``docs/plan-format.md``.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import asdict
from typing import IO, Any

import numpy as np

from dexlang.plan.records import PLAN_FORMAT, Event, MoveRecord, Plan, StepBlock

__all__ = ["plan_to_json", "write_plan", "step_dicts", "move_json", "NonFiniteError"]


class NonFiniteError(RuntimeError):
    """A NaN or an infinity was about to be written into a plan: a bug in dexlang."""


def _finite(value: Any) -> Any:
    """Move aggregates: an infinite ``least_margin`` (no steps) is ``null``; NaN never passes."""
    if isinstance(value, float) and not np.isfinite(value):
        if np.isnan(value):
            raise NonFiniteError("NaN in a plan's move record")
        return None
    return value


def _check_block(block: StepBlock, first: int) -> None:
    for name in (
        "t", "object_position", "object_rotation", "joints", "fingertip_position", "fingertip_rotation",
        "point", "normal", "tip_center", "eta", "xi", "gamma", "gap", "frame", "force",
        "force_manipulation", "torque_normal", "external_wrench", "margin", "joint_torques", "insertion",
    ):  # fmt: skip
        array = getattr(block, name)
        if array.size and not np.isfinite(array).all():
            bad = np.argwhere(~np.isfinite(array))[0]
            raise NonFiniteError(f"non-finite {name} at plan step {first + int(bad[0])}")
    lam = block.lam
    if lam.size:
        mask = np.arange(lam.shape[1])[None, :] < block.lam_size[:, None]
        if not np.isfinite(np.where(mask, lam, 0.0)).all():
            raise NonFiniteError(f"non-finite lambda in the steps from {first}")


def event_json(event: Event) -> dict[str, Any]:
    return {
        "kind": event.kind,
        "t": event.t,
        "step": event.step,
        "message": event.message,
        **_plain(event.data),
    }


def move_json(move: MoveRecord) -> dict[str, Any]:
    """A move's record as plan JSON."""
    return {
        "index": move.index,
        "kind": move.kind,
        "grasp": move.grasp,
        "line": move.line,
        "t_start": move.t_start,
        "t_end": move.t_end,
        "first_step": move.first_step,
        "last_step": move.last_step,
        "events": [event_json(e) for e in move.events],
        "least_margin": _finite(move.least_margin),
        "max_abs_torque": move.max_abs_torque,
        "max_gap": move.max_gap,
        "lambda_basis": move.lambda_basis,
        "closest_joint_limit": None
        if move.closest_joint_limit is None
        else dict(zip(("finger", "joint", "margin"), move.closest_joint_limit, strict=True)),
        "infeasible_steps": move.infeasible_steps,
        "worst_step": move.worst_step,
        "advice": list(move.advice),
        "sensor": _plain(move.sensor),
        "force_area": _plain(move.force_area),
    }


def _plain(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return _plain(value.item())
    if isinstance(value, float):
        return _finite(value)
    return value


def step_dicts(plan: Plan, block: StepBlock, first: int) -> Iterator[dict[str, Any]]:
    """The steps of ``block`` (plan steps ``first``...) as plan JSON, one dict each."""
    _check_block(block, first)
    slices = plan.hand.joint_slices
    has = block.has_contact(len(slices)).tolist()
    t, move = block.t.tolist(), block.move.tolist()
    position, rotation = block.object_position.tolist(), block.object_rotation.tolist()
    joints = [block.joints[:, s].tolist() for s in slices]
    tips_p, tips_r = block.fingertip_position.tolist(), block.fingertip_rotation.tolist()
    point, normal, center = block.point.tolist(), block.normal.tolist(), block.tip_center.tolist()
    eta, xi, gamma, gap = block.eta.tolist(), block.xi.tolist(), block.gamma.tolist(), block.gap.tolist()
    frame, force, manip = block.frame.tolist(), block.force.tolist(), block.force_manipulation.tolist()
    grasp_force = (block.force - block.force_manipulation).tolist()
    torsion = block.torque_normal.tolist()
    wrench, lam, lam_size = block.external_wrench.tolist(), block.lam.tolist(), block.lam_size.tolist()
    margin, feasible = block.margin.tolist(), block.feasible.tolist()
    b_contact, b_row, b_vertex = (
        block.binding_contact.tolist(),
        block.binding_row.tolist(),
        block.binding_vertex.tolist(),
    )
    b_name = block.binding_name.tolist()
    torques = [block.joint_torques[:, s].tolist() for s in slices]
    phase, insertion, has_insertion = (
        block.phase.tolist(),
        block.insertion.tolist(),
        block.has_insertion.tolist(),
    )
    contacts = block.contacts
    for k in range(len(block)):
        yield {
            "t": t[k],
            "move": move[k],
            "object_pose": {"position": position[k], "rotation": rotation[k]},
            "joints": [j[k] for j in joints],
            "fingertips": [{"position": p, "rotation": r} for p, r in zip(tips_p[k], tips_r[k], strict=True)],
            "contacts": [
                {
                    "finger": c.finger,
                    "point": point[k][i],
                    "normal": normal[k][i],
                    "tip_center": center[k][i],
                    "eta": eta[k][i],
                    "xi": xi[k][i],
                    "gamma": gamma[k][i],
                    "gap": gap[k][i],
                    "frame": frame[k][i],
                    "force": force[k][i],
                    "force_manipulation": manip[k][i],
                    "force_grasp": grasp_force[k][i],
                    "model": c.model,
                    "mu": c.mu,
                    "mu_n": c.mu_n,
                    "fmax": c.fmax,
                    "torque_normal": torsion[k][i],
                }
                for i, c in enumerate(contacts)
            ],
            "external_wrench": wrench[k],
            "lambda": lam[k][: lam_size[k]],
            "margin": margin[k],
            "feasible": feasible[k],
            "binding": {
                "finger": contacts[b_contact[k]].finger if contacts else None,
                "row": b_row[k],
                "row_name": b_name[k],
                "vertex": b_vertex[k],
            },
            "violations": [asdict(v) for v in block.violations.get(k, ())],
            "joint_torques": [tq[k] if h else None for tq, h in zip(torques, has, strict=True)],
            "phase": phase[k],
            "insertion": dict(zip(("depth", "fx", "fz", "my", "tilt", "lateral"), insertion[k], strict=True))
            if has_insertion[k]
            else None,
        }


def _head(plan: Plan) -> dict[str, Any]:
    error = plan.error
    if error is not None and not isinstance(error, dict):
        error = {"message": error.message, **_plain(error.data)}
    verdict = None if plan.verdict is None else asdict(plan.verdict)
    return {
        "format": PLAN_FORMAT,
        "program": plan.program,
        "units": "SI",
        "frame": "hand",
        "method": plan.method,
        "manipulation_inverse": plan.manipulation_inverse,
        "lambda_basis": plan.lambda_basis,
        "hand": {
            "name": plan.hand.name,
            "fingers": [
                {"name": f.name, "joints": list(f.joints), "tip_radius": f.tip_radius}
                for f in plan.hand.fingers
            ],
            "torque_limits": [f.torque_limits.tolist() for f in plan.hand.fingers],
            "joint_limits": [f.joint_limits.tolist() for f in plan.hand.fingers],
            "sources": dict(plan.hand.sources),
        },
        "object": _plain(plan.object),
        "environment": _plain(plan.environment),
        "moves": [move_json(m) for m in plan.moves],
        "status": plan.status,
        "complete": plan.complete,
        "verdict": _plain(verdict),
        "error": _plain(error),
        "grasp_choice": _plain(plan.grasp_choice),
    }


def _all_steps(plan: Plan) -> Iterator[dict[str, Any]]:
    first = 0
    for block in plan.blocks:
        yield from step_dicts(plan, block, first)
        first += len(block)


def plan_to_json(plan: Plan) -> dict[str, Any]:
    """The whole plan as plain JSON data."""
    data = _head(plan)
    data["steps"] = list(_all_steps(plan))
    return data


def write_plan(plan: Plan, out: IO[str], *, indent: int | None = None) -> None:
    """Write the plan as JSON to ``out``, streaming the steps (compact unless ``indent``)."""
    head = _head(plan)
    separators = (",", ":") if indent is None else (",", ": ")
    text = json.dumps(head, indent=indent, separators=separators, allow_nan=False)
    out.write(text[:-1] + (',"steps":[' if indent is None else ',\n "steps": ['))
    for k, step in enumerate(_all_steps(plan)):
        out.write(("," if k else "") + json.dumps(step, separators=separators, allow_nan=False))
    out.write("]}\n")

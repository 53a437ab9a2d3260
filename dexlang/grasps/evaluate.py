"""One candidate's full plan, reduced to what the ranking needs: its task margin and where it binds.

:func:`evaluate` is a function of the job and one candidate (:func:`plan_json` of a list of them
is what a worker of a cluster runs, :mod:`dexlang.grasps.distribute`): it
resolves the candidate into an ordinary program, plans the whole task with
:func:`dexlang.runtime.plan_program` (the same planner ``dex run`` uses: rolling at every step,
the force core at every step and force-area vertex, every limit), and reads the plan:

* ``margin`` (N): the **task margin**, the least step margin over every move, step and
  force-area vertex (report sec. 6.3, rows normalised) - negative for an infeasible plan, None
  for a plan a physics error stopped;
* ``binding``: where it binds: ``{move, step, t, finger, constraint, vertex}`` (plan step);
* ``joint_limit``: the joint that comes closest to a limit over the task ``{finger, joint,
  margin (rad), move}``; ``torque_limit``: the joint torque closest to its limit ``{finger,
  joint, margin (N·m), step}``;
* ``rejected``: why the candidate cannot carry the task - the physics error that stopped its
  plan (unreachable, a joint limit at step k, a loss of reach ...) with its move and step; for
  a plan with a step whose wrench the contacts cannot balance at all (no margin means anything
  there), that step, and the task margin is None; for another infeasible plan, ``infeasible at
  move m`` with its first infeasible step.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from msgspec import Struct

from dexlang.grasps.job import GraspJob
from dexlang.grasps.screen import UNBALANCED
from dexlang.grasps.space import Candidate
from dexlang.plan import Plan
from dexlang.runtime import plan_program

__all__ = ["Planned", "evaluate", "plan_json", "planned_result"]


class Planned(Struct):
    """A candidate's full plan read: see the module's doc (``status`` the plan's ``ok``,
    ``infeasible`` or ``failed``; ``plan`` the plan itself, for figures and the preview)."""

    status: str
    margin: float | None
    binding: dict[str, Any] | None
    joint_limit: dict[str, Any] | None
    torque_limit: dict[str, Any] | None
    rejected: str | None
    move: int | None
    step: int | None
    plan: Plan


def evaluate(job: GraspJob, candidate: Candidate) -> Planned:
    """Plan the whole task with ``candidate`` and read the plan (see the module's doc)."""
    program = job.space.resolve(candidate)
    plan = plan_program(program, job.method, hand_model=job.hand, **job.options)
    return planned_result(plan)


def plan_json(job: GraspJob, candidates: list[Candidate]) -> list[dict[str, Any]]:
    """Each candidate's full plan as ``dexlang.plan/1`` JSON data (what a worker sends back;
    :func:`planned_result` of :func:`dexlang.plan.read_plan` of it is :func:`evaluate`'s)."""
    import json

    from dexlang.plan import plan_to_json

    out = []
    for candidate in candidates:
        plan = plan_program(job.space.resolve(candidate), job.method, hand_model=job.hand, **job.options)
        # plain JSON data: the plan's file names are the worker's source names, which do not travel
        out.append(json.loads(json.dumps(plan_to_json(plan), allow_nan=False)))
    return out


def _binding(plan: Plan) -> tuple[float | None, dict[str, Any] | None]:
    margins = plan.margins()
    if not margins.size:
        return None, None
    k = int(np.argmin(margins))
    step = plan.step(k)
    return float(margins[k]), {
        "move": step.move,
        "step": k,
        "t": step.t,
        "finger": step.binding["finger"],
        "constraint": step.binding["row_name"],
        "vertex": step.binding["vertex"],
    }


def _joint_limit(plan: Plan) -> dict[str, Any] | None:
    closest = [(m.closest_joint_limit, m.index) for m in plan.moves if m.closest_joint_limit is not None]
    if not closest:
        return None
    (finger, joint, margin), move = min(closest, key=lambda c: c[0][2])
    info = next(f for f in plan.hand.fingers if f.name == finger)
    return {"finger": finger, "joint": info.joints[joint], "margin": margin, "move": move}


def _torque_limit(plan: Plan) -> dict[str, Any] | None:
    best: dict[str, Any] | None = None
    start = 0
    slices = plan.hand.joint_slices
    for block in plan.blocks:
        for i in block.contact_fingers:
            finger = plan.hand.fingers[i]
            tau = block.joint_torques[:, slices[i]]
            margin = np.minimum(tau - finger.torque_limits[:, 0], finger.torque_limits[:, 1] - tau)
            k, j = np.unravel_index(int(np.argmin(margin)), margin.shape)
            if best is None or margin[k, j] < best["margin"]:
                best = {
                    "finger": finger.name,
                    "joint": finger.joints[j],
                    "margin": float(margin[k, j]),
                    "step": start + int(k),
                }
        start += len(block)
    return best


def _unbalanced(plan: Plan) -> int | None:
    """The first step whose wrench the grip cannot balance at all (infeasible, yet no constraint
    broken: the force core's equilibrium residual), if any."""
    start = 0
    for block in plan.blocks:
        bad = [k for k in np.nonzero(~block.feasible)[0] if not block.violations.get(int(k))]
        if bad:
            return start + int(bad[0])
        start += len(block)
    return None


def planned_result(plan: Plan) -> Planned:
    """A plan read into a :class:`Planned` (see the module's doc)."""
    margin, binding = _binding(plan)
    rejected = move = step = None
    unbalanced = _unbalanced(plan) if plan.error is None and plan.verdict is not None else None
    if unbalanced is not None:
        step, move = unbalanced, plan.step(unbalanced).move
        rejected, margin = f"{UNBALANCED} at step {step}", None
    elif plan.error is not None:
        data = plan.error_info() or {}
        message = str(data.get("message", ""))
        move, step, finger = data.get("move"), data.get("step"), data.get("finger")
        where = f" at step {step}" if step is not None else ""
        rejected = f"{finger}: {message}{where}" if finger else f"{message}{where}"
        margin = None
    elif plan.verdict is not None:
        v = plan.verdict
        move, step = v.first_move, v.first_step
        rejected = (
            f"infeasible at move {v.first_move} from step {v.first_step} "
            f"({v.infeasible_steps} of {v.total_steps} steps)"
        )
    return Planned(
        plan.status, margin, binding, _joint_limit(plan), _torque_limit(plan), rejected, move, step, plan
    )

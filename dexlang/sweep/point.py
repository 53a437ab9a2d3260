"""One point of a sweep: set its values, plan the program, and reduce the plan to a row.

:func:`evaluate_chunk` is what a Dask worker runs: a :class:`SweepJob` (the program bundle,
the method, the swept names and the fixed overrides) and a chunk of points; it returns one
:class:`PointResult` per point.  A row (:data:`RESULT_COLUMNS`) is read from the plan's JSON
form ``dexlang.plan/1`` (docs/plan-format.md), never re-derived from the planner:

* ``status``: the plan's ``status`` (``ok``, ``failed``, ``infeasible``); ``failed`` too for a
  point whose program does not check with its values (a :class:`~dexlang.errors.DexError`),
  and ``error`` for any other exception -- a bug in dexlang, reported with its text while the
  sweep goes on;
* ``least_margin`` (N): the least step ``margin`` (report sec. 6.3, rows normalised), with
  the step's move (``binding_move``, the program's move index), its index among the plan's
  steps (``binding_step``) and its ``binding`` finger and constraint (``row_name``);
* the insertion outcome: the first ``jam`` or ``wedge`` event, else the last ``inserted``
  one (``insertion``), with its contact ``phase`` and ``depth`` (m below the bore's mouth);
* ``torque_ratio``: max over steps, fingers and joints of ``|tau_j| / |limit_j|``, against
  the limit on the side of the torque's sign (``hand.torque_limits``): 1 = at the limit;
* ``wall_time`` (s): checking, compiling and planning the point on its worker;
* ``error``: the message of a plan stopped by an error, or of a point that failed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

from dexlang.dimensions import Dim
from dexlang.errors import DexError
from dexlang.semantics.units import Quantity
from dexlang.sweep.bundle import Bundle, Prepared, prepared

__all__ = [
    "RESULT_COLUMNS",
    "OUTCOMES",
    "outcome",
    "SweepJob",
    "PointResult",
    "evaluate_chunk",
    "evaluate_point",
    "row_from_plan",
    "torque_ratio",
]

#: The columns of a row after the point's index and its parameter values.
RESULT_COLUMNS = (
    "status",
    "least_margin",
    "binding_move",
    "binding_step",
    "binding_finger",
    "binding_constraint",
    "insertion",
    "insertion_phase",
    "insertion_depth",
    "torque_ratio",
    "wall_time",
    "error",
)

_INSERTION_EVENTS = ("jam", "wedge", "inserted")

#: A point's outcome, as the summary counts it and the plots colour it.
OUTCOMES = ("ok", "jam", "infeasible", "failed")


def outcome(status: str | None, insertion: str | None) -> str:
    """``failed`` (the plan stopped, the point did not check, or an error), ``infeasible``
    (the plan's verdict: it breaks a limit), ``jam`` (the peg jammed or wedged), else ``ok``."""
    if status not in ("ok", "infeasible"):
        return "failed"
    if status == "infeasible":
        return "infeasible"
    return "jam" if insertion in ("jam", "wedge") else "ok"


@dataclass(frozen=True)
class SweepJob:
    """What every point of a sweep shares: the program, the internal-force method, the
    swept names (in column order) with their dimensions, and the fixed overrides."""

    bundle: Bundle
    method: str
    names: tuple[str, ...]
    dims: tuple[Dim, ...]
    fixed: tuple[tuple[str, Quantity], ...] = ()
    keep_plans: bool = False

    def values(self, point: tuple[float, ...]) -> dict[str, Quantity]:
        """The overrides of one point: its swept values and the fixed ones."""
        out = {
            name: Quantity(float(v), dim) for name, dim, v in zip(self.names, self.dims, point, strict=True)
        }
        out.update(self.fixed)
        return out

    def parameter_columns(self, point: tuple[float, ...]) -> dict[str, Any]:
        """The parameter values of a row (SI): the swept ones, then the fixed ones."""
        row: dict[str, Any] = dict(zip(self.names, (float(v) for v in point), strict=True))
        for name, q in self.fixed:
            row[name] = float(q.value) if q.kind == "scalar" else q.value.tolist()  # type: ignore[union-attr]
        return row


@dataclass(frozen=True)
class PointResult:
    """A finished point: its row, and its plan's JSON when the sweep keeps plans."""

    row: dict[str, Any]
    plan: dict[str, Any] | None = None


def _least_margin(plan: dict[str, Any]) -> dict[str, Any]:
    steps = plan["steps"]
    margins = [(s["margin"], k) for k, s in enumerate(steps) if s["margin"] is not None]
    if not margins:
        return dict.fromkeys(RESULT_COLUMNS[1:6])
    margin, k = min(margins)
    binding = steps[k]["binding"] or {}
    return {
        "least_margin": margin,
        "binding_move": plan["moves"][steps[k]["move"]]["index"],
        "binding_step": k,
        "binding_finger": binding.get("finger"),
        "binding_constraint": binding.get("row_name"),
    }


def _insertion(plan: dict[str, Any]) -> dict[str, Any]:
    events = [e for m in plan["moves"] for e in m["events"] if e["kind"] in _INSERTION_EVENTS]
    stuck = [e for e in events if e["kind"] != "inserted"]
    event = stuck[0] if stuck else (events[-1] if events else None)
    if event is None:
        return {"insertion": None, "insertion_phase": None, "insertion_depth": None}
    return {
        "insertion": event["kind"],
        "insertion_phase": event.get("phase"),
        "insertion_depth": event.get("depth"),
    }


def torque_ratio(plan: dict[str, Any]) -> float | None:
    """The largest ``|tau_j| / |limit_j|`` of the plan (None without steps); the limit is the
    joint's upper one for a positive torque, its lower one for a negative torque."""
    limits = plan["hand"]["torque_limits"]
    worst: float | None = None
    for step in plan["steps"]:
        for finger, taus in enumerate(step["joint_torques"]):
            if taus is None:  # a finger without contact
                continue
            for tau, (lo, hi) in zip(taus, limits[finger], strict=True):
                bound = abs(hi if tau >= 0 else lo)
                ratio = abs(tau) / bound if bound > 0 else (math.inf if tau else 0.0)
                worst = ratio if worst is None else max(worst, ratio)
    return worst


def row_from_plan(plan: dict[str, Any]) -> dict[str, Any]:
    """The result columns (all but ``wall_time``) of a plan in its JSON form."""
    error = plan.get("error")
    return {
        "status": plan["status"],
        **_least_margin(plan),
        **_insertion(plan),
        "torque_ratio": torque_ratio(plan),
        "error": error["message"] if error else None,
    }


def _failed(status: str, message: str) -> dict[str, Any]:
    row = dict.fromkeys(RESULT_COLUMNS)
    row.update(status=status, error=message)
    return row


def evaluate_point(program: Prepared, job: SweepJob, index: int, point: tuple[float, ...]) -> PointResult:
    """Plan one point; never raises (but for KeyboardInterrupt and the like)."""
    from dexlang.plan import plan_to_json
    from dexlang.runtime import plan_program

    start = time.perf_counter()
    plan = None
    try:
        compiled = program.compile(job.values(point))
        result = plan_program(compiled, job.method, hand_model=program.hand_model(compiled))
        plan = plan_to_json(result)
        plan["program"] = job.bundle.origin
        columns = row_from_plan(plan)
    except DexError as exc:
        columns = _failed("failed", program.tidy(exc.render()))
    except Exception as exc:  # a bug in dexlang: a row that says so, and the sweep goes on
        columns = _failed("error", f"{type(exc).__name__}: {program.tidy(str(exc))}")
    columns["wall_time"] = time.perf_counter() - start
    row = {"point": index, **job.parameter_columns(point), **{c: columns[c] for c in RESULT_COLUMNS}}
    return PointResult(row, plan if job.keep_plans else None)


def evaluate_chunk(job: SweepJob, chunk: list[tuple[int, tuple[float, ...]]]) -> list[PointResult]:
    """Plan a chunk of ``(index, values)`` points on this worker (the Dask task of a sweep).

    A bundle that cannot be prepared here (the driver checked it, so only a worker with a
    different dexlang or file system trouble) makes every point of the chunk a row with the
    reason."""
    try:
        program = prepared(job.bundle)
    except DexError as exc:
        return [_unprepared(job, index, point, "failed", exc.render()) for index, point in chunk]
    except Exception as exc:  # a bug, or a worker that cannot write its temporary folder
        text = f"{type(exc).__name__}: {exc}"
        return [_unprepared(job, index, point, "error", text) for index, point in chunk]
    return [evaluate_point(program, job, index, point) for index, point in chunk]


def _unprepared(job: SweepJob, index: int, point: tuple[float, ...], status: str, text: str) -> PointResult:
    columns = _failed(status, f"this worker could not prepare the program: {text}")
    columns["wall_time"] = 0.0
    return PointResult({"point": index, **job.parameter_columns(point), **columns})

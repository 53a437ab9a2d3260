"""One point of a sweep: set its values, plan the program, and reduce the plan to a row.

:func:`evaluate_chunk` is what a Dask worker runs: a :class:`SweepJob` (the program bundle,
the method, the swept names and the fixed overrides) and a chunk of points; it returns one
:class:`PointResult` per point.  A row (:data:`RESULT_COLUMNS`) is read from the plan's records
(:class:`dexlang.plan.Plan`, the plan ``dexlang.plan/1`` holds: docs/plan-format.md), never
re-derived from the planner; the plan's JSON is made only for a sweep that keeps plans:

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
from typing import TYPE_CHECKING, Any

import numpy as np
from msgspec import Struct

from dexlang.dimensions import Dim
from dexlang.errors import DexError
from dexlang.semantics.units import Quantity
from dexlang.sweep.bundle import Bundle, Prepared, prepared

if TYPE_CHECKING:
    from dexlang.plan import Plan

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


class SweepJob(Struct, frozen=True):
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


class PointResult(Struct, frozen=True):
    """A finished point: its row, and its plan's JSON when the sweep keeps plans."""

    row: dict[str, Any]
    plan: dict[str, Any] | None = None


def _least_margin(plan: Plan) -> dict[str, Any]:
    margins = plan.margins()
    if not np.isfinite(margins).any():
        return dict.fromkeys(RESULT_COLUMNS[1:6])
    k = int(np.nanargmin(np.where(np.isfinite(margins), margins, np.nan)))
    step = plan.step(k)
    return {
        "least_margin": step.margin,
        "binding_move": plan.moves[step.move].index,
        "binding_step": k,
        "binding_finger": step.binding["finger"],
        "binding_constraint": step.binding["row_name"],
    }


def _insertion(plan: Plan) -> dict[str, Any]:
    events = [e for m in plan.moves for e in m.events if e.kind in _INSERTION_EVENTS]
    stuck = [e for e in events if e.kind != "inserted"]
    event = stuck[0] if stuck else (events[-1] if events else None)
    if event is None:
        return {"insertion": None, "insertion_phase": None, "insertion_depth": None}
    return {
        "insertion": event.kind,
        "insertion_phase": event.data.get("phase"),
        "insertion_depth": event.data.get("depth"),
    }


def torque_ratio(torques: np.ndarray, limits: np.ndarray) -> float | None:
    """The largest ``|tau_j| / |limit_j|`` of ``torques`` (steps, nq) N·m, NaN for joints of
    fingers without contact, against ``limits`` (nq, 2): the joint's upper limit for a positive
    torque, its lower one for a negative torque (a torque against a zero limit: infinity).
    None when no joint carries a torque (no steps, no contacts)."""
    tau = np.asarray(torques, dtype=float)
    bound = np.abs(np.where(tau >= 0, limits[:, 1], limits[:, 0]))
    carried = ~np.isnan(tau)
    if not carried.any():
        return None
    magnitude = np.abs(tau[carried])
    bound = bound[carried]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(bound > 0, magnitude / bound, np.where(magnitude > 0, math.inf, 0.0))
    return float(ratio.max())


def row_from_plan(plan: Plan) -> dict[str, Any]:
    """The result columns (all but ``wall_time``) of a plan's records (:class:`dexlang.plan.Plan`)."""
    error = plan.error_info()
    limits = np.concatenate([f.torque_limits for f in plan.hand.fingers]).reshape(-1, 2)
    return {
        "status": plan.status,
        **_least_margin(plan),
        **_insertion(plan),
        "torque_ratio": torque_ratio(plan.joint_torque_column(), limits),
        "error": error["message"] if error else None,
    }


def _failed(status: str, message: str) -> dict[str, Any]:
    row = dict.fromkeys(RESULT_COLUMNS)
    row.update(status=status, error=message)
    return row


def evaluate_point(program: Prepared, job: SweepJob, index: int, point: tuple[float, ...]) -> PointResult:
    """Plan one point; never raises (but for KeyboardInterrupt and the like)."""
    from dexlang.plan import check_finite, plan_to_json
    from dexlang.runtime import plan_program

    start = time.perf_counter()
    plan = None
    try:
        compiled = program.compile(job.values(point))
        result = plan_program(compiled, job.method, hand_model=program.hand_model(compiled))
        result.program = job.bundle.origin
        check_finite(result)  # as writing the plan would: a NaN is a bug, an 'error' row
        columns = row_from_plan(result)
        if job.keep_plans:
            plan = plan_to_json(result)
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

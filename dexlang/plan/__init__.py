"""The plan format ``dexlang.plan/1`` and its one owner: typed records, one writer, one reader.

``from dexlang.plan import Plan, read_plan, write_plan, plan_to_json`` - the runtime produces a
:class:`~dexlang.plan.records.Plan`; :func:`~dexlang.plan.writer.write_plan` writes it
(``docs/plan-format.md``); :func:`~dexlang.plan.reader.read_plan` reads it back into the same
records, for the command line, the plots, the REPL, the preview and sweeps alike.

The writer's and the reader's names are imported at their first use (:pep:`562`): the planner
needs only the records before its first step, and the writer's and reader's own imports
(``json``, ``orjson``) are paid by what writes or reads a plan.
"""

from importlib import import_module
from typing import TYPE_CHECKING, Any

from dexlang.plan.records import (
    PLAN_FORMAT,
    ContactInfo,
    ContactView,
    Event,
    FingerInfo,
    HandInfo,
    MoveRecord,
    Plan,
    Status,
    StepBlock,
    StepView,
    Verdict,
    Violation,
)

if TYPE_CHECKING:
    from dexlang.plan.reader import PlanFormatError, read_plan
    from dexlang.plan.writer import NonFiniteError, check_finite, plan_to_json, write_plan

#: The names imported at their first use, and their modules.
_LATER = {
    "PlanFormatError": "reader",
    "read_plan": "reader",
    "NonFiniteError": "writer",
    "check_finite": "writer",
    "plan_to_json": "writer",
    "write_plan": "writer",
}

__all__ = [
    "check_finite",
    "PLAN_FORMAT",
    "Status",
    "Event",
    "ContactInfo",
    "FingerInfo",
    "HandInfo",
    "Violation",
    "StepBlock",
    "StepView",
    "ContactView",
    "MoveRecord",
    "Verdict",
    "Plan",
    "plan_to_json",
    "write_plan",
    "read_plan",
    "PlanFormatError",
    "NonFiniteError",
]


def __getattr__(name: str) -> Any:
    module = _LATER.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value

"""The plan format ``dexlang.plan/1`` and its one owner: typed records, one writer, one reader.

``from dexlang.plan import Plan, read_plan, write_plan, plan_to_json`` - the runtime produces a
:class:`~dexlang.plan.records.Plan`; :func:`~dexlang.plan.writer.write_plan` writes it
(``docs/plan-format.md``); :func:`~dexlang.plan.reader.read_plan` reads it back into the same
records, for the command line, the plots, the REPL, the preview and sweeps alike.
"""

from dexlang.plan.reader import PlanFormatError, read_plan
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
from dexlang.plan.writer import NonFiniteError, check_finite, plan_to_json, write_plan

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

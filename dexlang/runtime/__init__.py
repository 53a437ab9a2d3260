"""The runtime: executes compiled programs against a simulated world and produces plans.

``plan_program(program, method)`` runs the three moves of report sec. 2 (FREE, GUARDED,
COMPLIANT) through the kinematic core (sec. 3), the force core (sec. 4-6) and the Whitney
insertion simulator, and returns a :class:`Plan` whose JSON form is ``dexlang.plan/1``
(``docs/plan-format.md``).
"""

from dexlang.runtime.executor import Executor, plan_program
from dexlang.runtime.plan import PLAN_FORMAT, Event, MoveRecord, Plan, StepRecord

__all__ = ["plan_program", "Executor", "Plan", "PLAN_FORMAT", "Event", "MoveRecord", "StepRecord"]

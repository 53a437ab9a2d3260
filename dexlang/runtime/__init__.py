"""The runtime: executes compiled programs against a simulated world and produces plans.

``plan_program(program, method)`` runs the three moves of report sec. 2 (FREE, GUARDED,
COMPLIANT) through the kinematic core (sec. 3), the force core (sec. 4-6) and the Whitney
insertion simulator, and returns a :class:`dexlang.plan.Plan` (format ``dexlang.plan/1``, ``docs/plan-format.md``).

The names are loaded on first use, so that ``dexlang.runtime.cli`` (imported by every ``dex``
command to build its parser) does not pull in the numerical stages.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__all__ = ["plan_program", "Executor"]

_HOME = {
    "plan_program": "dexlang.runtime.executor",
    "Executor": "dexlang.runtime.executor",
}


def __getattr__(name: str) -> Any:
    if name in _HOME:
        return getattr(import_module(_HOME[name]), name)
    raise AttributeError(f"module 'dexlang.runtime' has no attribute {name!r}")

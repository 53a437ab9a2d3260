"""Whitney quasi-static peg-in-hole insertion simulator (placeholder docstring replaced below)."""

from dexlang.insertion.geometry import (
    Compliance,
    InitialError,
    PegHoleGeometry,
    Phase,
    jamming_parallelogram,
)
from dexlang.insertion.simulator import (
    InsertionEvent,
    InsertionResult,
    simulate_batch,
    simulate_insertion,
    wrench_about,
)
from dexlang.insertion.sweep import SweepResult, tolerance_sweep

__all__ = [
    "PegHoleGeometry",
    "Compliance",
    "InitialError",
    "Phase",
    "InsertionEvent",
    "InsertionResult",
    "simulate_insertion",
    "simulate_batch",
    "wrench_about",
    "jamming_parallelogram",
    "tolerance_sweep",
    "SweepResult",
]

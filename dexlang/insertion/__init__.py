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
from dexlang.insertion.sweep import (
    SEC7_BOX,
    SEC7_H_MOMENT,
    SEC7_REPORT_BOX,
    SweepResult,
    sec7_compliance,
    sec7_depths,
    sec7_geometry,
    sec7_sweep,
    tolerance_sweep,
)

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
    "SEC7_BOX",
    "SEC7_H_MOMENT",
    "SEC7_REPORT_BOX",
    "sec7_geometry",
    "sec7_compliance",
    "sec7_depths",
    "sec7_sweep",
]

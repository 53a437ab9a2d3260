"""Where a whole plan's time goes: exclusive wall time per stage, by wrapping each stage's entry points.

Used by ``bench_plan_scaling.py``.  A stage is a set of functions (the path, the kinematics,
the world, the forces, ...); while one of them runs its stage is charged, and a call into
another stage's function charges that one instead (exclusive times, so that the stages add up
to the time measured around them; what no stage claims is the executor's own work).  The
wrappers add about a microsecond per call, and the stages are entered a few times per chunk
of steps, not per step (except the guard's refinement).
"""

from __future__ import annotations

import functools
import importlib
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["STAGES", "StageClock"]

#: stage -> the functions charged to it, as ``module:attribute`` or ``module:Class.method``.
#: A name imported into another module is patched where it is used.
STAGES: dict[str, tuple[str, ...]] = {
    "compile": ("dexlang.compiler:compile_file",),
    "hand model": ("dexlang.kinematics.hand_model:HandModel.from_def",),
    "path": (
        "dexlang.motion.path:ScrewPath.sample",
        "dexlang.motion.path:SampledPath.__call__",
        "dexlang.motion.path:SampledPath.sample",
        "dexlang.motion.path:SampledPath.__init__",
    ),
    "kinematics": (
        "dexlang.kinematics.rolling:RollingIntegrator.run",
        "dexlang.kinematics.rolling:RollingIntegrator.step",
        "dexlang.kinematics.run:KinematicRun.__post_init__",
        "dexlang.runtime.executor:initial_state",
    ),
    "world": (
        "dexlang.runtime.world:World.reaction",
        "dexlang.runtime.world:World.contacts",
        "dexlang.runtime.moves.compliant:CompliantRunner.environment",
        "dexlang.runtime.evaluation:weight_wrenches_object",
    ),
    "simulator": (
        "dexlang.runtime.compliance:simulate_insertion",
        "dexlang.runtime.compliance:tolerance_sweep",
        "dexlang.runtime.compliance:plan_compliant_contact",
    ),
    "forces": (
        "dexlang.runtime.evaluation:solve_forces",
        "dexlang.runtime.evaluation:Evaluator.area",
        "dexlang.runtime.evaluation:Evaluator.geometry",
        "dexlang.runtime.executor:Executor._advise",
    ),
    "record": (
        "dexlang.runtime.recorder:BlockRecorder.add",
        "dexlang.runtime.recorder:BlockRecorder.block",
        "dexlang.runtime.executor:Executor._update_record",
        "dexlang.runtime.moves.compliant:CompliantRunner.extras",
    ),
    "serialise": ("dexlang.plan.writer:write_plan",),
}


class StageClock:
    """Exclusive wall time and CPU time (of the process: robust against other processes on a
    shared machine) per stage while installed (:meth:`installed`)."""

    def __init__(self, stages: dict[str, tuple[str, ...]] = STAGES) -> None:
        self.stages = stages
        self.seconds: dict[str, float] = dict.fromkeys(stages, 0.0)
        self.cpu_seconds: dict[str, float] = dict.fromkeys(stages, 0.0)
        self.calls: dict[str, int] = dict.fromkeys(stages, 0)
        self._stack: list[str] = []
        self._since = (0.0, 0.0)

    def _switch(self) -> None:
        now = (time.perf_counter(), time.process_time())
        if self._stack:
            stage = self._stack[-1]
            self.seconds[stage] += now[0] - self._since[0]
            self.cpu_seconds[stage] += now[1] - self._since[1]
        self._since = now

    def _wrap(self, stage: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def timed(*args: Any, **kwargs: Any) -> Any:
            self._switch()
            self._stack.append(stage)
            self.calls[stage] += 1
            try:
                return fn(*args, **kwargs)
            finally:
                self._switch()
                self._stack.pop()

        return timed

    @contextmanager
    def installed(self) -> Iterator[StageClock]:
        """Wrap every stage function (those that exist in this version of the code)."""
        undo: list[tuple[Any, str, Any]] = []
        try:
            for stage, names in self.stages.items():
                for name in names:
                    module_name, _, path = name.partition(":")
                    owner: Any = importlib.import_module(module_name)
                    *outer, attr = path.split(".")
                    for part in outer:
                        owner = getattr(owner, part)
                    original = (
                        owner.__dict__.get(attr) if isinstance(owner, type) else getattr(owner, attr, None)
                    )
                    if original is None:
                        continue
                    if isinstance(original, classmethod):
                        wrapped: Any = classmethod(self._wrap(stage, original.__func__))
                    else:
                        wrapped = self._wrap(stage, original)
                    undo.append((owner, attr, original))
                    setattr(owner, attr, wrapped)
            yield self
        finally:
            for owner, attr, original in reversed(undo):
                setattr(owner, attr, original)

    def total(self) -> float:
        return sum(self.seconds.values())

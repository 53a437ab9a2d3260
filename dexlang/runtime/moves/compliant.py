"""COMPLIANT_MOVE (report sec. 2): "the execution of the object motion is not pre-computed but
depends on an active stiffness control strategy under sensor-guidance".

Into a hole, the Whitney insertion simulator gives the executed motion and the hole's reaction
(:class:`~dexlang.runtime.compliance.CompliantExecution`), and the move ends early on a jam or a
wedge; elsewhere the stiffness law is in quasi-static equilibrium with the world's push,
friction included (:class:`~dexlang.runtime.compliance.CompliantContact`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from dexlang.compiled.ir import CompliantSpec, Move, Transform
from dexlang.plan import Event
from dexlang.runtime.compliance import Compliant, plan_compliant_contact, plan_compliant_path
from dexlang.runtime.moves.base import MoveRunner, Stop

if TYPE_CHECKING:
    from dexlang.runtime.evaluation import Chunk
    from dexlang.runtime.executor import Executor

__all__ = ["CompliantRunner"]


class CompliantRunner(MoveRunner):
    """A motion that follows the stiffness law against the environment."""

    def __init__(self, ex: Executor, move: Move, start: Transform) -> None:
        super().__init__(ex, move, start)
        assert isinstance(move.spec, CompliantSpec)
        self.compliant: Compliant
        if move.spec.hole is not None:
            self.compliant = plan_compliant_path(ex.program, ex.world.parts, move, start)
        else:
            self.compliant = plan_compliant_contact(ex.world, move, start)
        self.path = self.compliant.path
        self.times = self.compliant.times

    def environment(
        self, positions: np.ndarray, rotations: np.ndarray, times: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        return self.compliant.reactions_object(times, rotations), np.zeros(len(times))

    def keep(self, chunk: Chunk, end: int) -> None:
        """The compliance law advanced the world itself (friction anchors): nothing to redo."""

    def spectrum_box(self, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        return self.compliant.spectrum_boxes_object(rotations)

    def extras(self, times: np.ndarray) -> tuple[list[str | None], np.ndarray, np.ndarray]:
        return self.compliant.samples(times)

    def stop(self, chunk: Chunk, first: int, last_chunk: bool) -> Stop:
        ended = self.compliant.stop_index(chunk.times[first:])
        if ended is not None:
            return Stop(first + ended, done=True)
        return Stop(len(chunk) - 1, done=last_chunk)

    def finish(self, step: int, t_plan: float, t_move: float) -> list[Event]:
        return self.compliant.events(step, t_plan, t_move)

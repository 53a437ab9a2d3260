"""FREE_MOVE (report sec. 2): "the execution of an object motion in the working space of the
hand is totally unconstrained ... a collision with other components in the environment is not
expected".

Decision: a free move may start touching the environment (after a guarded contact); it
collides when the object's penetration into any part grows beyond its value at the move's start
(by more than 1 µm).  A collision ends the plan with an error that says where and how deep, and
what to do about the path (not about friction: no force would fix a path through a table).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from dexlang.errors import PhysicsError
from dexlang.quantities import Physical
from dexlang.runtime.moves.base import MoveRunner, Stop

if TYPE_CHECKING:
    from dexlang.runtime.evaluation import Chunk

__all__ = ["FreeRunner", "COLLISION_TOL"]

#: How much deeper than at its start (m) the object may reach into the environment.
COLLISION_TOL = 1e-6


class FreeRunner(MoveRunner):
    """A commanded screw motion that must not run into the environment."""

    start_penetration: float | None = None

    def stop(self, chunk: Chunk, first: int, last_chunk: bool) -> Stop:
        if self.start_penetration is None:
            self.start_penetration = float(chunk.penetration[0])
        grown = np.nonzero(chunk.penetration[first:] > self.start_penetration + COLLISION_TOL)[0]
        if not grown.size:
            return Stop(len(chunk) - 1, done=last_chunk)
        k = first + int(grown[0])
        depth = float(chunk.penetration[k])
        part = self.ex.world.deepest_part(chunk.positions[k], chunk.rotations[k])
        error = PhysicsError(
            f"the object hits '{part}' during a FREE_MOVE",
            span=self.move.span,
            step=self.ex.plan_step(k, first),
            t=self.ex.t + float(chunk.times[k]),
            part=part,
            penetration=Physical(depth, "length"),
            hint=(
                f"keep the path at least {Physical(depth - self.start_penetration, 'length')} clear of '{part}' "
                "(end the move earlier or move the object away from it), or make contact on purpose "
                "with a GUARDED_MOVE"
            ),
        )
        return Stop(k, done=True, error=error)

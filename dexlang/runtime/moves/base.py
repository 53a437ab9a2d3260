"""The interface of a move kind's execution (report sec. 2): one runner class per kind.

The executor drives every move the same way - integrate the kinematics along the runner's
``path`` at its ``times`` chunk by chunk, evaluate each chunk (external wrench, force area,
forces), ask the runner where the move stops, record - and the runner supplies what its kind
means: where the object goes, what the environment does to it, when the move ends, what it
says when it ends.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from msgspec import Struct

from dexlang.compiled.ir import Move, Transform
from dexlang.errors import PhysicsError
from dexlang.forces.transforms import rotate_wrench
from dexlang.motion import ObjectPath, ScrewPath, sample_times
from dexlang.plan import Event

if TYPE_CHECKING:
    from dexlang.runtime.evaluation import Chunk
    from dexlang.runtime.executor import Executor

__all__ = ["Stop", "MoveRunner", "LONG_CHUNK"]


class Stop(Struct, frozen=True):
    """Where a chunk's recording ends (``end``, an index into the chunk, inclusive), whether
    the move ends there (``done``), and the physics error that ends the plan there, if any."""

    end: int
    done: bool = False
    error: PhysicsError | None = None


#: Steps integrated and evaluated together where no guard is looked at between them: a
#: chunk's per-call costs (the force core's batch, the world's queries) shared by more steps.
LONG_CHUNK = 512


class MoveRunner:
    """The execution of one move.  The default is a commanded (precomputed) screw motion whose
    environment reaction comes from the world (penalty contact with friction).

    ``chunk``: how many steps are integrated before :meth:`stop` is asked; a guard
    (:class:`~dexlang.runtime.moves.guarded.GuardedRunner`) wants short ones, so that little
    is integrated past the instant it fires."""

    chunk = LONG_CHUNK

    def __init__(self, ex: Executor, move: Move, start: Transform) -> None:
        self.ex = ex
        self.move = move
        self.start = start
        self.path: ObjectPath = ScrewPath(move.motion, start)
        self.times = sample_times(self.path.duration, move.motion.time_law.dt)
        self._anchors = ex.world.snapshot()

    def environment(
        self, positions: np.ndarray, rotations: np.ndarray, times: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The environment's wrench on the object (S, 6), object frame, moment about its origin,
        and the penetration (S,) at the chunk's poses (the world's friction advances)."""
        self._anchors = self.ex.world.snapshot()
        wrench, depth = self.ex.world.reaction(positions, rotations)
        return rotate_wrench(np.swapaxes(rotations, -1, -2), wrench), depth

    def environment_at(self, chunk: Chunk, k: int, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        """The environment's wrench (6,) object frame at a trial pose between rows ``k - 1`` and
        ``k`` of ``chunk`` (friction from the anchors after row ``k - 1``)."""
        world = self.ex.world
        kept = world.snapshot()
        world.restore(self._anchors)
        world.reaction(chunk.positions[:k], chunk.rotations[:k])
        wrench, _ = world.reaction(position[None], rotation[None], commit=False)
        world.restore(kept)
        return rotate_wrench(rotation.T, wrench[0])

    def keep(self, chunk: Chunk, end: int) -> None:
        """Only the chunk's rows up to ``end`` are kept: the world's friction as after them."""
        world = self.ex.world
        world.restore(self._anchors)
        world.reaction(chunk.positions[: end + 1], chunk.rotations[: end + 1])

    def spectrum_box(self, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The move's insertion spectrum as a box (S, 6) lo/hi in the object frame, if it has one."""
        return None

    def extras(self, times: np.ndarray) -> tuple[list[str | None], np.ndarray, np.ndarray]:
        """Per row: the insertion phase, the simulator's values (S, 6) and whether there are any."""
        n = len(times)
        return [None] * n, np.zeros((n, 6)), np.zeros(n, bool)

    def stop(self, chunk: Chunk, first: int, last_chunk: bool) -> Stop:
        """Where the move stops in ``chunk`` (rows ``first..`` are new); the default: at its end."""
        return Stop(len(chunk) - 1, done=last_chunk)

    def finish(self, step: int, t_plan: float, t_move: float) -> list[Event]:
        """The events the move ends with (at plan step ``step``)."""
        return []

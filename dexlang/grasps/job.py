"""What every evaluation of a grasp search shares: the program, its space, the method, the trace.

A :class:`GraspJob` is the *program bundle* of the search: the compiled program (with its
ranges and choices), the internal-force method and its options, and - once the reference plan
has been made - the :class:`~dexlang.grasps.trace.TaskTrace`.  It pickles (the hand model and
the world are rebuilt where it is unpickled), so that the evaluations
(:func:`dexlang.grasps.screen.screen`, :func:`dexlang.grasps.screen.rolling`,
:func:`dexlang.grasps.evaluate.evaluate`: each a function of the job and candidates) can run on
workers of a cluster as well as in this process.
"""

from __future__ import annotations

from functools import cached_property
from pathlib import Path
from typing import Any

from dexlang.compiled.ir import Program
from dexlang.grasps.space import GraspSpace
from dexlang.grasps.trace import TaskTrace
from dexlang.kinematics import HandModel
from dexlang.kinematics.inverse_kinematics import KarlsruheChain, karlsruhe_chain
from dexlang.runtime.world import World

__all__ = ["GraspJob"]


class GraspJob:
    """The shared context of one grasp search."""

    def __init__(
        self,
        program: Program,
        method: str = "lp",
        options: dict[str, Any] | None = None,
        *,
        hand_model: HandModel | None = None,
    ) -> None:
        self.program = program
        self.method = method
        self.options = dict(options or {})
        self.space = GraspSpace(program)
        self.trace: TaskTrace | None = None
        if hand_model is not None:
            self.__dict__["hand"] = hand_model

    @cached_property
    def hand(self) -> HandModel:
        """The program's hand as a Pinocchio model (built once per process)."""
        return HandModel.from_def(self.program.hand, Path(self.program.file).parent)

    @cached_property
    def world(self) -> World:
        """The environment as simulated (for the checks of a grasp against it)."""
        return World(self.program.environment, self.program.object)

    @cached_property
    def chains(self) -> tuple[KarlsruheChain | None, ...]:
        """Each finger's closed-form chain (report sec. 7), None where the finger has none."""
        return tuple(karlsruhe_chain(self.hand, i) for i in range(self.hand.fno))

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        for name in ("hand", "world", "chains"):
            state.pop(name, None)
        return state

"""What every evaluation of a grasp search shares: the program, its space, the method, the trace.

A :class:`GraspJob` is the *program bundle* of the search: the compiled program (with its
ranges and choices), the internal-force method and its options, and - once the reference plan
has been made - the :class:`~dexlang.grasps.trace.TaskTrace`.  The evaluations
(:func:`dexlang.grasps.screen.screen`, :func:`dexlang.grasps.screen.rolling`,
:func:`dexlang.grasps.evaluate.plan_json`) are functions of the job and a list of candidates, so
that they run on the workers of a cluster (:mod:`dexlang.grasps.distribute`) as well as here.

A job that is sent to workers carries the program's source files as a ``dex sweep`` bundle
(:class:`dexlang.sweep.bundle.Bundle`): a worker compiles the program from them once (the
compiled form names its files and is not sent) and builds the hand model, the world and the
closed-form chains where it uses them.
"""

from __future__ import annotations

from functools import cached_property
from pathlib import Path
from typing import Any

from dexlang.compiled.ir import Program
from dexlang.errors import DexError
from dexlang.grasps.space import GraspSpace
from dexlang.grasps.trace import TaskTrace
from dexlang.kinematics import HandModel
from dexlang.kinematics.inverse_kinematics import KarlsruheChain, karlsruhe_chain
from dexlang.runtime.world import World
from dexlang.sweep.bundle import Bundle, prepared

__all__ = ["GraspJob"]

#: What a job rebuilds where it is unpickled.
_REBUILT = ("program", "space", "hand", "world", "chains")


class GraspJob:
    """The shared context of one grasp search (``bundle``: the program's sources, needed only to
    send the job to other processes)."""

    def __init__(
        self,
        program: Program,
        method: str = "lp",
        options: dict[str, Any] | None = None,
        *,
        hand_model: HandModel | None = None,
        bundle: Bundle | None = None,
    ) -> None:
        self.method = method
        self.options = dict(options or {})
        self.bundle = bundle
        self.trace: TaskTrace | None = None
        self.__dict__["program"] = program
        if hand_model is not None:
            self.__dict__["hand"] = hand_model

    @cached_property
    def program(self) -> Program:
        """The compiled program (on a worker: compiled from the bundle, once)."""
        if self.bundle is None:
            raise DexError("this grasp job has neither its program nor the program's bundle")
        return prepared(self.bundle).compile({})

    @cached_property
    def space(self) -> GraspSpace:
        """The program's candidates (:mod:`dexlang.grasps.space`)."""
        return GraspSpace(self.program)

    @cached_property
    def hand(self) -> HandModel:
        """The program's hand as a Pinocchio model (built once per process)."""
        if self.bundle is not None:
            return prepared(self.bundle).hand_model(self.program)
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
        if self.bundle is None:
            raise DexError("a grasp job is sent to workers with its program's bundle (make_bundle)")
        return {k: v for k, v in self.__dict__.items() if k not in _REBUILT}

"""One runner per move kind (report sec. 2), behind one interface (:mod:`.base`)."""

from dexlang.compiled.ir import MoveKind
from dexlang.runtime.moves.base import MoveRunner, Stop
from dexlang.runtime.moves.compliant import CompliantRunner
from dexlang.runtime.moves.free import FreeRunner
from dexlang.runtime.moves.guarded import GuardedRunner

__all__ = ["RUNNERS", "MoveRunner", "Stop", "FreeRunner", "GuardedRunner", "CompliantRunner"]

#: The runner of each move kind.
RUNNERS: dict[MoveKind, type[MoveRunner]] = {
    MoveKind.FREE: FreeRunner,
    MoveKind.GUARDED: GuardedRunner,
    MoveKind.COMPLIANT: CompliantRunner,
}

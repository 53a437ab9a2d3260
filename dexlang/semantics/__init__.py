"""Semantics: names, units and dimensions, ranges, tasks; the incremental :class:`Session`.

* :mod:`~dexlang.semantics.units` - :class:`~dexlang.semantics.units.Quantity` (dimensions and the
  unit table: :mod:`dexlang.dimensions`);
* :mod:`~dexlang.semantics.evaluate` - expressions to quantities;
* :mod:`~dexlang.semantics.modules` - imports (stdlib and relative paths, cycles), reading sources;
* :mod:`~dexlang.semantics.definitions` - hands, objects, environment, grasps to IR;
* :mod:`~dexlang.semantics.urdf` - URDF hand files checked before Pinocchio reads them;
* :mod:`~dexlang.semantics.moves` - motion, force, sensor and stiffness specs;
* :mod:`~dexlang.semantics.tasks` - calls, recursion, expansion;
* :mod:`~dexlang.semantics.checker` - all of it in order, every error collected (a
  :class:`~dexlang.semantics.checker.Checker` extends a check module by module);
* :mod:`~dexlang.semantics.session` - the REPL's incremental session.
"""

from dexlang.semantics.checker import Analysis, analyse, check_file, check_path, check_source, check_text
from dexlang.semantics.session import CheckedRun, Defined, Session

__all__ = [
    "Session",
    "Defined",
    "CheckedRun",
    "Analysis",
    "analyse",
    "check_path",
    "check_text",
    "check_file",
    "check_source",
]

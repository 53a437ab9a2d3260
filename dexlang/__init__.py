"""dexlang: a task-level motion programming language for dextrous multi-finger robot hands.

The pipeline (one package per stage, data flows one way):
``syntax`` (Lark parse, AST) -> ``semantics`` (names, units, checks) -> ``compiled``
(typed IR: trajectories, force areas, specs) -> ``motion`` (screw motions, time laws) ->
``kinematics`` (Pinocchio hands, surfaces, rolling) -> ``forces`` (grip matrix, planners,
optimisers) -> ``insertion`` (Whitney simulator) -> ``runtime`` (moves, world, sensors, plan)
-> front ends (``cli``, ``repl``, ``preview``).

Science: G. Woehlke, "Grasp planning and force computation for dextrous object manipulation
with multi-finger robot hands", ICSI TR-94-018, 1994 (cited as "the report").
"""

from dexlang.errors import DexError

__version__ = "0.1.0"

__all__ = ["DexError", "__version__"]

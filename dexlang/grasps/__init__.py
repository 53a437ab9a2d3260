"""The grasp planner: contacts given as ranges, ranked by how securely they carry the whole task.

A program whose contacts are ranges (``contact f1 on side([60, 120] deg, [0, 10] mm) ...``) or
that offers several grasps (``grasp best of tripod, pinch``) leaves the grasp open; this package
chooses it by the **task-wide least margin**: the minimum over every move, step and force-area
vertex of the force core's margin (report sec. 6.3), with reach, joint and torque limits and the
rolling fingertips of sec. 3 on the way.  The report's sec. 7 closes with the comparison of grasp
configurations by their robustness (Fig. 9); this is that comparison made over the whole task.

* :mod:`~dexlang.grasps.space` - the candidates: choices and ranges, a seeded Sobol' sample, one
  candidate applied to the program;
* :mod:`~dexlang.grasps.trace` - the task as every candidate meets it (object poses, external
  wrenches, force areas), from one reference plan;
* :mod:`~dexlang.grasps.screen` - the cheap stages: reach and the first step (exact), fixed
  contacts at key poses, rolling fingertips at a coarse step, each batched in the force core;
* :mod:`~dexlang.grasps.evaluate` - one candidate's full plan reduced to its result row;
* :mod:`~dexlang.grasps.refine` - Hooke-Jeeves pattern search on the continuous parameters;
* :mod:`~dexlang.grasps.search` - the pipeline and its ranking;
* :mod:`~dexlang.grasps.report`, :mod:`~dexlang.grasps.plots` - the table, the JSON, the figure;
* :mod:`~dexlang.grasps.cli` - ``dex grasps`` (its registrar imports nothing heavy).

Nothing is imported here, so that registering the command costs nothing.
"""

__all__: list[str] = []

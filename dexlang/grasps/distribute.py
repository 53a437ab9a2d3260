"""Where the grasp search's batches run: in this process, or on ``dex sweep``'s Dask cluster.

A :class:`Runner` maps a stage - a function of the job and a list of candidates
(:func:`dexlang.grasps.screen.screen`, :func:`~dexlang.grasps.screen.rolling`,
:func:`dexlang.grasps.evaluate.plan_json`) - over the candidates: in this process when it has
no engine (one worker, the default), else on the cluster of a
:class:`dexlang.sweep.engine.Engine` (an embedded ``LocalCluster`` of worker processes bound to
127.0.0.1, or an existing scheduler).  There the job is scattered to every worker once per
stage (it carries the program's bundle: each worker compiles the program once and keeps its
hand model) and the candidates go out in :data:`CHUNKS_PER_THREAD` chunks per worker thread, so
that the workers finish together; the results come back in the candidates' order.  A batch of
one candidate (the refinement's pattern search, which is sequential) runs here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

from dexlang.grasps.job import GraspJob

__all__ = ["Runner", "CHUNKS_PER_THREAD"]

#: Chunks per worker thread of a distributed stage.
CHUNKS_PER_THREAD = 3


class Runner:
    """Runs the search's stages here (``engine`` None) or on a ``dex sweep`` engine's cluster."""

    def __init__(self, engine: Any = None) -> None:
        self.engine = engine

    @property
    def threads(self) -> int:
        """Worker threads the stages run on (1 in this process)."""
        return 1 if self.engine is None else max(int(self.engine.threads()), 1)

    def map(
        self, stage: Callable[[GraspJob, list[Any]], list[Any]], job: GraspJob, items: Sequence[Any]
    ) -> list[Any]:
        """``stage(job, items)``, split over the cluster's workers when there is one."""
        items = list(items)
        if self.engine is None or len(items) <= 1:
            return stage(job, items)
        client = self.engine.client
        size = max(1, math.ceil(len(items) / (CHUNKS_PER_THREAD * self.threads)))
        chunks = [items[k : k + size] for k in range(0, len(items), size)]
        shared = client.scatter(job, broadcast=True, hash=False)
        futures = client.map(stage, [shared] * len(chunks), chunks, pure=False)
        return [result for part in client.gather(futures) for result in part]

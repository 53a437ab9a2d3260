"""The grasp search: sample, reject early, screen, refine the promising, plan the best, rank.

:func:`search` runs the pipeline on a program with an open grasp (report sec. 7's comparison of
grasp configurations, made over the whole task):

1. **reference**: the nominal candidate (the first grasp of each choice, the middle of each
   range) is planned in full; its plan gives the task's trace (:mod:`~dexlang.grasps.trace`).
   When it stops before the end, further reachable candidates are planned, up to
   :data:`REFERENCE_TRIES`, and the most complete plan gives the trace;
2. **sample**: ``candidates`` points of a seeded scrambled Sobol' sequence over the choices and
   ranges (:mod:`~dexlang.grasps.space`);
3. **reach** and **screen** (every sampled candidate, :func:`dexlang.grasps.screen.screen`);
4. **rolling** (the best by the screen: :func:`promoted` of them, :func:`dexlang.grasps.screen.rolling`;
   when fewer survive the screen, those it turned down that got furthest fill the room: the
   screen's fixed contacts are an approximation, the rolling screen is the kinematic core);
5. **refine**: from the best :data:`REFINE_SEEDS` by the rolling screen (the best of each
   grasp choice first), Hooke-Jeeves on the rolling screen's margin
   (:mod:`~dexlang.grasps.refine`);
6. **plan**: the ``top`` best by the rolling screen (refined points included) are planned in
   full (:func:`dexlang.grasps.evaluate.evaluate`), and the **ranking** is of full plans only:
   feasible plans by their task margin, then infeasible ones by theirs, then plans a physics
   error stopped.  A screened margin orders candidates for the next stage and never for the
   ranking.

Every candidate evaluated (nominal, sampled, refined) is in the result with the deepest stage it
reached, its margin there, where it binds, or why it was rejected.  The screens and the full
plans run on a :class:`~dexlang.grasps.distribute.Runner`: this process, or a Dask cluster.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
from msgspec import Struct, field

from dexlang.compiled.ir import Program
from dexlang.errors import DexError
from dexlang.grasps.defaults import DEFAULT_CANDIDATES, DEFAULT_TOP
from dexlang.grasps.distribute import Runner
from dexlang.grasps.evaluate import Planned, evaluate, plan_json, planned_result
from dexlang.grasps.job import GraspJob
from dexlang.grasps.refine import REFINE_EVALUATIONS, refine
from dexlang.grasps.screen import Screened, reaches, rolling, screen
from dexlang.grasps.space import Candidate
from dexlang.grasps.trace import task_trace
from dexlang.kinematics import HandModel
from dexlang.plan import read_plan
from dexlang.sweep.bundle import Bundle

__all__ = [
    "STAGES",
    "CandidateResult",
    "SearchResult",
    "search",
    "promoted",
    "REFINE_SEEDS",
    "REFERENCE_TRIES",
]

#: The stages in order; a candidate's ``stage`` is the deepest it reached.
STAGES = ("reach", "screen", "rolling", "plan")
#: Seeds of the refinement (the best by the rolling screen, one per grasp choice first).
REFINE_SEEDS = 2
#: Candidates planned in full, at most, to find a reference that gets through the task.
REFERENCE_TRIES = 4
#: Finalists and refinement seeds differ in a choice or by at least this share of some range:
#: the top of a ranking are alternatives, not one optimum and its neighbours.
DISTINCT = 0.25


class CandidateResult(Struct, eq=False):
    """One candidate and what each stage it went through found."""

    index: int
    candidate: Candidate
    text: str
    screen: Screened | None = None
    rolling: Screened | None = None
    planned: Planned | None = None

    @property
    def deepest(self) -> Planned | Screened | None:
        """What the deepest stage the candidate went through found."""
        return self.planned or self.rolling or self.screen

    @property
    def stage(self) -> str:
        """The deepest stage the candidate reached (``reach`` when it was rejected there)."""
        last = self.deepest
        if isinstance(last, Planned):
            return "plan"
        return last.stage if last is not None else "reach"

    @property
    def margin(self) -> float | None:
        """The margin of the deepest stage (N): the task margin of the full plan when planned."""
        last = self.deepest
        return last.margin if last is not None else None

    @property
    def rejected(self) -> str | None:
        """Why the candidate cannot carry the task, from the deepest stage that says so."""
        last = self.deepest
        return last.rejected if last is not None else None

    @property
    def status(self) -> str:
        """``ok`` / ``infeasible`` / ``failed`` (full plan), ``rejected`` or ``screened``."""
        if self.planned is not None:
            return self.planned.status
        return "rejected" if self.rejected is not None else "screened"

    def score(self, stage: str) -> float:
        """The candidate's margin at ``stage`` (``-inf`` when rejected or not evaluated there)."""
        found = {"screen": self.screen, "rolling": self.rolling}[stage]
        if found is None or found.rejected is not None or found.margin is None:
            return -math.inf
        return found.margin


class SearchResult(Struct):
    """The search's every candidate, the ranking of the planned ones (best first), the
    number of candidates each stage rejected, and each stage's time: ``{stage: (wall s, CPU s)}``
    (CPU: this process's, the candidates are evaluated in it)."""

    job: GraspJob
    candidates: list[CandidateResult]
    ranking: list[CandidateResult]
    rejections: dict[str, int]
    timings: dict[str, tuple[float, float]]
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def best(self) -> CandidateResult | None:
        return self.ranking[0] if self.ranking else None

    def top(self, k: int) -> list[CandidateResult]:
        return self.ranking[:k]


def promoted(sampled: int, top: int) -> int:
    """How many screened candidates go on to the rolling screen: a tenth of the sample, at
    least four times the planned top."""
    return max(4 * top, math.ceil(sampled / 10))


def _rank_key(r: CandidateResult) -> tuple[int, float]:
    assert r.planned is not None
    order = {"ok": 0, "infeasible": 1, "failed": 2}[r.planned.status]
    margin = r.planned.margin
    return (order, -(margin if margin is not None else -math.inf))


class _Search:
    """The pipeline's state: every candidate met so far (one result per distinct candidate)."""

    def __init__(self, job: GraspJob, runner: Runner, progress: Callable[[str], None] | None) -> None:
        self.job = job
        self.runner = runner
        self.progress = progress or (lambda _: None)
        self.results: list[CandidateResult] = []
        self.by_key: dict[tuple, CandidateResult] = {}
        self.timings: dict[str, tuple[float, float]] = {}

    @contextmanager
    def timed(self, name: str) -> Iterator[None]:
        wall, cpu = time.perf_counter(), time.process_time()
        try:
            yield
        finally:
            w, c = self.timings.get(name, (0.0, 0.0))
            self.timings[name] = (w + time.perf_counter() - wall, c + time.process_time() - cpu)

    def add(self, candidate: Candidate) -> CandidateResult:
        key = self.job.space.key(candidate)
        if key not in self.by_key:
            result = CandidateResult(len(self.results), candidate, self.job.space.text(candidate))
            self.results.append(result)
            self.by_key[key] = result
        return self.by_key[key]

    def plan(self, result: CandidateResult) -> Planned:
        if result.planned is None:
            result.planned = evaluate(self.job, result.candidate)
        return result.planned

    def plan_all(self, results: list[CandidateResult]) -> None:
        """Full plans of ``results``, on the runner's workers (read back from their JSON)."""
        todo = [r for r in results if r.planned is None]
        if self.runner.engine is None:
            for r in todo:
                self.plan(r)
            return
        for r, data in zip(
            todo, self.runner.map(plan_json, self.job, [r.candidate for r in todo]), strict=True
        ):
            data["program"] = self.job.program.file  # the worker planned its copy of the files
            r.planned = planned_result(read_plan(data))

    # ------------------------------------------------------------------ stages
    def reference(self, sampled: list[CandidateResult]) -> None:
        """Plan the nominal candidate (and, if it stops early, reachable others) for the trace."""
        job = self.job
        nominal = self.add(job.space.nominal())
        tried = [nominal]
        self.plan(nominal)
        best = nominal
        queue = iter(sampled)
        while not _complete(best) and len(tried) < REFERENCE_TRIES:
            nxt = next(queue, None)
            if nxt is None:
                break
            if not reaches(job, nxt.candidate):
                continue
            tried.append(nxt)
            self.plan(nxt)
            if _steps(nxt) > _steps(best):
                best = nxt
        assert best.planned is not None
        job.trace = task_trace(job.space.resolve(best.candidate), best.planned.plan)
        self.progress(f"reference plan: {best.text or 'the nominal grasp'} ({best.planned.status})")

    def stage(self, name: str, results: list[CandidateResult]) -> None:
        todo = [r for r in results if getattr(r, name) is None]
        run = screen if name == "screen" else rolling
        for r, found in zip(todo, self.runner.map(run, self.job, [r.candidate for r in todo]), strict=True):
            setattr(r, name, found)

    def distinct(self, ordered: list[CandidateResult], count: int) -> list[CandidateResult]:
        """The first ``count`` of ``ordered`` that differ from each other (:data:`DISTINCT`)."""
        chosen: list[CandidateResult] = []
        for r in ordered:
            if len(chosen) == count:
                break
            if all(self.apart(r.candidate, c.candidate) for c in chosen):
                chosen.append(r)
        return chosen

    def apart(self, a: Candidate, b: Candidate) -> bool:
        space = self.job.space
        if a.picks != b.picks:
            return True
        active = space.active(a)
        if not active:
            return False
        gap = np.abs(space.coordinates(a)[active] - space.coordinates(b)[active]).max()
        return bool(gap >= DISTINCT)

    def refine(self, pool: list[CandidateResult], seeds: int, evaluations: int) -> None:
        best_first = sorted(
            (r for r in pool if r.score("rolling") > -math.inf), key=lambda r: -r.score("rolling")
        )
        # the best of each grasp choice first, then the others best first
        firsts = [
            r
            for k, r in enumerate(best_first)
            if all(o.candidate.picks != r.candidate.picks for o in best_first[:k])
        ]
        chosen = self.distinct(firsts + [r for r in best_first if r not in firsts], seeds)

        def objective(candidate: Candidate) -> float:
            result = self.add(candidate)
            self.stage("rolling", [result])
            return result.score("rolling")

        for seed in chosen:
            refine(self.job.space, seed.candidate, objective, max_evals=evaluations)


def _promotion_order(sampled: list[CandidateResult]) -> list[CandidateResult]:
    """Who goes on to the rolling screen first: the screen's survivors by their margin, then -
    when the rolling screen has room for more - those the screen turned down (its fixed contacts
    are an approximation) that got furthest through the task; never those the reach stage
    rejected (that is exact)."""
    survivors = sorted(
        (r for r in sampled if r.score("screen") > -math.inf), key=lambda r: -r.score("screen")
    )
    turned_down = sorted(
        (r for r in sampled if r.screen is not None and r.screen.stage == "screen" and r.screen.rejected),
        key=lambda r: -(r.screen.step or 0),  # type: ignore[union-attr]
    )
    return survivors + turned_down


def _complete(result: CandidateResult) -> bool:
    return result.planned is not None and result.planned.plan.error is None and result.planned.plan.complete


def _steps(result: CandidateResult) -> int:
    return result.planned.plan.step_count if result.planned is not None else 0


def search(
    program: Program,
    *,
    candidates: int = DEFAULT_CANDIDATES,
    seed: int = 0,
    top: int = DEFAULT_TOP,
    method: str = "lp",
    options: dict[str, Any] | None = None,
    hand_model: HandModel | None = None,
    refine_seeds: int = REFINE_SEEDS,
    refine_evaluations: int | None = None,
    progress: Callable[[str], None] | None = None,
    runner: Runner | None = None,
    bundle: Bundle | None = None,
) -> SearchResult:
    """Choose the grasp of ``program`` (see the module's doc); ``candidates`` sampled with
    ``seed``, the best ``top`` planned in full and ranked; ``runner``: where the stages run (this
    process by default; a cluster needs the program's ``bundle``)."""
    runner = runner or Runner()
    if runner.engine is not None and bundle is None:
        raise DexError("a grasp search on a cluster needs the program's bundle (dexlang.sweep.bundle)")
    job = GraspJob(program, method, options, hand_model=hand_model, bundle=bundle)
    s = _Search(job, runner, progress)
    sampled = list(dict.fromkeys(s.add(c) for c in job.space.sample(candidates, seed)))
    with s.timed("reference"):
        s.reference(sampled)
    s.progress(f"screening {len(sampled)} candidates")
    with s.timed("screen"):
        s.stage("screen", sampled)
    rolled = _promotion_order(sampled)[: promoted(len(sampled), top)]
    s.progress(f"rolling screen of the best {len(rolled)}")
    with s.timed("rolling"):
        s.stage("rolling", rolled)
    s.progress("refining the best")
    with s.timed("refine"):
        s.refine(rolled, refine_seeds, refine_evaluations or REFINE_EVALUATIONS)
    pool = sorted((r for r in s.results if r.score("rolling") > -math.inf), key=lambda r: -r.score("rolling"))
    finalists = s.distinct(pool, top)
    s.progress(f"planning the best {len(finalists)} in full")
    with s.timed("plan"):
        s.plan_all(finalists)
    ranking = sorted((r for r in s.results if r.planned is not None), key=_rank_key)
    rejections = {stage: 0 for stage in STAGES}
    for r in s.results:
        if r.status in ("rejected", "failed"):
            rejections[r.stage] += 1
    settings = {
        "candidates": candidates,
        "seed": seed,
        "top": top,
        "method": method,
        "promoted": len(rolled),
        "refine_seeds": refine_seeds,
    }
    return SearchResult(job, s.results, ranking, rejections, s.timings, settings)

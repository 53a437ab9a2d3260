"""The screening stages against the full plans they stand in for.

The reach stage is exact (it agrees with the planner and costs little); the fixed-contact screen
is exact at the first step; the rolling screen's task margin is the full plan's to within a
small tolerance.  Each check compares with a real full plan of the same candidate.
"""

from __future__ import annotations

import pickle
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from grasps_testlib import CHOICE

from dexlang.compiler import compile_file
from dexlang.errors import DexError
from dexlang.forces import solve_steps
from dexlang.grasps import screen as screens
from dexlang.grasps.evaluate import evaluate
from dexlang.grasps.job import GraspJob
from dexlang.grasps.space import Candidate
from dexlang.sweep.bundle import Prepared, make_bundle


def test_the_rolling_screen_gives_the_full_plans_task_margin(choice_search: Any) -> None:
    """For every candidate of the search that was both rolled and planned (the best ones)."""
    both = [r for r in choice_search.candidates if r.planned is not None and r.rolling is not None]
    assert len(both) >= 3
    for r in both:
        assert r.planned.margin is not None and r.rolling.margin is not None
        assert r.rolling.margin == pytest.approx(r.planned.margin, abs=0.05 + 0.02 * abs(r.planned.margin))


@pytest.mark.slow
def test_the_rolling_screen_follows_poor_candidates_too(choice_search: Any) -> None:
    """Sampled candidates well away from the best, rolled and planned: same margin, same verdict."""
    job = choice_search.job
    picks = [c.candidate for c in choice_search.candidates if c.candidate.origin == "sample"]
    tripods = [c for c in picks if c.picks == ("tripod",)][:4]
    assert len(tripods) == 4
    rolled = screens.rolling(job, tripods)
    compared = 0
    for candidate, found in zip(tripods, rolled, strict=True):
        full = evaluate(job, candidate)
        if full.margin is None:  # the plan stopped: the rolling screen rejected it as well
            assert found.rejected is not None
            continue
        compared += 1
        assert found.rejected is None and found.margin is not None
        assert found.margin == pytest.approx(full.margin, abs=0.1 + 0.05 * abs(full.margin))
        assert (found.margin >= 0) == (full.status == "ok")
    assert compared >= 2  # the margins were compared, not only rejections


def test_the_screen_is_exact_at_the_first_step(choice_search: Any) -> None:
    job = choice_search.job
    nominal = next(r for r in choice_search.candidates if r.candidate.origin == "nominal")
    program = job.space.resolve(nominal.candidate)
    grasp = program.grasp_of(program.moves[0])
    first = job.trace.moves[0]
    state = screens._start(job, grasp, first.start, True, 0, 0)
    samples = screens._fixed_samples(job, grasp, state, [first])
    assert samples[0].step == 0
    (result,) = solve_steps(
        [samples[0].geometry], samples[0].specs, [samples[0].area], samples[0].actual[None]
    )
    assert result.margin == pytest.approx(float(nominal.planned.plan.margins()[0]), abs=1e-9)


def _unreachable(tmp_path: Path) -> Path:
    """The choice program with f1's contact range 25-35 mm above the peg's centre: too close to
    the finger's base for any joint angles within the limits."""
    text = CHOICE.read_text().replace("side([70, 130] deg, [-2, 12] mm)", "side([70, 130] deg, [25, 35] mm)")
    path = tmp_path / "unreachable.dex"
    path.write_text(text.replace("grasp best of tripod, pinch", "grasp tripod"))
    return path


@pytest.mark.slow
def test_unreachable_contacts_are_rejected_at_once_as_the_planner_rejects_them(
    tmp_path: Path, choice_search: Any
) -> None:
    job = GraspJob(compile_file(_unreachable(tmp_path)), hand_model=choice_search.job.hand)
    job.trace = choice_search.job.trace  # the same task
    candidates = job.space.sample(40, 0)
    start = time.process_time()
    found = screens.screen(job, candidates)
    per_candidate = (time.process_time() - start) / len(candidates)
    assert all(f.stage == "reach" and f.rejected for f in found)
    assert {f.rejected for f in found} == {"f1 cannot reach its contact (only beyond its joint limits)"}
    assert per_candidate < 0.01, f"{per_candidate * 1e3:.1f} ms CPU per rejected candidate"
    full = evaluate(job, candidates[0])  # the planner's own verdict, about a second
    assert full.status == "failed" and full.rejected.startswith("f1: contact out of reach")


@pytest.mark.slow
def test_a_grip_that_cannot_balance_the_task_is_rejected(choice_search: Any) -> None:
    job = choice_search.job
    pinch = Candidate(("pinch",), job.space.nominal().values)
    (found,) = screens.screen(job, [pinch])
    full = evaluate(job, pinch)
    assert full.status == "infeasible" and full.margin is None
    assert full.rejected == f"{screens.UNBALANCED} at step {full.step}"
    # held fixed, the two antipodal contacts balance the weight exactly and fail where the hole
    # first pushes back (the guard's last step); rolling, they drift off the antipodal line and
    # fail at once
    assert found.rejected == screens.UNBALANCED and found.step == job.trace.moves[1].steps[-1]
    assert full.move == 0
    block = full.plan.blocks[0]
    assert not block.feasible[full.step] and np.all(block.margin > 0)  # margins there mean nothing


def test_the_job_travels_with_its_bundle(choice_search: Any) -> None:
    """A worker that unpickles the job compiles the program from its bundle (the compiled form
    is not sent), builds the hand model, and screens the same candidates to the same margins."""
    job = GraspJob(choice_search.job.program, bundle=make_bundle(CHOICE, Prepared(CHOICE)))
    job.trace = choice_search.job.trace
    candidates = [c for c in job.space.sample(6, 11) if c.picks == ("tripod",)][:2]
    data = pickle.dumps(job)
    copy = pickle.loads(data)
    assert not {"program", "hand", "space"} & set(copy.__dict__)  # rebuilt where they are used
    here, there = screens.rolling(job, candidates), screens.rolling(copy, candidates)
    assert [h.margin for h in here] == [t.margin for t in there]
    assert [h.rejected for h in here] == [t.rejected for t in there]
    with pytest.raises(DexError, match="with its program's bundle"):
        pickle.dumps(choice_search.job)  # the search made here has none

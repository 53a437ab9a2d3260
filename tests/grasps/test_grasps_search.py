"""The grasp search on the sec. 7 task: its ranking, the chosen grasp against the hand-picked
tripod, and the chosen plan against every physics invariant of the runtime tests."""

from __future__ import annotations

import math
from typing import Any

import pytest
from grasps_testlib import CHOICE, check_joint_limits, check_pure_rolling, runtime_invariants

from dexlang.compiler import compile_file
from dexlang.grasps.search import STAGES, search
from dexlang.plan import plan_to_json


def test_the_best_grasp_carries_the_task_better_than_the_hand_picked_tripod(
    choice_search: Any, tripod_plan: Any
) -> None:
    """peg_grasp_choice.dex's ranges hold peg_in_hole.dex's tripod (90, 210, 330 deg at 5 mm), off
    their middle: the chosen grasp's task margin is at least the tripod's."""
    best = choice_search.best
    tripod_margin = float(tripod_plan.margins().min())
    assert best.status == "ok" and best.planned.margin >= tripod_margin
    assert best.candidate.picks == ("tripod",)
    nominal = next(r for r in choice_search.candidates if r.candidate.origin == "nominal")
    assert best.planned.margin > nominal.planned.margin


def test_the_ranking_is_of_full_plans_by_their_task_margin(choice_search: Any) -> None:
    ranking = choice_search.ranking
    assert len(ranking) >= 3 and all(r.planned is not None for r in ranking)
    ok = [r for r in ranking if r.status == "ok"]
    assert ranking[: len(ok)] == ok  # feasible plans first
    margins = [r.planned.margin for r in ok]
    assert margins == sorted(margins, reverse=True)
    for r in ranking:
        plan = r.planned.plan
        if r.planned.margin is not None:
            assert r.planned.margin == float(plan.margins().min())  # every move, step and vertex
            binding = r.planned.binding
            assert plan.step(binding["step"]).margin == r.planned.margin
            assert plan.step(binding["step"]).move == binding["move"]
    # the top are alternatives, not one optimum and its neighbours
    space = choice_search.job.space
    top = [space.coordinates(r.candidate) for r in choice_search.top(3)]
    for i in range(len(top)):
        for j in range(i):
            assert abs(top[i] - top[j]).max() >= 0.25


@pytest.mark.slow
def test_the_chosen_plan_passes_the_runtime_invariants(choice_search: Any) -> None:
    best = choice_search.best
    program = choice_search.job.space.resolve(best.candidate)
    data = plan_to_json(best.planned.plan)
    for name, check in runtime_invariants().items():
        check((program, best.planned.plan, data))  # a failing check raises with its name in the traceback
        assert name
    check_joint_limits(data)
    check_pure_rolling(data)
    assert data["status"] == "ok" and data["complete"]


def test_the_chosen_contacts_lie_in_their_ranges(choice_search: Any) -> None:
    best = choice_search.best
    program = choice_search.job.space.resolve(best.candidate)
    original = choice_search.job.program.grasps["tripod"]
    for placed, given in zip(program.grasps["tripod"].contacts, original.contacts, strict=True):
        for value, (lo, hi) in zip(placed.params, given.ranges, strict=True):
            assert lo <= value <= hi
    first = best.planned.plan.step(0)
    for contact, placed in zip(first.contacts, program.grasps["tripod"].contacts, strict=True):
        assert contact.xi == pytest.approx(placed.params, abs=1e-9)  # the plan starts there


def test_every_stage_is_accounted_for(choice_search: Any) -> None:
    results = choice_search.candidates
    origins = {r.candidate.origin for r in results}
    assert origins == {"nominal", "sample", "refined"}
    assert sum(r.candidate.origin == "sample" for r in results) <= 48
    pinch = [r for r in results if r.candidate.picks == ("pinch",)]
    assert len(pinch) == 1 and pinch[0].status == "rejected"  # one candidate, however often drawn
    assert set(choice_search.rejections) == set(STAGES)
    counted = sum(choice_search.rejections.values())
    assert counted == sum(r.status in ("rejected", "failed") for r in results) >= 1
    for r in results:
        if r.status == "screened":  # a margin from its deepest stage (refined points: rolling only)
            assert r.margin is not None and not math.isinf(r.score(r.stage))
        if r.candidate.origin == "refined":
            assert r.rolling is not None and r.screen is None
    assert {"reference", "screen", "rolling", "refine", "plan"} <= set(choice_search.timings)


@pytest.mark.slow
def test_the_search_is_deterministic() -> None:
    program = compile_file(CHOICE)
    a = search(program, candidates=8, seed=5, top=1, refine_evaluations=6)
    b = search(program, candidates=8, seed=5, top=1, refine_evaluations=6)
    assert [r.text for r in a.candidates] == [r.text for r in b.candidates]
    assert a.best.planned.margin == b.best.planned.margin

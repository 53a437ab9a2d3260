"""The best grasp of a program with an open grasp, for the front ends that plan one task.

``dex run`` on a program with contact ranges or ``grasp best of`` calls :func:`choose_grasp`:
the grasp search (:func:`dexlang.grasps.search.search`), then the best candidate's full plan -
already made by the search - with the choice recorded in the plan (``Plan.grasp_choice``,
``docs/plan-format.md``, :func:`choice_record`; ``dex preview`` records it in each of the top
grasps' plans), the program resolved to that grasp (for messages with carets) and a sentence
that says which grasp was chosen and how.
"""

from __future__ import annotations

from typing import Any

from msgspec import Struct

from dexlang.compiled.ir import Program
from dexlang.grasps.defaults import DEFAULT_CANDIDATES, DEFAULT_TOP
from dexlang.grasps.search import CandidateResult, SearchResult, search
from dexlang.kinematics import HandModel
from dexlang.plan import Plan

__all__ = ["Chosen", "choose_grasp", "choice_record", "choice_text"]


class Chosen(Struct):
    """The chosen grasp's plan, the program resolved to it, the whole search, and what to say."""

    plan: Plan
    program: Program
    search: SearchResult
    text: str


def choice_record(result: SearchResult, chosen: CandidateResult) -> dict[str, Any]:
    """What a plan records of the choice (``grasp_choice`` in ``dexlang.plan/1``, SI)."""
    assert chosen.planned is not None
    return {
        **result.job.space.describe(chosen.candidate),
        "rank": result.ranking.index(chosen) + 1,
        "task_margin": chosen.planned.margin,
        "binding": chosen.planned.binding,
        "candidates": result.settings["candidates"],
        "evaluated": len(result.candidates),
        "planned": sum(r.planned is not None for r in result.candidates),
        "seed": result.settings["seed"],
        "method": result.settings["method"],
    }


def choice_text(result: SearchResult, chosen: CandidateResult) -> str:
    """``grasp chosen: tripod: f1 side(..), ..: task margin 2.65 N, the best of ...``."""
    assert chosen.planned is not None
    margin = chosen.planned.margin
    how = (
        f"task margin {margin:.4g} N"
        if margin is not None
        else f"no candidate carries the task ({chosen.status})"
    )
    planned = sum(r.planned is not None for r in result.candidates)
    return (
        f"grasp chosen: {chosen.text or 'as written'}: {how}, the best of {result.settings['candidates']} "
        f"candidates ({len(result.candidates)} evaluated, {planned} planned in full; "
        f"'dex grasps {result.job.program.file}' ranks them)"
    )


def choose_grasp(
    program: Program,
    method: str = "lp",
    *,
    candidates: int = DEFAULT_CANDIDATES,
    seed: int = 0,
    top: int = DEFAULT_TOP,
    hand_model: HandModel | None = None,
    options: dict[str, Any] | None = None,
) -> Chosen:
    """Search the grasp of ``program`` and return the best one's plan (see the module's doc)."""
    result = search(
        program,
        candidates=candidates,
        seed=seed,
        top=top,
        method=method,
        options=options,
        hand_model=hand_model,
    )
    best = result.best
    assert best is not None and best.planned is not None  # the reference is always planned
    plan = best.planned.plan
    plan.grasp_choice = choice_record(result, best)
    return Chosen(plan, result.job.space.resolve(best.candidate), result, choice_text(result, best))

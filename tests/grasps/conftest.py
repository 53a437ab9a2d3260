"""Fixtures of the grasp planner's tests: one search of programs/peg_grasp_choice.dex, the
hand-picked tripod's plan of programs/peg_in_hole.dex, and the preview tests' browser.

``grasps_testlib.py`` beside this file (put on ``sys.path`` here) holds the helpers.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from grasps_testlib import CHOICE, PEG, open_browser

from dexlang.compiler import compile_file
from dexlang.runtime import plan_program


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """The preview tests' headless Chromium, for one module at a time (see ``open_browser``)."""
    yield from open_browser()


@pytest.fixture(scope="session")
def tripod_plan() -> Any:
    """The plan of programs/peg_in_hole.dex: its contacts picked by hand (90, 210, 330 deg, 5 mm)."""
    plan = plan_program(compile_file(PEG))
    assert plan.ok
    return plan


@pytest.fixture(scope="session")
def choice_search() -> Any:
    """The grasp search of programs/peg_grasp_choice.dex: 48 candidates, seed 0, top 3."""
    from dexlang.grasps.search import search

    return search(compile_file(CHOICE), candidates=48, seed=0, top=3)

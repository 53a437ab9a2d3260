"""Fixtures of the preview tests: the real plan of programs/peg_in_hole.dex and a browser."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
PEG = ROOT / "programs" / "peg_in_hole.dex"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_FLAGS = [
    "--no-sandbox",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


@pytest.fixture(scope="session")
def peg_plan() -> tuple[Any, Any, Any]:
    """``(Plan, Program, HandModel)`` of the real sec. 7 task, planned once."""
    from dexlang.preview.cli import plan_for_preview

    return plan_for_preview(PEG, "lp")


@pytest.fixture(scope="session")
def peg_json(peg_plan: tuple[Any, Any, Any]) -> dict[str, Any]:
    """The JSON form of ``peg_plan``'s plan: what the plan file says, to check the preview by."""
    from dexlang.plan import plan_to_json

    return plan_to_json(peg_plan[0])


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    """Debian's headless Chromium through Playwright (skipped when absent, unless CI requires it)."""
    if not CHROMIUM.exists():
        if os.environ.get("DEXLANG_REQUIRE_BROWSER") == "1":
            pytest.fail("/usr/bin/chromium is required (DEXLANG_REQUIRE_BROWSER=1)")
        pytest.skip("Debian's chromium is not installed")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_FLAGS)
        try:
            yield chromium
        finally:
            chromium.close()


@pytest.fixture(scope="module")
def preview(peg_plan: tuple[Any, Any, Any]) -> Iterator[Any]:
    """A preview server of ``peg_plan`` on loopback (a free port), one per test module."""
    from dexlang.preview.server import start_preview

    plan, program, hand = peg_plan
    running = start_preview(plan, program, hand, port=0)
    yield running
    running.stop()

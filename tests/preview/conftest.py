"""Fixtures of the preview tests: the real plan of programs/peg_in_hole.dex and a browser."""

from __future__ import annotations

import os
import socket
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
def peg_plan() -> tuple[dict[str, Any], Any, Any]:
    """``(plan JSON, Program, HandModel)`` of the real sec. 7 task, planned once."""
    from dexlang.preview.cli import plan_for_preview

    return plan_for_preview(PEG, "lp")


def free_port() -> int:
    """A TCP port that is free on 127.0.0.1 right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@pytest.fixture()
def port() -> int:
    """A free loopback port."""
    return free_port()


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

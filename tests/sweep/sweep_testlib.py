"""Helpers of the sweep tests: the test program, ``dex`` as a subprocess, journal rows, and a
point planned in this process through the public API.

Imported by the tests as ``sweep_testlib`` (``conftest.py`` puts this folder on ``sys.path``;
the unique name keeps it apart from other folders' helpers)."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
QUICK = HERE / "programs" / "quick_insert.dex"


def dex(*args: str, cwd: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """``dex ARGS`` in a subprocess."""
    return subprocess.run(
        [sys.executable, "-m", "dexlang", *args], capture_output=True, text=True, cwd=cwd, timeout=timeout
    )


def dex_popen(*args: str, cwd: Path | None = None) -> subprocess.Popen[str]:
    """``dex ARGS`` started in a subprocess."""
    return subprocess.Popen(
        [sys.executable, "-m", "dexlang", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd,
    )


def journal_rows(path: Path) -> list[dict[str, Any]]:
    """The complete rows of a JSON Lines journal."""
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines(keepends=True) if line.endswith("\n")]


def wait_for_rows(path: Path, count: int, process: subprocess.Popen[str], timeout: float = 60) -> int:
    """Wait until the journal has ``count`` rows (the process still running); returns them."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        rows = len(journal_rows(path))
        if rows >= count:
            return rows
        assert process.poll() is None, process.communicate()
        time.sleep(0.05)
    raise AssertionError(f"{path} did not reach {count} rows in {timeout} s")


def expected_plan(err_x: float, err_phi: float, **consts: str) -> dict[str, Any]:
    """The plan of quick_insert.dex at one point, from the public API: the values written
    into the source text (``err_x`` m and ``err_phi`` rad exactly; ``consts`` as source text,
    e.g. ``hole_mu="0.6"``), compiled and planned in this process."""
    from dexlang.compiler import compile_source
    from dexlang.plan import plan_to_json
    from dexlang.runtime import plan_program

    text = QUICK.read_text()
    values = {"err_x": f"{err_x!r} m", "err_phi": f"{err_phi!r} rad", **consts}
    for name, value in values.items():
        head = f"\nconst {name} = "
        start = text.index(head) + len(head)
        line_end = text.index("\n", start)
        comment = text.find("//", start, line_end)
        end = comment if comment >= 0 else line_end
        text = text[:start] + f"{value} " + text[end:]
    return plan_to_json(plan_program(compile_source(text, str(QUICK), QUICK.parent)))

"""The progress bar of ``dex run`` (dexlang.runtime.progress) on a real pseudo-terminal: drawn for
every force method once a plan outlasts the delay, never for a quicker plan, never off a
terminal; and end to end through ``dex run`` under pexpect."""

import io
import os
import re
import sys
import threading
from pathlib import Path

import pexpect
import pytest

from dexlang.compiler import compile_file
from dexlang.forces.methods import method_names
from dexlang.runtime import plan_program
from dexlang.runtime.progress import DELAY, PlanProgress

ROOT = Path(__file__).resolve().parents[2]
TABLE = Path(__file__).parent / "programs" / "guarded_table.dex"
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def planned_on_a_terminal(method: str, delay: float, max_steps: int) -> str:
    """Plan ``TABLE`` with the bar on a fresh pseudo-terminal; what the terminal received."""
    program = compile_file(TABLE)
    total = sum(len(m.trajectory.times) for m in program.moves)
    master, slave = os.openpty()
    received: list[bytes] = []

    def drain() -> None:
        while True:
            try:
                chunk = os.read(master, 65536)
            except OSError:  # the terminal was closed
                return
            if not chunk:
                return
            received.append(chunk)

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    with os.fdopen(slave, "w", encoding="utf-8") as terminal:
        assert terminal.isatty()
        with PlanProgress(total, method, file=terminal, delay=delay) as on_step:
            plan_program(program, method, on_step, max_steps=max_steps)
        terminal.flush()
    reader.join(timeout=10)
    os.close(master)
    return ANSI.sub("", b"".join(received).decode("utf-8", "replace"))  # without the colours


@pytest.mark.parametrize("method", method_names())
def test_every_method_gets_a_bar(method):
    shown = planned_on_a_terminal(method, delay=0.0, max_steps=6)
    assert f"planning ({method})" in shown and "/101 steps" in shown and "remaining" in shown


def test_a_plan_quicker_than_the_delay_draws_nothing():
    assert DELAY == 1.0
    assert planned_on_a_terminal("lp", delay=60.0, max_steps=3) == ""


def test_no_bar_off_a_terminal():
    program = compile_file(TABLE)
    log = io.StringIO()
    with PlanProgress(101, "lp", file=log, delay=0.0) as on_step:
        plan_program(program, "lp", on_step, max_steps=6)
    assert log.getvalue() == ""


@pytest.mark.slow
def test_dex_run_shows_the_bar_on_a_terminal_then_the_table():
    """The slow 'planning' method (sec. 5) takes seconds on the table program: the bar shows
    while it plans, and is gone when the table is printed."""
    child = pexpect.spawn(
        sys.executable,
        ["-m", "dexlang", "run", str(TABLE), "--method", "planning"],
        cwd=str(ROOT),
        encoding="utf-8",
        timeout=300,
        dimensions=(40, 120),
    )
    child.expect_exact("planning (planning)")
    child.expect(r"/101\S* steps")
    child.expect_exact("method planning, lambda basis pairwise-squeeze: ok")
    rest = child.read()
    child.close()
    assert child.exitstatus == 0
    assert "guard 'object.fz > 300 mN' fired" in rest and "planning (planning)" not in rest

"""The REPL never ends in a traceback: a deep expression gets the positioned diagnostic a file
gets, typed, piped or loaded; pasting many definitions stays as fast as the first (issue 10)."""

from __future__ import annotations

import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

import pexpect
import pytest

from dexlang.repl.core import ReplCore

ROOT = Path(__file__).resolve().parents[2]
DEEP = "const x = " + "(" * 600 + "1" + ")" * 600
TOO_DEEP = "<repl>:1:75: error: brackets and blocks nest more than 64 deep here"


def test_a_deep_expression_is_a_diagnostic_and_the_session_goes_on(tmp_path: Path) -> None:
    core = ReplCore(tmp_path)
    out = core.feed_line(DEEP)
    assert out.splitlines()[0] == TOO_DEEP
    assert (
        out.splitlines()[3]
        == "hint: name inner values with 'const', or move inner blocks into tasks of their own"
    )
    assert core.feed_line("const y = " + "-" * 600 + "2 mm") == "defined constant y"
    statements = core.feed_line("repeat 1 { " * 100 + "}" * 100)
    assert (
        statements.splitlines()[0] == "<repl>:3:714: error: brackets and blocks nest more than 64 deep here"
    )


@pytest.mark.slow
def test_piped_and_loaded_deep_expressions_exit_0(tmp_path: Path) -> None:
    """Piped in or :loaded, a 600-level expression exited the REPL with status 3."""
    (tmp_path / "deep.dex").write_text(DEEP + "\n")
    done = subprocess.run(
        [sys.executable, "-m", "dexlang", "repl"],
        input=f"{DEEP}\n:load deep.dex\nconst ok = 1 mm\n:quit\n",
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=dict(os.environ, DEXLANG_HISTORY=str(tmp_path / "history")),
        timeout=60,
    )
    assert done.returncode == 0 and "Traceback" not in done.stdout + done.stderr, done.stderr
    lines = done.stdout.splitlines()
    assert [lines[0], lines[4], lines[-1]] == [
        TOO_DEEP,
        TOO_DEEP.replace("<repl>", "deep.dex"),
        "defined constant ok",
    ]


@pytest.mark.slow
def test_a_deep_expression_typed_at_the_terminal(tmp_path: Path) -> None:
    """Typed at the terminal it printed a Python traceback."""
    env = dict(os.environ, DEXLANG_HISTORY=str(tmp_path / "history"), TERM="xterm", PROMPT_TOOLKIT_NO_CPR="1")
    child = pexpect.spawn(
        sys.executable, ["-m", "dexlang", "repl"], env=env, cwd=str(tmp_path), encoding="utf-8", timeout=60
    )
    try:
        child.expect("dex>")
        child.send(DEEP + "\r")
        child.expect("nest more than 64 deep here")
        child.expect("dex>")
        child.send("const fine = 2 mm\r")
        child.expect("defined constant fine")
        child.send(":quit\r")
        child.expect(pexpect.EOF)
    finally:
        child.close()
    assert child.exitstatus == 0
    assert "Traceback" not in re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", child.before or "")


@pytest.mark.slow
def test_pasting_many_definitions_costs_the_same_per_line(tmp_path: Path) -> None:
    """4,000 pasted definitions slowed from 4 ms to 23 ms a line; the work no longer grows."""
    core = ReplCore(tmp_path)
    core.feed_line("use hands.karlsruhe")
    core.feed_line("object peg { cylinder radius 9 mm length 120 mm mass 50 g at (0, 0, -160) mm }")
    core.feed_line("grasp g { contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N }")
    costs = []
    for i in range(1500):
        line = (
            f"const c{i} = {i} mm + 1 mm"
            if i % 2
            else f"task t{i}(d: mm) {{ grasp g; FREE_MOVE translate (0, 0, -d) over 1 s force weight }}"
        )
        start = time.perf_counter()
        assert core.feed_line(line).startswith("defined")
        costs.append(time.perf_counter() - start)
    early, late = statistics.median(costs[10:210]), statistics.median(costs[-200:])
    assert late < 2.5 * early, (early, late)

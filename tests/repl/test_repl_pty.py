"""End to end: the real ``dex repl`` through a pseudo-terminal (pexpect), prompt_toolkit and all.

Two runs share one history file: the first types with tab completion, corrects a typo with
Backspace, enters a multi-line block and quits; the second recalls an entry of the first with
the Up arrow, loads the peg-in-hole program and runs moves (one of them typed over two lines).
Typed keys go in small writes, waiting for the echo; after Tab the
test pauses, as a completion runs asynchronously in prompt_toolkit and keys that arrive too
early cancel it.  Completion is checked by its effect (the completed command or import works):
prompt_toolkit redraws only the changed part of the line.
"""

from __future__ import annotations

import os
import re
import sys
import time
from pathlib import Path

import pexpect
import pytest

pytestmark = pytest.mark.slow


ROOT = Path(__file__).resolve().parents[2]
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]|\x1b[=>]|\r")
UP = "\x1b[A"
BACKSPACE = "\x7f"


def _spawn(history: Path, log: Path) -> pexpect.spawn:
    env = dict(os.environ, DEXLANG_HISTORY=str(history), TERM="xterm", PROMPT_TOOLKIT_NO_CPR="1")
    child = pexpect.spawn(
        sys.executable,
        ["-m", "dexlang", "repl"],
        env=env,
        cwd=str(ROOT),
        encoding="utf-8",
        timeout=30,
        dimensions=(40, 140),
    )
    child.logfile_read = log.open("a", encoding="utf-8")
    child.expect("dex>")
    return child


def _complete(child: pexpect.spawn, text: str) -> None:
    """Type ``text`` and press Tab; give the (asynchronous) completion time to apply."""
    child.send(text)
    child.expect(re.escape(text[-3:]))
    child.send("\t")
    time.sleep(0.6)


def _plain(text: str) -> str:
    return ANSI.sub("", text)


def _quit(child: pexpect.spawn) -> None:
    child.send(":quit\r")
    child.expect(pexpect.EOF)
    child.close()
    assert child.exitstatus == 0


@pytest.mark.slow
def test_dex_repl_in_a_terminal(tmp_path: Path) -> None:
    history, log = tmp_path / "history", tmp_path / "pty.log"
    child = _spawn(history, log)
    try:
        _complete(child, "use hands.karl")
        child.send("\r")
        child.expect("defined hand karlsruhe")  # completed to hands.karlsruhe

        _complete(child, ":sh")
        child.send(" karlsruhe\r")
        child.expect("finger f3")  # completed to :show

        child.send("const r = 9 mmX")
        child.expect("mmX")
        child.send(BACKSPACE + "\r")
        child.expect("defined constant r")

        child.send("object peg {\r")
        child.expect(r"\.\.\.")
        child.send("  cylinder radius r length 120 mm mass 50 g\r")
        child.send("  at (0, 0, -160) mm\r")
        child.send("}\r")
        child.expect("defined object peg")

        child.send("const z = 2 * r\r")
        child.expect("defined constant z")
        child.send("const bad = r + 1 s\r")
        child.expect(r"\^\^\^")
        _quit(child)
    finally:
        child.close(force=True)
    transcript = _plain(log.read_text(encoding="utf-8"))
    assert "error: cannot add a length (mm) and a time (s)" in transcript
    assert "object peg {" in history.read_text(encoding="utf-8")

    again = _spawn(history, log)
    try:
        again.send(UP)
        again.expect(":quit")
        for _ in range(2):  # past 'const bad = ...' to 'const z = 2 * r'
            time.sleep(0.3)
            again.send(UP)
        time.sleep(0.3)
        again.send("\r")
        again.expect("unknown name 'r'")  # the history came back, the session did not

        again.send(":load programs/peg_in_hole.dex\r")
        again.expect("task main")
        again.send("grasp tripod\r")
        again.expect("no moves")
        again.send("approach(5 mm)\r")
        again.expect(r"0\s+FREE_MOVE")
        again.send("FREE_MOVE translate (0, 0, -2) mm in hand over 0.5 s step 50 ms\r")
        again.expect(r"\.\.\.")  # the move needs its force spec: the entry continues
        again.send("  force weight\r")
        again.expect(r"1\s+FREE_MOVE")
        _quit(again)
    finally:
        again.close(force=True)


#: A long move (100,001 steps, tens of seconds to plan): time to see its progress and stop it.
LONG_MOVE = "FREE_MOVE translate (0, 0, -5) mm in hand over 1000 s step 10 ms force weight"


@pytest.mark.slow
def test_ctrl_c_stops_the_plan_and_keeps_the_session_and_ctrl_d_leaves(tmp_path: Path) -> None:
    history, log = tmp_path / "history", tmp_path / "pty.log"
    child = _spawn(history, log)
    try:
        _complete(child, ":load programs/peg_in")  # line 1: a path completed by Tab
        child.send("\r")
        child.expect("loaded programs/peg_in_hole.dex")
        child.send("grasp tripod\r")  # line 2
        child.expect("no moves")
        child.send(LONG_MOVE + "\r")  # line 3
        child.expect(
            r"planning move 0.* [1-9]\d*/100001\S* steps\S* \S*0:00:\d\d.* \(Ctrl-C stops it\)"
        )  # the bar
        started = time.monotonic()
        child.send("\x03")
        child.expect(r"interrupted: the entry was stopped at move 0 \(FREE_MOVE, line 3\), step \d+")
        child.expect("nothing of it is kept, and the session is as it was before it")
        assert time.monotonic() - started < 10
        child.expect("dex>")
        child.send("approach(5 mm)\r")  # the definitions and the grasp are still there
        child.expect(r"\n0 +FREE_MOVE +66 ")  # move 0 again: nothing of the stopped entry was kept
        child.expect("dex>")
        child.send("task t() {\r")
        child.expect(r"\.\.\.")
        child.send("\x03")  # while typing: the entry is dropped
        child.expect("dex>")
        child.send(":list\r")
        child.expect(r"task +main")
        child.expect("1 move\\(s\\) run in this session")
        child.expect("dex>")
        child.send("\x04")  # Ctrl-D: leaves at once
        child.expect(pexpect.EOF)
        child.close()
        assert child.exitstatus == 0
    finally:
        child.close(force=True)
    transcript = _plain(log.read_text(encoding="utf-8"))
    after_ctrl_d = transcript.rsplit("1 move(s) run in this session", 1)[1]
    assert "?" not in after_ctrl_d and "Traceback" not in transcript
    assert "task t" not in history.read_text(encoding="utf-8").split(":list")[-1]


def test_piped_input_shows_no_progress(tmp_path: Path) -> None:
    """Nothing but the results on a pipe, however long the plan (touch() plans for over a second)."""
    import subprocess

    done = subprocess.run(
        [sys.executable, "-m", "dexlang", "repl"],
        input=":load programs/peg_in_hole.dex\ngrasp tripod\napproach(10 mm)\ntouch()\n",
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=dict(os.environ, DEXLANG_HISTORY=str(tmp_path / "history")),
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr == "" and "\x1b" not in done.stdout and "Ctrl-C" not in done.stdout
    assert "+1.306 s  guard 'object.fz > 200 mN' fired" in done.stdout

"""The REPL front end without a terminal: the plain loop, the history path, the Enter key."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from dexlang.repl.core import ReplCore
from dexlang.repl.frontend import HISTORY_ENV, history_path, run_plain

from .repl_testlib import table_rows

ROOT = Path(__file__).resolve().parents[2]


def test_history_lives_in_home_unless_overridden(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv(HISTORY_ENV, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    assert history_path() == tmp_path / ".dexlang_history"
    monkeypatch.setenv(HISTORY_ENV, str(tmp_path / "h" / "hist"))
    assert history_path() == tmp_path / "h" / "hist"


def test_plain_loop_runs_a_script_until_quit() -> None:
    script = (
        "use hands.karlsruhe\nconst r = 9 mm\nobject peg {\n  sphere radius r\n  mass 1 g at (0, 0, 0) mm\n}\n"
        ":list\n:quit\nconst never = 1\n"
    )
    out = io.StringIO()
    core = ReplCore(ROOT)
    assert run_plain(core, io.StringIO(script), out, prompts=False) == 0
    assert out.getvalue() == (
        "defined hand karlsruhe\n"
        "defined constant r\n"
        "defined object peg\n"
        "  constant  r\n  hand      karlsruhe\n  object    peg\n"
    )
    assert "never" not in core.session.kinds()


def test_plain_loop_with_prompts_and_an_unclosed_entry_at_eof() -> None:
    out = io.StringIO()
    run_plain(ReplCore(ROOT), io.StringIO("const a = 1\ntask t() {\n"), out, prompts=True)
    text = out.getvalue()
    assert text.startswith("dex> defined constant a\ndex> ... <repl>:2:11: error: unexpected end of file")
    assert text.endswith("hint: the '{' opened at line 2, column 10 is never closed\n")


def test_enter_submits_only_complete_entries() -> None:
    core = ReplCore(ROOT)
    assert core.entry_is_complete("const a = 1")
    assert not core.entry_is_complete("task t() {\n  grasp g")
    assert core.entry_is_complete("task t() {\n}")
    assert core.entry_is_complete(":show peg")


@pytest.mark.slow
def test_dex_repl_reads_a_pipe_and_places_errors_at_its_lines(tmp_path: Path) -> None:
    env = dict(os.environ, **{HISTORY_ENV: str(tmp_path / "hist")})
    done = subprocess.run(
        [sys.executable, "-m", "dexlang", "repl"],
        input="const a = 2 mm\nconst b = a + 1 s\n:quit\n",
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout == (
        "defined constant a\n"
        "<repl>:2:11: error: cannot add a length (mm) and a time (s)\n"
        "    const b = a + 1 s\n"
        "              ^^^^^^^\n"
    )


def test_importing_the_cli_modules_loads_no_heavy_front_end() -> None:
    code = (
        "import sys, dexlang.cli, dexlang.repl.cli, dexlang.preview.cli, dexlang.preview, dexlang.repl\n"
        "heavy = [m for m in ('viser', 'prompt_toolkit', 'trimesh', 'playwright') if m in sys.modules]\n"
        "print(heavy)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


@pytest.mark.slow
def test_files_on_the_command_line_are_not_lines_of_the_session(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "dexlang", "repl", "programs/peg_in_hole.dex"],
        input="const b = peg_radius + 1 s\n",
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=dict(os.environ, **{HISTORY_ENV: str(tmp_path / "hist")}),
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[0] == "loaded programs/peg_in_hole.dex"
    assert done.stdout.splitlines()[-3:] == [
        "<repl>:1:11: error: cannot add a length (mm) and a time (s)",
        "    const b = peg_radius + 1 s",
        "              ^^^^^^^^^^^^^^^^",
    ]


@pytest.mark.slow
def test_ctrl_c_on_a_piped_session_stops_the_plan_and_the_script_goes_on(tmp_path: Path) -> None:
    """SIGINT (Ctrl-C at the terminal the pipe was started from) during a long plan."""
    import signal
    import time

    child = subprocess.Popen(
        [sys.executable, "-m", "dexlang", "repl"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env=dict(os.environ, **{HISTORY_ENV: str(tmp_path / "hist")}),
    )
    assert child.stdin is not None and child.stdout is not None
    child.stdin.write(":load programs/peg_in_hole.dex\ngrasp tripod\n")
    # 100,001 steps: still planning when Ctrl-C comes 3 s later, however fast the machine
    child.stdin.write("FREE_MOVE translate (0, 0, -5) mm in hand over 1000 s step 10 ms force weight\n")
    child.stdin.flush()
    for _ in range(4):  # loaded, defined, has run, ok (no moves): the long move is planning now
        child.stdout.readline()
    time.sleep(3)
    child.send_signal(signal.SIGINT)
    child.stdin.write("approach(5 mm)\n:quit\n")
    child.stdin.close()
    assert child.wait(timeout=120) == 0
    out, err = child.stdout.read(), child.stderr.read() if child.stderr else ""
    assert "Traceback" not in err, err
    lines = out.splitlines()
    assert lines[0].startswith("interrupted: the entry was stopped at move 0 (FREE_MOVE, line 3), step ")
    assert table_rows(out)[0][:3] == ["0", "FREE_MOVE", "66"]  # move 0: nothing of the stopped entry kept

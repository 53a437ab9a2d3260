"""Issue 10's concrete cases through the real command line: never an internal error (exit 3)
or a traceback, always exit status 0, 1 or 2 with a positioned diagnostic, in bounded time."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow


ROOT = Path(__file__).resolve().parents[2]
BASE = (
    "use hands.karlsruhe\nobject peg { cylinder radius 9 mm length 120 mm mass 50 g at (0, 0, -160) mm }\n"
    "environment { hole h1 at (0, 0, -260) mm diameter 18.2 mm depth 40 mm stiffness 50 N/mm mu 0.15 }\n"
    "grasp g {\n  contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N\n"
    "  contact f2 on side(210 deg, 0 mm) model PF mu 0.4 fmax 5 N\n"
    "  contact f3 on side(330 deg, 0 mm) model PF mu 0.4 fmax 5 N\n}\n"
)
MOVE = "FREE_MOVE translate (0, 0, -1) mm over 0.05 s force weight"


def program(body: str, extra: str = "") -> str:
    return BASE + extra + f"task main() {{ grasp g\n{body}\n}}\nrun main()\n"


def dex(*args: str, cwd: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    done = subprocess.run(
        [sys.executable, "-m", "dexlang", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
        env={**os.environ, **(env or {})},
    )
    assert "Traceback" not in done.stderr and "internal error" not in done.stderr, done.stderr
    assert done.returncode in (0, 1, 2), done.stderr
    return done


def write(tmp_path: Path, text: str, name: str = "p.dex") -> str:
    (tmp_path / name).write_text(text, encoding="utf-8")
    return name


DEEP = {
    "490 nested parentheses": "const x = " + "(" * 490 + "1" + ")" * 490 + "\n",
    "400 nested lists": "const x = " + "[" * 400 + "1" + "]" * 400 + "\n",
    "243 nested repeats": program("repeat 1 {" * 243 + "}" * 243),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(DEEP))
def test_deep_nesting_is_a_positioned_error(tmp_path: Path, name: str) -> None:
    done = dex("check", write(tmp_path, DEEP[name]), cwd=tmp_path)
    assert done.returncode == 1
    assert "error: brackets and blocks nest more than 64 deep here" in done.stderr.splitlines()[0]


def test_long_flat_sums_and_sign_chains_just_work(tmp_path: Path) -> None:
    text = "const s = " + " + ".join(["1"] * 500) + "\nconst m = " + "-" * 492 + "1\n"
    assert dex("check", write(tmp_path, text), cwd=tmp_path).returncode == 0


@pytest.mark.slow
def test_a_chain_of_326_task_calls_is_one_error(tmp_path: Path) -> None:
    tasks = "".join(f"task t{i}() {{ t{i + 1}() }}\n" for i in range(326)) + f"task t326() {{ {MOVE} }}\n"
    done = dex("check", write(tmp_path, program("t0()", tasks)), cwd=tmp_path)
    assert done.returncode == 1
    assert "error: task calls nest more than 64 deep through this call" in done.stderr
    assert done.stderr.count("error:") == 1


@pytest.mark.slow
def test_a_move_shorter_than_its_default_step_compiles(tmp_path: Path) -> None:
    body = "FREE_MOVE translate (0,0,-1) mm over 5 ms force weight"
    done = dex("compile", write(tmp_path, program(body)), cwd=tmp_path)
    assert done.returncode == 0 and "1 steps" in done.stdout


def test_a_tiny_speed_is_refused_at_check(tmp_path: Path) -> None:
    body = "FREE_MOVE rotate 10 deg about (0, 0, 1) at 1e-320 deg/s force weight"
    done = dex("compile", write(tmp_path, program(body)), cwd=tmp_path)
    assert done.returncode == 1 and "error: the speed is too small to be used" in done.stderr


@pytest.mark.slow
@pytest.mark.parametrize("body", ["repeat 1000000000 { }", "repeat 1000000000 { grasp g }"])
@pytest.mark.parametrize("command", ["check", "compile", "run"])
def test_huge_repeats_end_at_check(tmp_path: Path, body: str, command: str) -> None:
    start = time.perf_counter()
    done = dex(command, write(tmp_path, program(body)), cwd=tmp_path)
    assert done.returncode == 1 and "this repeat makes 1,000,000,000 repeat iterations" in done.stderr
    assert time.perf_counter() - start < 60


def test_huge_spectrum_runs_end_at_check(tmp_path: Path) -> None:
    body = (
        "COMPLIANT_MOVE translate (0, 0, -1) mm over 1 s force spectrum(h1, x [-1, 1] mm, runs 1000000000)\n"
        " stiffness lateral 1 N/mm angular 100 N*mm/rad"
    )
    done = dex("check", write(tmp_path, program(body)), cwd=tmp_path)
    assert (
        done.returncode == 1
        and "a spectrum may ask for 10,000 simulator runs, not 1,000,000,000" in done.stderr
    )


def _urdf_chain(n: int, origin: str = "0 0 -0.01", kind: str = "revolute", lower: str = "-1") -> str:
    links = "".join(f'<link name="l{i}"/>' for i in range(n))
    joints = "".join(
        f'<joint name="j{i}" type="{kind}"><parent link="{"palm" if i == 0 else f"l{i - 1}"}"/>'
        f'<child link="l{i}"/><origin xyz="{origin}"/>'
        f'<limit lower="{lower}" upper="1" effort="1" velocity="1"/></joint>'
        for i in range(n)
    )
    return f'<robot name="r"><link name="palm"/>{links}{joints}</robot>'


FILE_CARET = "                     ^^^^^^^^"  # under "h.urdf"
FINGER_CARET = " " * 51 + "^^^^"  # under "l1"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("urdf", "message", "caret"),
    [
        (_urdf_chain(4000), "it has more than 256 links", FILE_CARET),
        (_urdf_chain(1000), "it has more than 256 links", FILE_CARET),
        (
            _urdf_chain(2, origin="nan 0 0"),
            'line 1: <origin xyz="nan 0 0">: every number must be finite',
            FILE_CARET,
        ),
        (
            _urdf_chain(2, origin="1e400 0 0"),
            '<origin xyz="1e400 0 0">: every number must be finite',
            FILE_CARET,
        ),
        (_urdf_chain(2, lower="nan"), 'line 1: <limit lower="nan">: every number must be finite', FILE_CARET),
        (
            _urdf_chain(2, kind="fixed"),
            "finger 'f' has no joints: only fixed joints lead to link 'l1'",
            FINGER_CARET,
        ),
        (
            _urdf_chain(2, lower="1"),
            "joint 'j0' of finger 'f' has the limits [1, 1] (URDF line 1)",
            FINGER_CARET,
        ),
    ],
)
@pytest.mark.parametrize("command", ["check", "run"])
def test_bad_urdf_hands_end_at_check_with_a_caret(
    tmp_path: Path, urdf: str, message: str, caret: str, command: str
) -> None:
    """They crashed or exhausted memory inside Pinocchio, printed raw urdfdom errors in `run`,
    or failed in `run` without a place."""
    (tmp_path / "h.urdf").write_text(urdf)
    hand = 'hand h from urdf "h.urdf" { finger f tip_frame "l1" radius 5 mm }\n'
    done = dex(command, write(tmp_path, hand), cwd=tmp_path)
    lines = done.stderr.splitlines()
    assert done.returncode == 1 and message in lines[0] and lines[2] == caret
    assert "urdfdom" not in done.stderr and "model.cpp" not in done.stderr


@pytest.mark.slow
def test_paths_too_long_are_errors(tmp_path: Path) -> None:
    """They raised OSError ENAMETOOLONG."""
    done = dex("check", write(tmp_path, f'use "{"x" * 300}.dex"\n'), cwd=tmp_path)
    assert done.returncode == 1 and "a name in the path is too long" in done.stderr
    done = dex("check", "y" * 300 + ".dex", cwd=tmp_path)
    assert done.returncode == 2 and done.stderr.startswith("error: a name in the path is too long")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--json", ""], "error: --json needs a name"),
        (["--json", "/proc/version/plan.json"], "/proc/version is not a folder"),
        (["--json", "missing/plan.json"], "there is no folder missing"),
        (["--json", "."], "is a folder, not a file"),
        (["--plot", "existing.txt"], "error: --plot existing.txt: is a file, not a folder"),
        (["--plot", "/dev/null/figures"], "error: --plot /dev/null/figures: /dev/null is not a folder"),
    ],
)
def test_dex_run_checks_its_outputs_before_planning(tmp_path: Path, option: list[str], message: str) -> None:
    """These failed only after the whole plan had run (and hid its own error)."""
    (tmp_path / "existing.txt").write_text("x")
    done = dex("run", write(tmp_path, program(MOVE)), *option, cwd=tmp_path)
    assert done.returncode == 2 and message in done.stderr
    assert done.stdout == ""  # nothing was planned


def test_an_unwritable_json_target_is_a_usage_error_before_compiling(tmp_path: Path) -> None:
    """/proc/self is a folder nobody, root included, may create files in."""
    done = dex("compile", write(tmp_path, program(MOVE)), "--json", "/proc/self/c.json", cwd=tmp_path)
    assert (done.returncode, done.stdout) == (2, "")
    assert "error: --json /proc/self/c.json: the folder /proc/self is not writable" in done.stderr


@pytest.mark.slow
def test_dex_preview_checks_its_recording_before_planning(tmp_path: Path) -> None:
    (tmp_path / "out").mkdir()
    done = dex("preview", write(tmp_path, program(MOVE)), "--record", "out", cwd=tmp_path)
    assert done.returncode == 2 and "error: --record out: is a folder, not a file" in done.stderr


@pytest.mark.slow
def test_non_ascii_file_names_under_an_ascii_terminal(tmp_path: Path) -> None:
    """`ok: café.dex` raised UnicodeEncodeError under PYTHONIOENCODING=ascii."""
    env = {"PYTHONIOENCODING": "ascii"}
    done = dex("check", write(tmp_path, "const a = 1 mm\n", "café.dex"), cwd=tmp_path, env=env)
    assert (done.returncode, done.stdout) == (0, "ok: caf\\xe9.dex\n")
    done = dex("check", write(tmp_path, "const a = 1 mm + 1 s // é\n", "naïve.dex"), cwd=tmp_path, env=env)
    assert done.returncode == 1 and done.stderr.startswith("na\\xefve.dex:1:11: error: cannot add")


def test_a_form_feed_keeps_carets_on_their_line(tmp_path: Path) -> None:
    text = "const a = 1 mm\x0cconst b = 2 mm\nconst c = a + 1 s\n"
    done = dex("check", write(tmp_path, text), cwd=tmp_path)
    assert done.stderr.splitlines()[:3] == [
        "p.dex:2:11: error: cannot add a length (mm) and a time (s)",
        "    const c = a + 1 s",
        "              ^^^^^^^",
    ]


def test_use_of_the_process_environment_echoes_nothing(tmp_path: Path) -> None:
    done = dex(
        "check", write(tmp_path, 'use "/proc/self/environ"\n'), cwd=tmp_path, env={"CANARY_X": "c4n4ry"}
    )
    assert done.returncode == 1 and "only .dex files can be imported" in done.stderr
    assert "c4n4ry" not in done.stderr + done.stdout

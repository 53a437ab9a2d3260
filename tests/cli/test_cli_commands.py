"""The ``dex`` command line through a subprocess: output and exit statuses."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from dexlang.cli import REGISTRARS, build_parser, main
from dexlang.errors import UsageError

ROOT = Path(__file__).resolve().parents[2]
PEG = ROOT / "programs" / "peg_in_hole.dex"


def dex(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "dexlang", *args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


@pytest.mark.slow
def test_check_ok() -> None:
    result = dex("check", str(PEG), str(ROOT / "stdlib" / "hands" / "karlsruhe.dex"))
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == [f"ok: {PEG}", f"ok: {ROOT / 'stdlib' / 'hands' / 'karlsruhe.dex'}"]


def test_check_program_errors_exit_1(tmp_path: Path) -> None:
    bad = tmp_path / "bad.dex"
    bad.write_text("use hands.karlsruhe\nconst x = 5 mm + 2 s\nconst y = sin(3 mm)\n")
    good = tmp_path / "good.dex"
    good.write_text("const x = 5 mm\n")
    result = dex("check", "bad.dex", "good.dex", cwd=tmp_path)
    assert result.returncode == 1
    assert result.stdout == "ok: good.dex\n"
    assert result.stderr.splitlines() == [
        "bad.dex:2:11: error: cannot add a length (mm) and a time (s)",
        "    const x = 5 mm + 2 s",
        "              ^^^^^^^^^^",
        "bad.dex:3:11: error: sin() needs an angle (deg), got a length (mm)",
        "    const y = sin(3 mm)",
        "              ^^^^^^^^^",
    ]
    assert "Traceback" not in result.stderr


def test_syntax_error_exit_1_without_traceback(tmp_path: Path) -> None:
    (tmp_path / "s.dex").write_text("task main( {\n")
    result = dex("check", "s.dex", cwd=tmp_path)
    assert result.returncode == 1
    assert result.stderr.startswith("s.dex:1:12: error: unexpected '{'")
    assert "Traceback" not in result.stderr


@pytest.mark.slow
def test_usage_errors_exit_2(tmp_path: Path) -> None:
    missing = dex("check", "missing.dex", cwd=tmp_path)
    assert missing.returncode == 2
    assert missing.stderr.strip() == "error: no such file: missing.dex"
    assert dex().returncode == 2
    assert dex("frobnicate").returncode == 2
    assert dex("compile").returncode == 2


@pytest.mark.slow
def test_files_that_are_not_utf8_are_program_errors_at_the_first_bad_byte(tmp_path: Path) -> None:
    """Main file or import alike: exit status 1 and the place of the byte, its line drawn."""
    (tmp_path / "latin1.dex").write_bytes(b"const a = 1\nconst caf\xe9 = 1\n")
    expected = [
        "latin1.dex:2:10: error: this file is not UTF-8 text: byte 0xE9 cannot be decoded",
        "    const caf\ufffd = 1",
        "             ^",
        "hint: save it as UTF-8",
    ]
    result = dex("check", "latin1.dex", cwd=tmp_path)
    assert (result.returncode, result.stderr.splitlines()) == (1, expected)
    (tmp_path / "main.dex").write_text('use "latin1.dex"\n')
    result = dex("check", "main.dex", cwd=tmp_path)
    assert (result.returncode, result.stderr.splitlines()) == (1, expected)


@pytest.mark.slow
def test_compile_summary_and_json_file(tmp_path: Path) -> None:
    out = tmp_path / "peg.json"
    result = dex("compile", str(PEG), "--json", str(out))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].endswith(
        "hand karlsruhe (3 fingers), object peg (cylinder, 50 g), "
        "2 environment part(s), 1 grasp(s), 3 move(s)"
    )
    assert "FREE_MOVE" in lines[1] and "100 steps" in lines[1]
    assert "GUARDED_MOVE" in lines[2] and "until object.fz > 200 mN timeout 2 s" in lines[2]
    assert "COMPLIANT_MOVE" in lines[3] and "spectrum(hole1, 27 runs)" in lines[3]
    assert "into hole1" in lines[3]
    data = json.loads(out.read_text())
    assert data["format"] == "dexlang.compiled/1"
    assert len(data["moves"]) == 3


@pytest.mark.slow
def test_compile_json_to_stdout() -> None:
    result = dex("compile", str(PEG), "--json", "-")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert [m["kind"] for m in data["moves"]] == ["FREE_MOVE", "GUARDED_MOVE", "COMPLIANT_MOVE"]
    assert "COMPLIANT_MOVE" in result.stderr  # the summary goes to stderr then


@pytest.mark.slow
def test_compile_a_library_is_an_error(tmp_path: Path) -> None:
    (tmp_path / "lib.dex").write_text("const x = 1 mm\n")
    result = dex("compile", "lib.dex", cwd=tmp_path)
    assert result.returncode == 1
    assert "has no 'run'" in result.stderr


def test_main_in_process(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(PEG)]) == 0
    assert capsys.readouterr().out == f"ok: {PEG}\n"
    assert main(["--version"]) == 0


def test_subcommands_are_registered() -> None:
    parser = build_parser()
    choices = parser._subparsers._group_actions[0].choices
    assert {"check", "compile", "run", "repl", "preview"} <= set(choices)
    assert len(REGISTRARS) >= 2


def _outcome(parser: Any, argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[str, str]:
    """What parsing ``argv`` prints (help) or raises (a usage error), as text."""
    try:
        parser.parse_args(argv)
    except SystemExit:
        return "exit", capsys.readouterr().out
    except UsageError as err:
        return "usage error", str(err)
    return "parsed", ""


COMMAND_LINES = [
    ["check", "--help"],
    ["compile", "--help"],
    ["run", "--help"],
    ["run", "--method", "nope", "f.dex"],
    ["run", "f.dex", "--candidates", "0"],
    ["grasps", "--help"],
    ["sweep", "--help"],
    ["repl", "--help"],
    ["preview", "--help"],
    ["show", "hand", "--help"],
    ["show", "nope"],
    ["lsp", "--help"],
    ["check"],
]


@pytest.mark.parametrize("argv", COMMAND_LINES, ids=" ".join)
def test_the_parser_of_one_command_parses_as_the_whole_parser(
    argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    whole = _outcome(build_parser(), argv, capsys)
    alone = _outcome(build_parser(argv[0]), argv, capsys)
    assert alone == whole and whole[0] != "parsed"
    assert f"dex {argv[0]}" in whole[1]


def test_only_the_command_asked_for_is_built() -> None:
    def commands(parser: Any) -> set[str]:
        return set(parser._subparsers._group_actions[0].choices)

    assert commands(build_parser("check")) == {"check"}
    assert commands(build_parser("nope")) == commands(build_parser()) == commands(build_parser(None))

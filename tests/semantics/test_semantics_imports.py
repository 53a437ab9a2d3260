"""What ``use`` may read: ``.dex`` files only, never shown unless they are dex sources; paths
checked before the operating system sees them; sources bounded and UTF-8 (issue 10)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from dexlang.errors import SourceErrors
from dexlang.limits import MAX_SOURCE_SIZE
from dexlang.semantics import check_file


def check(tmp_path: Path, text: str) -> list[str]:
    """The rendered errors of ``main.dex`` holding ``text`` (paths shown relative to tmp_path)."""
    main = tmp_path / "main.dex"
    main.write_bytes(text.encode())
    cwd = Path.cwd()
    os.chdir(tmp_path)
    try:
        check_file(main)
    except SourceErrors as exc:
        return [e.render() for e in exc.errors]
    finally:
        os.chdir(cwd)
    return []


def test_only_dex_files_are_imported_and_nothing_of_others_is_shown(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("TOP-SECRET first line\n")
    assert check(tmp_path, 'use "notes.txt"\n') == [
        "main.dex:1:1: error: only .dex files can be imported, not 'notes.txt'\n"
        '    use "notes.txt"\n'
        "    ^^^^^^^^^^^^^^^\n"
        "hint: 'use' imports dexlang modules; a URDF hand is named in 'hand NAME from urdf \"FILE\"'"
    ]


def test_the_process_environment_is_never_echoed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """`use "/proc/self/environ"` printed the environment in the diagnostic."""
    monkeypatch.setenv("DEXLANG_CANARY", "canary-value-1234")
    (rendered,) = check(tmp_path, 'use "/proc/self/environ"\n')
    assert rendered.startswith(
        "main.dex:1:1: error: only .dex files can be imported, not '/proc/self/environ'"
    )
    assert "canary-value-1234" not in rendered


def test_a_dex_link_to_another_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "secret.cfg").write_text("password = hunter2\n")
    (tmp_path / "lib.dex").symlink_to(tmp_path / "secret.cfg")
    (rendered,) = check(tmp_path, 'use "lib.dex"\n')
    assert rendered.splitlines()[0] == (
        "main.dex:1:1: error: only .dex files can be imported, not 'lib.dex' (it leads to secret.cfg)"
    )
    assert "hunter2" not in rendered


@pytest.mark.parametrize(
    ("path", "problem"),
    [
        (
            "x" * 300 + ".dex",
            "a name in the path is too long (304 characters; at most 255 for each file or folder name)",
        ),
        ("d/" * 2100 + "x.dex", "the path is too long (4,205 characters; at most 4,096)"),
    ],
)
def test_paths_too_long_for_the_system_are_errors_at_the_use(tmp_path: Path, path: str, problem: str) -> None:
    """They raised OSError ENAMETOOLONG."""
    (rendered,) = check(tmp_path, f'use "{path}"\n')
    assert rendered.splitlines()[0] == f"main.dex:1:1: error: {problem}"


def test_a_stdlib_name_too_long_is_an_error(tmp_path: Path) -> None:
    (rendered,) = check(tmp_path, f"use hands.{'k' * 300}\n")
    assert "a name in the path is too long" in rendered.splitlines()[0]


def test_an_import_that_is_not_utf8_is_an_error_at_its_first_bad_byte(tmp_path: Path) -> None:
    (tmp_path / "lib.dex").write_bytes(b"// caf\xc3\xa9 is fine\nconst x\xff = 1\n")
    assert check(tmp_path, 'use "lib.dex"\n') == [
        "lib.dex:2:8: error: this file is not UTF-8 text: byte 0xFF cannot be decoded\n"
        "    const x\ufffd = 1\n"
        "           ^\n"
        "hint: save it as UTF-8"
    ]


def test_a_bom_starts_a_file_as_it_may(tmp_path: Path) -> None:
    (tmp_path / "lib.dex").write_bytes(b"\xef\xbb\xbfconst x = 1 mm\nconst y = x + 1 s\n")
    (rendered,) = check(tmp_path, 'use "lib.dex"\n')
    assert rendered.splitlines()[:3] == [
        "lib.dex:2:11: error: cannot add a length (mm) and a time (s)",
        "    const y = x + 1 s",
        "              ^^^^^^^",
    ]


def test_sources_too_large_are_refused_before_they_are_read(tmp_path: Path) -> None:
    with (tmp_path / "big.dex").open("wb") as big:
        big.truncate(MAX_SOURCE_SIZE + 1)  # sparse: nothing is written, and nothing must be read
    assert check(tmp_path, 'use "big.dex"\n') == [
        f"big.dex:1:1: error: this source is too large ({MAX_SOURCE_SIZE + 1:,} bytes; "
        f"at most {MAX_SOURCE_SIZE:,} are read)\n"
        "hint: split it into modules joined with 'use \"file.dex\"'"
    ]


def test_a_fifo_is_not_a_file_to_import(tmp_path: Path) -> None:
    """Reading a FIFO would block for ever."""
    os.mkfifo(tmp_path / "pipe.dex")
    (rendered,) = check(tmp_path, 'use "pipe.dex"\n')
    assert rendered.splitlines()[0] == "main.dex:1:1: error: no file 'pipe.dex' (looked for pipe.dex)"


def test_a_nul_character_in_a_path_is_an_error(tmp_path: Path) -> None:
    """A NUL in `use` or `from urdf` raised ValueError (found by the fuzz test)."""
    (rendered,) = check(tmp_path, 'use "a\x00b.dex"\n')
    assert rendered.splitlines()[0] == "main.dex:1:1: error: a path cannot hold a NUL character"
    (rendered,) = check(tmp_path, 'hand h from urdf "h\x00.urdf" { finger f tip_frame "t" radius 5 mm }\n')
    assert rendered.splitlines()[0] == "main.dex:1:18: error: a path cannot hold a NUL character"

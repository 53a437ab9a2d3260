"""Paths that users give: on the command line (inputs and outputs) and in programs (``use``,
``from urdf``).

Every path is checked against :data:`~dexlang.limits.MAX_PATH_LENGTH` and
:data:`~dexlang.limits.MAX_NAME_LENGTH`, and for a NUL character, before the operating system
sees it (which would fail with ``ENAMETOOLONG``, or Python with ``ValueError``).  Output
paths (``--json``, ``--plot``, ``--record``) are checked before any planning, as usage
errors, so that a long plan is never computed only to find that its result cannot be written:
an empty name, a folder where a file is wanted (or the reverse), a missing or unwritable
folder, or a special file other than a terminal-like device such as ``/dev/null`` is refused.
Writability is tried, not read from permission bits: an existing file is opened to append
(its content unchanged), a folder gets a temporary file.
"""

from __future__ import annotations

import stat
import tempfile
from pathlib import Path

from dexlang.errors import UsageError
from dexlang.limits import MAX_NAME_LENGTH, MAX_PATH_LENGTH

__all__ = ["path_problem", "input_file", "output_file", "output_folder"]


def path_problem(path: str) -> str | None:
    """Why ``path`` cannot name a file (too long, or holding a NUL character), or None."""
    if "\0" in path:
        return "a path cannot hold a NUL character"
    if len(path) > MAX_PATH_LENGTH:
        return f"the path is too long ({len(path):,} characters; at most {MAX_PATH_LENGTH:,})"
    longest = max(Path(path).parts, key=len, default="")
    if len(longest) > MAX_NAME_LENGTH:
        return (
            f"a name in the path is too long ({len(longest):,} characters; at most {MAX_NAME_LENGTH} "
            "for each file or folder name)"
        )
    return None


def input_file(name: str) -> Path:
    """A command-line input file, which must exist; :class:`UsageError` otherwise."""
    problem = path_problem(name)
    if problem is not None:
        raise UsageError(f"{problem}: {name[:80]}...")
    path = Path(name)
    try:
        if path.is_file():
            return path
    except OSError as exc:
        raise UsageError(f"cannot read {name}: {exc.strerror}") from None
    raise UsageError(f"no such file: {name}" if not path.exists() else f"not a file: {name}")


def _special(path: Path) -> bool:
    """Whether ``path`` exists and is neither a regular file, nor a folder, nor a character
    device (``/dev/null``, a terminal); a FIFO would block the writer."""
    try:
        mode = path.stat().st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode) or stat.S_ISCHR(mode))


def _folder_problem(folder: Path, *, create: bool) -> str | None:
    """Why files cannot be written in ``folder`` (created with its parents when ``create``)."""
    existing = folder
    while not existing.exists():
        if not create:
            return f"there is no folder {folder}"
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is not a folder"
    try:  # a trial file says more than permission bits (root, read-only or special file systems)
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError:
        return f"the folder {existing} is not writable"
    return None


def _checked_name(name: str, option: str) -> Path:
    if not name:
        raise UsageError(f"{option} needs a name")
    problem = path_problem(name)
    if problem is not None:
        raise UsageError(f"{option}: {problem}")
    return Path(name)


def output_file(name: str, option: str, *, create_folders: bool = False, stdout: bool = True) -> None:
    """Check that the file ``name`` can be written (``-``: standard output, when ``stdout``);
    ``create_folders``: its folder will be created if missing.  :class:`UsageError` otherwise."""
    if stdout and name == "-":
        return
    path = _checked_name(name, option)
    try:
        problem = _file_problem(path, create_folders)
    except OSError as exc:
        problem = exc.strerror or str(exc)
    if problem is not None:
        raise UsageError(f"{option} {name}: {problem}")


def _file_problem(path: Path, create_folders: bool) -> str | None:
    if path.is_dir():
        return "is a folder, not a file"
    if _special(path):
        return "is not a regular file"
    if path.exists():
        try:
            with path.open("ab"):  # opened to append: its content stays as it is
                pass
        except OSError:
            return "the file is not writable"
        return None
    return _folder_problem(path.parent, create=create_folders)


def output_folder(name: str, option: str) -> None:
    """Check that the folder ``name`` exists or can be created, and is writable."""
    path = _checked_name(name, option)
    try:
        problem = "is a file, not a folder" if path.exists() and not path.is_dir() else None
        problem = problem or _folder_problem(path, create=True)
    except OSError as exc:
        problem = exc.strerror or str(exc)
    if problem is not None:
        raise UsageError(f"{option} {name}: {problem}")

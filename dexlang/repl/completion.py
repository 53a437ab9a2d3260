"""Tab completion for the REPL: the shared engine (:mod:`dexlang.completion`) behind prompt_toolkit.

The whole entry before the cursor (every line typed so far) is completed against the
session's definitions, as a file or as task-body statements, so the REPL offers what the
language server offers: after ``finger(`` the hand's fingers, after ``box {`` the wrench
components, after a number the units of the dimension expected there.  The REPL's own
``:`` commands complete at the start of a line, and ``:load``/``:save`` complete ``.dex``
file names relative to the REPL's folder.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path
from typing import Protocol

from prompt_toolkit.completion import CompleteEvent, Completer, Completion
from prompt_toolkit.document import Document

from dexlang.completion import Candidate, Scope, complete, path_candidates
from dexlang.semantics.session import Session

__all__ = ["COMMANDS", "session_scope", "commands", "DexCompleter"]

#: REPL commands with their argument hint (shown by ``:help``).
COMMANDS: dict[str, str] = {
    ":help": "show this help",
    ":load": "FILE  read a .dex file into the session",
    ":list": "list the definitions in the session",
    ":show": "NAME  show a definition, or 'plan' for the plan summary and verdict",
    ":plan": "[TASK]  plan a task call, e.g. :plan insert(2 mm) (default: the session's run)",
    ":method": "[NAME]  show or set the internal-force method (listed below)",
    ":reset": "[all]  forget the moves run (all: the definitions too)",
    ":save": "FILE  write the session's definitions and moves to a .dex file",
    ":preview": "[PORT]  start the browser preview (kept in step with the session)",
    ":quit": "leave the REPL (Ctrl-D too)",
}

_FILE_COMMAND = re.compile(r"^\s*:(load|save)\s+(.*)$")
_ARGUMENT = re.compile(r"^\s*(:method|:show|:plan|:reset)\s+(\S*)$")


class _HasSession(Protocol):
    """What the completer needs of the REPL: its current session and its folder."""

    session: Session
    base_dir: Path


def session_scope(session: Session, base_dir: Path) -> Scope:
    """The completion scope of a REPL session."""
    return Scope.of(session.kinds(), session.resolved, base_dir)


def commands(line: str, base_dir: Path, scope: Scope | None = None) -> tuple[str, list[Candidate]] | None:
    """Completion of a REPL command line, or None for other lines: the command names
    (``:sh``), ``.dex`` files and folders after ``:load``/``:save`` (relative to ``base_dir``,
    or to the home folder after ``~/``; names may hold spaces), the force methods after
    ``:method``, the definitions and ``plan`` after ``:show``, the tasks after ``:plan`` and
    ``all`` after ``:reset`` (names from ``scope``)."""
    stripped = line.lstrip()
    if stripped.startswith(":") and " " not in stripped:
        return stripped, [
            Candidate(c, "command", COMMANDS[c]) for c in sorted(COMMANDS) if c.startswith(stripped)
        ]
    match = _FILE_COMMAND.match(line)
    if match is not None:
        partial = match.group(2)
        if partial.startswith("~/"):
            return path_candidates(Path.home(), partial[2:], ".dex")
        return path_candidates(base_dir, partial, ".dex")
    match = _ARGUMENT.match(line)
    if match is not None:
        word = match.group(2)
        return word, [
            c for c in _arguments(match.group(1), scope) if c.label.startswith(word) and c.label != word
        ]
    if stripped.startswith(":"):
        return "", []
    return None


def _arguments(command: str, scope: Scope | None) -> list[Candidate]:
    """What may follow ``command``."""
    if command == ":method":
        from dexlang.forces.methods import method_names, method_summary

        return [Candidate(name, "method", method_summary(name)) for name in method_names()]
    if command == ":reset":
        return [Candidate("all", "keyword", "the definitions too")]
    kinds = {} if scope is None else scope.kinds
    if command == ":plan":
        return [Candidate(name, "task") for name, kind in sorted(kinds.items()) if kind == "task"]
    return [Candidate("plan", "keyword", "the plan summary")] + [
        Candidate(name, kind) for name, kind in sorted(kinds.items())
    ]


class DexCompleter(Completer):
    """prompt_toolkit completer: the REPL's commands, else :func:`dexlang.completion.complete`
    on the entry with the session's scope (asked for each time: ``:load`` changes it)."""

    def __init__(self, repl: _HasSession) -> None:
        self.repl = repl

    def get_completions(self, document: Document, complete_event: CompleteEvent) -> Iterator[Completion]:
        """Completions of the word before the cursor."""
        scope = session_scope(self.repl.session, self.repl.base_dir)
        command = commands(document.current_line_before_cursor, self.repl.base_dir, scope)
        if command is not None:
            prefix, found = command
        else:
            result = complete(document.text, document.cursor_position, scope, starts=("statements", "start"))
            prefix, found = result.prefix, list(result.candidates)
        for candidate in found:
            yield Completion(candidate.label, start_position=-len(prefix), display_meta=candidate.detail)

"""Tab completion for the REPL: keywords, names in scope, units, stdlib modules and commands.

The vocabulary comes from the shipped files, so it follows the language: keywords are the
quoted words of ``grammar/dexlang.lark``, units the lexer's :data:`UNIT_NAMES`, stdlib modules
the ``.dex`` files under ``stdlib/`` (``hands.karlsruhe``).  Names in scope are asked from the
session each time.  :func:`candidates` is plain Python (tested directly);
:class:`DexCompleter` wraps it for prompt_toolkit.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Iterator
from functools import cache
from pathlib import Path

from prompt_toolkit.completion import CompleteEvent, Completer, Completion
from prompt_toolkit.document import Document

from dexlang.resources import grammar_dir, stdlib_dir
from dexlang.syntax.lexicon import UNIT_NAMES

__all__ = ["COMMANDS", "keywords", "stdlib_modules", "candidates", "DexCompleter"]

#: REPL commands with their argument hint (shown by ``:help``).
COMMANDS: dict[str, str] = {
    ":help": "show this help",
    ":load": "FILE  read a .dex file into the session",
    ":list": "list the definitions in the session",
    ":show": "NAME  show a definition, or 'plan' for the plan summary",
    ":plan": "TASK  plan a task call, e.g. :plan insert(2 mm)",
    ":method": "[lp|hooke-jeeves|planning]  show or set the internal-force method",
    ":save": "FILE  write the session's definitions to a .dex file",
    ":preview": "start the browser preview (kept in step with the session)",
    ":quit": "leave the REPL",
}

_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_.]*$")
_NUMBER_TAIL = re.compile(r"(?:(?:^|[^A-Za-z0-9_.])\d+(?:\.\d*)?(?:[eE][+-]?\d+)?|[)\]])\s*([A-Za-z]*)$")


@cache
def keywords() -> tuple[str, ...]:
    """The language's keywords: every quoted word in the grammar files."""
    words: set[str] = set()
    for path in sorted(Path(grammar_dir()).glob("*.lark")):
        words.update(re.findall(r'"([A-Za-z_][A-Za-z0-9_]*)"', path.read_text(encoding="utf-8")))
    return tuple(sorted(words))


@cache
def stdlib_modules() -> tuple[str, ...]:
    """Dotted names of the stdlib's modules (``hands.karlsruhe`` for ``stdlib/hands/karlsruhe.dex``)."""
    root = Path(stdlib_dir())
    names = (".".join(p.relative_to(root).with_suffix("").parts) for p in root.rglob("*.dex"))
    return tuple(sorted(names))


def _prefixed(words: Iterable[str], prefix: str) -> list[str]:
    """The words that start with ``prefix`` (and are longer), sorted."""
    return sorted({w for w in words if w.startswith(prefix) and w != prefix})


def candidates(line: str, names: Callable[[], Iterable[str]]) -> tuple[str, list[str]]:
    """What may complete the text before the cursor: ``(prefix being completed, candidates)``.

    * ``:`` commands at the start of a line;
    * after ``use``: stdlib module names;
    * right after a number or a closing bracket (``12 m``, ``(0, 0, 1) m``): units, when
      some unit starts that way;
    * otherwise keywords and the session's names in scope, then units.
    """
    stripped = line.lstrip()
    if stripped.startswith(":") and " " not in stripped:
        return stripped, _prefixed(COMMANDS, stripped)
    if re.match(r"^\s*:(load|save)\s", line):
        return "", []
    number = _NUMBER_TAIL.search(line)
    if number:
        prefix = number.group(1)
        units = _prefixed(UNIT_NAMES, prefix) if prefix else sorted(UNIT_NAMES)
        if units or not prefix:
            return prefix, units
    match = _WORD.search(line)
    prefix = match.group(0) if match else ""
    before = line[: len(line) - len(prefix)]
    if re.search(r"(^|[\s;{])use\s+$", before):
        return prefix, _prefixed(stdlib_modules(), prefix)
    if not prefix:
        return "", []
    scope = list(names())
    found = _prefixed(keywords(), prefix) + [n for n in _prefixed(scope, prefix) if n not in keywords()]
    found += [u for u in _prefixed(UNIT_NAMES, prefix) if u not in found]
    return prefix, found


class DexCompleter(Completer):
    """prompt_toolkit completer over :func:`candidates`; ``names`` lists the names in scope."""

    def __init__(self, names: Callable[[], Iterable[str]]) -> None:
        self.names = names

    def get_completions(self, document: Document, complete_event: CompleteEvent) -> Iterator[Completion]:
        """Completions of the word before the cursor."""
        prefix, found = candidates(document.current_line_before_cursor, self.names)
        for word in found:
            yield Completion(word, start_position=-len(prefix))

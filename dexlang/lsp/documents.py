"""Checking an editor's document with the real checker, as ``dex check`` would on the saved file.

A document with a ``file:`` URI is checked as the program at that path (its ``use "..."``
imports relative to its folder), every file read through a :data:`~dexlang.semantics.modules.Reader`
that gives the unsaved text of the documents open in the editor; an unsaved document
(``untitled:``) is checked with its imports relative to the server's working directory.  Syntax
errors in the document are its diagnostics, as for ``dex check``; the rest of the document is
still read (without the top-level items that hold them) for hover, definitions, symbols and
completion.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

from pygls.uris import to_fs_path, uri_scheme

from dexlang.completion import Scope
from dexlang.errors import SourceError, SourceErrors, UsageError
from dexlang.lsp.index import ProgramIndex
from dexlang.semantics.checker import Analysis, analyse
from dexlang.semantics.modules import LoadedProgram, Reader, display_name, load_program, load_source
from dexlang.syntax import ast
from dexlang.syntax.parser import grammar_parser

__all__ = ["RECOVERY_ROUNDS", "Checked", "check_document", "document_path"]

#: How many times a document with syntax errors is loaded again without its broken items.
RECOVERY_ROUNDS = 5


def document_path(uri: str) -> Path | None:
    """The file of a ``file:`` URI (resolved), else None."""
    if uri_scheme(uri) != "file":
        return None
    path = to_fs_path(uri)
    return Path(path).resolve() if path else None


# a dataclass, not a Struct as elsewhere: `index` is derived (init=False), which Structs do not have
@dataclass
class Checked:
    """One check of a document's text.

    ``file``: the document's name in spans and messages (as ``dex check`` shows it);
    ``modules``: the program's parsed modules, the document's last (without its items that have
    syntax errors; empty when nothing parses); ``errors``: every error, as ``dex check`` reports
    them; ``files``: the files read.
    """

    uri: str
    text: str
    version: int | None
    file: str
    path: Path | None
    modules: list[ast.Module] = field(default_factory=list)
    analysis: Analysis | None = None
    errors: list[SourceError] = field(default_factory=list)
    files: set[Path] = field(default_factory=set)
    index: ProgramIndex = field(init=False)

    def __post_init__(self) -> None:
        self.index = ProgramIndex(self.modules)

    @property
    def parsed(self) -> bool:
        """Whether the document parsed (it has an AST)."""
        return bool(self.modules)

    def scope(self) -> Scope:
        """What the program defines, for completion (``use "..."`` paths relative to the
        document's folder)."""
        base_dir = self.path.parent if self.path is not None else Path.cwd()
        if self.analysis is None:
            return Scope(base_dir=base_dir)
        defs = self.analysis.defs
        tables = (defs.consts, defs.hands, defs.objects, defs.environment, defs.grasps, defs.tasks)

        def resolved(name: str) -> object:
            return next((table[name] for table in tables if name in table), None)

        return Scope.of({n: k for n, (k, _) in defs.where.items()}, resolved, base_dir)


@cache
def _item_words() -> frozenset[str]:
    """The keywords that start a top-level item (``use``, ``const``, ``hand``, ...), as the
    grammar accepts them at the start of a file."""
    parser = grammar_parser()
    accepted = parser.parse_interactive("", start="start").accepts()
    words = (parser.get_terminal(t).pattern.value for t in accepted if t != "$END")
    return frozenset(w for w in words if re.fullmatch(r"[a-z]+", w))


def _blank_items(text: str, errors: list[SourceError]) -> str:
    """The text with every top-level item that holds a syntax error emptied (its lines kept,
    so every other place stays where it was).  An item starts at a line that begins, in column
    1, with a top-level keyword; it ends where the next one starts."""
    lines = text.split("\n")
    starts = [i for i, line in enumerate(lines) if line.split(" ", 1)[0].rstrip("{") in _item_words()]
    for error in errors:
        if error.span is None:
            continue
        row = error.span.line - 1
        first = max((i for i in starts if i <= row), default=0)
        end = min((i for i in starts if i > row), default=len(lines))
        lines[first:end] = [""] * (end - first)
    return "\n".join(lines)


def check_document(uri: str, text: str, version: int | None, read: Reader) -> Checked:
    """Check a document's text as its program; ``read`` gives the text of the other files.

    When the document has syntax errors, they are its errors (as for ``dex check``), and the
    rest of it is still read for hover, definitions and completion: the program is loaded again
    without the top-level items that hold them (up to :data:`RECOVERY_ROUNDS` times).
    """
    path = document_path(uri)
    name = display_name(path) if path is not None else uri
    files: set[Path] = set()

    def load(source: str) -> LoadedProgram:
        def reading(target: Path, shown: str) -> str:
            files.add(target)
            return source if target == path else read(target, shown)

        if path is not None:
            return load_program(path, read=reading)
        return load_source(source, name, Path.cwd(), read=reading)[0]

    syntax: list[SourceError] = []
    source = text
    for _ in range(RECOVERY_ROUNDS):
        try:
            loaded = load(source)
        except SourceErrors as exc:
            syntax = syntax or exc.errors
            source = _blank_items(source, exc.errors)
            continue
        except UsageError as exc:
            return Checked(uri, text, version, name, path, errors=[SourceError(str(exc), None)], files=files)
        analysis = analyse(loaded.modules, loaded.errors, main=loaded.main, compile_mode=False)
        return Checked(
            uri, text, version, name, path, loaded.modules, analysis, syntax or analysis.errors, files
        )
    return Checked(uri, text, version, name, path, errors=syntax, files=files)

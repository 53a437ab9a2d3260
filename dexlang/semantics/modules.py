"""Loading a program and its imports: ``use hands.karlsruhe`` (stdlib) and ``use "file.dex"``.

Modules load depth-first; each file once.  The result lists modules with every module after
the modules it imports, so that definitions are seen in dependency order.  A cyclic import is
an error at the ``use`` that closes the cycle, naming the whole cycle.

Reading a source (:func:`read_source`, the main file and every import alike): at most
:data:`~dexlang.limits.MAX_SOURCE_SIZE` bytes, UTF-8 (a leading BOM is dropped); a file that
is not UTF-8 is a program error at its first bad byte (exit status 1, main file or import).
``use "FILE"`` imports ``.dex`` files only (after following links), so that no other file is
ever read as a program - and no line of it ever shown in a diagnostic.  Files are read through a
:data:`Reader` (default :func:`read_source`); the language server passes one that gives the
unsaved text of files open in the editor.
"""

from __future__ import annotations

import codecs
import os
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

from msgspec import Struct, field

from dexlang.errors import SourceError, SourceErrors, SourceSpan, UsageError
from dexlang.limits import MAX_SOURCE_SIZE
from dexlang.paths import path_problem
from dexlang.resources import stdlib_dir
from dexlang.semantics.evaluate import did_you_mean
from dexlang.source import line_text
from dexlang.syntax import ast, parse
from dexlang.syntax.parser import too_large

__all__ = [
    "LoadedProgram",
    "Reader",
    "load_program",
    "load_source",
    "read_source",
    "use_target",
    "display_name",
    "stdlib_modules",
]

#: What ``use "FILE"`` may import.
SOURCE_SUFFIX = ".dex"


class LoadedProgram(Struct):
    """The main module and all modules it imports (dependencies first, main last)."""

    modules: list[ast.Module] = field(default_factory=list)
    errors: list[SourceError] = field(default_factory=list)

    @property
    def main(self) -> ast.Module:
        """The main module (the last loaded)."""
        return self.modules[-1]


def display_name(path: Path) -> str:
    """A path as shown in messages: relative to the working directory when inside it."""
    try:
        rel = os.path.relpath(path)
    except ValueError:
        return str(path)
    return str(path) if rel.startswith("..") else rel


def stdlib_modules() -> list[str]:
    """The dotted names of every stdlib module (``hands.karlsruhe``, ...)."""
    root = stdlib_dir()
    return sorted(".".join(p.relative_to(root).with_suffix("").parts) for p in root.rglob("*.dex"))


@lru_cache(maxsize=64)
def _parse_import(text: str, name: str) -> ast.Module:
    """The parse of an imported module, kept for the next check that imports the same text
    under the same name (an editor checks on every keystroke; the stdlib hand never changes).
    The AST is immutable; parse errors are not kept."""
    return parse(text, name)


def read_source(path: Path, name: str) -> str:
    """The text of the source file ``path``, shown as ``name`` in errors.

    Raises :class:`OSError` when it cannot be read, :class:`SourceErrors` when it is larger
    than MAX_SOURCE_SIZE or not UTF-8 (located at the first byte that is not).
    """
    size = path.stat().st_size
    if size > MAX_SOURCE_SIZE:
        raise SourceErrors([too_large(name, f"{size:,} bytes")])
    with path.open("rb") as stream:
        data = stream.read(MAX_SOURCE_SIZE + 1)  # a file may grow, or not know its size (/proc)
    if len(data) > MAX_SOURCE_SIZE:
        raise SourceErrors([too_large(name, f"more than {MAX_SOURCE_SIZE:,} bytes")])
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SourceErrors([_not_utf8(data, exc, name)]) from None


#: Reads a source file's text (``path``, the name errors show): :func:`read_source` or an
#: editor's overlay of unsaved documents; raises like it.
Reader = Callable[[Path, str], str]


def _not_utf8(data: bytes, exc: UnicodeDecodeError, name: str) -> SourceError:
    """The error at the first byte of ``data`` that is not UTF-8, with its line (bad bytes
    drawn as U+FFFD)."""
    start = len(codecs.BOM_UTF8) if data.startswith(codecs.BOM_UTF8) else 0
    before = data[start : exc.start].decode("utf-8")
    line = before.count("\n") + 1
    column = len(before) - before.rfind("\n")
    text = data[start:].decode("utf-8", errors="replace")
    return SourceError(
        f"this file is not UTF-8 text: byte 0x{data[exc.start]:02X} cannot be decoded",
        SourceSpan(name, line, column, line, column + 1),
        hint="save it as UTF-8",
        source_line=line_text(text, line),
    )


class _Loader:
    def __init__(self, base_dir: Path, loaded: set[Path] | None = None, read: Reader = read_source) -> None:
        self.base_dir = base_dir
        self.read = read
        self.result = LoadedProgram()
        self.done: set[Path] = set(loaded or ())
        self.stack: list[Path] = []

    def load_text(self, text: str, filename: str, path: Path | None, *, imported: bool = False) -> None:
        """Parse one module's text (an ``imported`` one through the parse cache) and load its
        imports first."""
        module = _parse_import(text, filename) if imported else parse(text, filename)
        if path is not None:
            self.stack.append(path)
        here = path.parent if path is not None else self.base_dir
        for item in module.items:
            if isinstance(item, ast.Use):
                self._use(item, here)
        if path is not None:
            self.stack.pop()
            self.done.add(path)
        self.result.modules.append(module)

    def _use(self, use: ast.Use, here: Path) -> None:
        target = self._resolve(use, here)
        if target is None:
            return
        if target in self.stack:
            cycle = self.stack[self.stack.index(target) :] + [target]
            names = " -> ".join(display_name(p) for p in cycle)
            self.result.errors.append(
                SourceError(
                    f"cyclic import: {names}",
                    use.span,
                    hint="a module cannot import itself, directly or through others",
                )
            )
            return
        if target in self.done:
            return
        self.done.add(target)
        try:
            name = display_name(target)
            self.load_text(self.read(target, name), name, target, imported=True)
        except OSError as exc:
            self._error(f"cannot read '{use.module}': {exc.strerror or exc}", use)
        except SourceErrors as exc:
            self.result.errors.extend(exc.errors)

    def _error(self, message: str, use: ast.Use, hint: str | None = None) -> None:
        self.result.errors.append(SourceError(message, use.span, hint=hint))

    def _resolve(self, use: ast.Use, here: Path) -> Path | None:
        """The file ``use`` names, or None (reported): a ``.dex`` file, in the stdlib for a
        dotted name, relative to the importing file for a path."""
        problem = path_problem(use.module)
        if problem is not None:
            self._error(problem, use)
            return None
        if use.is_path:
            named = here / use.module
        else:
            named = (stdlib_dir() / Path(*use.module.split("."))).with_suffix(SOURCE_SUFFIX)
        try:
            target = named.resolve()
            found = target.is_file()
        except (OSError, RuntimeError) as exc:  # RuntimeError: a loop of symbolic links
            self._error(f"cannot read '{use.module}': {getattr(exc, 'strerror', None) or exc}", use)
            return None
        if use.is_path and target.suffix != SOURCE_SUFFIX:
            leads = (
                f" (it leads to {display_name(target)})" if Path(use.module).suffix == SOURCE_SUFFIX else ""
            )
            self._error(
                f"only {SOURCE_SUFFIX} files can be imported, not '{use.module}'{leads}",
                use,
                "'use' imports dexlang modules; a URDF hand is named in 'hand NAME from urdf \"FILE\"'",
            )
            return None
        if found:
            return target
        if use.is_path:
            self._error(f"no file '{use.module}' (looked for {display_name(target)})", use)
        else:
            known = stdlib_modules()
            hint = did_you_mean(use.module, known) or f"stdlib modules: {', '.join(known)}"
            self._error(f"no stdlib module '{use.module}'", use, hint)
        return None


def use_target(use: ast.Use, here: Path) -> Path | None:
    """The file a ``use`` imports (``here``: the importing file's folder), or None when there is none."""
    return _Loader(here)._resolve(use, here)


def load_program(path: Path, read: Reader = read_source) -> LoadedProgram:
    """Parse ``path`` and everything it imports, each file's text from ``read``.

    Syntax errors in the main file (and a main file too large or not UTF-8) raise SourceErrors;
    an unreadable file raises UsageError.
    """
    path = path.resolve()
    try:
        text = read(path, display_name(path))
    except OSError as exc:
        raise UsageError(f"cannot read {display_name(path)}: {exc.strerror}") from None
    loader = _Loader(path.parent, read=read)
    loader.load_text(text, display_name(path), path)
    return loader.result


def load_source(
    text: str, filename: str, base_dir: Path, loaded: set[Path] | None = None, read: Reader = read_source
) -> tuple[LoadedProgram, set[Path]]:
    """Parse source text (not from a file) and its imports relative to ``base_dir``.

    ``loaded``: files already loaded (by an earlier REPL input) that are not loaded again;
    ``read``: how imported files are read.  Returns the program and the set of files loaded so far.
    """
    loader = _Loader(base_dir, loaded, read)
    loader.load_text(text, filename, None)
    return loader.result, loader.done

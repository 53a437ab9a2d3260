"""Loading a program and its imports: ``use hands.karlsruhe`` (stdlib) and ``use "file.dex"``.

Modules load depth-first; each file once.  The result lists modules with every module after
the modules it imports, so that definitions are seen in dependency order.  A cyclic import is
an error at the ``use`` that closes the cycle, naming the whole cycle.

Files are read through a :data:`Reader` (default: the file on disk, UTF-8 with an optional
BOM); the language server passes one that gives the unsaved text of files open in the editor.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from dexlang.errors import SourceError, SourceErrors, UsageError
from dexlang.resources import stdlib_dir
from dexlang.semantics.evaluate import did_you_mean
from dexlang.syntax import ast, parse

__all__ = [
    "LoadedProgram",
    "Reader",
    "load_program",
    "load_source",
    "use_target",
    "display_name",
    "stdlib_modules",
]

#: Reads a source file's text; raises OSError or UnicodeDecodeError like ``Path.read_text``.
Reader = Callable[[Path], str]


def _read_file(path: Path) -> str:
    return path.read_text(encoding="utf-8-sig")


@dataclass
class LoadedProgram:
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


class _Loader:
    def __init__(self, base_dir: Path, loaded: set[Path] | None = None, read: Reader = _read_file) -> None:
        self.base_dir = base_dir
        self.read = read
        self.result = LoadedProgram()
        self.done: set[Path] = set(loaded or ())
        self.stack: list[Path] = []

    def load_text(self, text: str, filename: str, path: Path | None) -> None:
        """Parse one module's text and load its imports first."""
        module = parse(text, filename)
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
        try:
            text = self.read(target)
        except (OSError, UnicodeDecodeError) as exc:
            reason = exc.strerror if isinstance(exc, OSError) else "it is not UTF-8 text"
            self.result.errors.append(SourceError(f"cannot read '{use.module}': {reason}", use.span))
            self.done.add(target)
            return
        try:
            self.load_text(text, display_name(target), target)
        except SourceErrors as exc:
            self.result.errors.extend(exc.errors)
            self.done.add(target)

    def _resolve(self, use: ast.Use, here: Path) -> Path | None:
        if use.is_path:
            target = (here / use.module).resolve()
            if not target.is_file():
                self.result.errors.append(
                    SourceError(f"no file '{use.module}' (looked for {display_name(target)})", use.span)
                )
                return None
            return target
        target = (stdlib_dir() / Path(*use.module.split("."))).with_suffix(".dex").resolve()
        if not target.is_file():
            known = stdlib_modules()
            hint = did_you_mean(use.module, known) or f"stdlib modules: {', '.join(known)}"
            self.result.errors.append(SourceError(f"no stdlib module '{use.module}'", use.span, hint=hint))
            return None
        return target


def use_target(use: ast.Use, here: Path) -> Path | None:
    """The file a ``use`` imports (``here``: the importing file's folder), or None when there is none."""
    return _Loader(here)._resolve(use, here)


def load_program(path: Path, read: Reader = _read_file) -> LoadedProgram:
    """Parse ``path`` and everything it imports, each file's text from ``read``.

    Syntax errors in the main file raise SourceErrors; an unreadable file raises UsageError.
    """
    path = path.resolve()
    try:
        text = read(path)
    except OSError as exc:
        raise UsageError(f"cannot read {display_name(path)}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise UsageError(f"cannot read {display_name(path)}: it is not UTF-8 text") from None
    loader = _Loader(path.parent, read=read)
    loader.load_text(text, display_name(path), path)
    return loader.result


def load_source(
    text: str, filename: str, base_dir: Path, loaded: set[Path] | None = None, read: Reader = _read_file
) -> tuple[LoadedProgram, set[Path]]:
    """Parse source text (not from a file) and its imports relative to ``base_dir``.

    ``loaded``: files already loaded (by an earlier REPL input) that are not loaded again;
    ``read``: how imported files are read.  Returns the program and the set of files loaded so far.
    """
    loader = _Loader(base_dir, loaded, read)
    loader.load_text(text, filename, None)
    return loader.result, loader.done

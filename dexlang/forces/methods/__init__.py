"""The internal-force methods: one module per method, one registry.

A method chooses the internal force ``lambda`` of every step of a
:class:`~dexlang.forces.batch.StepBatch` (report sec. 5-6).  Each module of this package
defines one :class:`~dexlang.forces.methods.base.ForceMethod` named after the module (``lp``,
``hooke_jeeves`` -> ``hooke-jeeves``, ...) as ``METHOD``; the module's first docstring line is
its summary.  Listing the methods (``dex run --help``) reads the package's modules and their
docstrings without importing them (only each module's first line is parsed), so front ends
build their parsers without numerics.

A method defined elsewhere (a plug-in, a test) is added with :func:`register_method`.
Adding one: ``docs/extending.md``.
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
import tokenize
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from dexlang.forces.methods.base import ForceMethod

__all__ = [
    "DEFAULT_METHOD",
    "method_names",
    "method_summary",
    "get_method",
    "register_method",
    "unregister_method",
]

DEFAULT_METHOD = "lp"
_PACKAGE = Path(__file__).resolve().parent
_NOT_METHODS = {"base"}
_REGISTERED: dict[str, ForceMethod] = {}


@cache
def _builtin_modules() -> dict[str, str]:
    """Method name -> module name of the built-in methods (the modules of this package)."""
    found = {
        info.name.replace("_", "-"): info.name
        for info in pkgutil.iter_modules([str(_PACKAGE)])
        if not info.name.startswith("_") and info.name not in _NOT_METHODS
    }
    return dict(sorted(found.items(), key=lambda item: (item[0] != DEFAULT_METHOD, item[0])))


def method_names() -> tuple[str, ...]:
    """Every method's name: the built-in ones (the default first), then registered ones."""
    return tuple(_builtin_modules()) + tuple(n for n in _REGISTERED if n not in _builtin_modules())


def method_summary(name: str) -> str:
    """The one-line description of a method (its module docstring's first line)."""
    if name in _REGISTERED:
        return _REGISTERED[name].summary
    module = _builtin_modules()[name]
    return (_docstring(_PACKAGE / f"{module}.py") or name).splitlines()[0].rstrip(".")


_SKIPPED = {tokenize.COMMENT, tokenize.NL}


def _docstring(path: Path) -> str | None:
    """The docstring of the module in ``path`` as :func:`ast.get_docstring` reads it, from the
    module's first logical line alone (the rest of the file is not parsed)."""
    with tokenize.open(path) as source:
        lines = source.readlines()
    tokens = tokenize.generate_tokens(iter(lines).__next__)
    first = next((t for t in tokens if t.type not in _SKIPPED), None)
    if first is None or not (first.type == tokenize.STRING or first.string == "("):
        return None
    end = next(t for t in tokens if t.type in (tokenize.NEWLINE, tokenize.ENDMARKER)).end[0]
    return ast.get_docstring(ast.parse("".join(lines[:end])))


def get_method(name: str) -> ForceMethod:
    """The method called ``name`` (``ValueError`` for an unknown one)."""
    if name in _REGISTERED:
        return _REGISTERED[name]
    module = _builtin_modules().get(name)
    if module is None:
        raise ValueError(f"unknown method {name!r}; expected one of {', '.join(method_names())}")
    method: ForceMethod = importlib.import_module(f"{__name__}.{module}").METHOD
    return method


def register_method(method: ForceMethod) -> ForceMethod:
    """Make a method defined outside this package known by its name."""
    if method.name in _builtin_modules():
        raise ValueError(f"{method.name!r} is a built-in method")
    _REGISTERED[method.name] = method
    return method


def unregister_method(name: str) -> None:
    """Forget a plug-in method (e.g. when a test that registered it ends)."""
    _REGISTERED.pop(name, None)

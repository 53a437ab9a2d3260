"""The compiled form: the typed IR (:mod:`dexlang.compiled.ir`) and the compiler producing it.

``compile_file``, ``compile_source``, ``check_file`` and ``check_source`` are loaded on first use, so that
importing the IR alone does not import the whole front end (and no import cycle arises).
"""

from __future__ import annotations

from typing import Any

__all__ = ["compile_file", "compile_source", "check_file", "check_source"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from dexlang.compiled import compiler

        return getattr(compiler, name)
    raise AttributeError(f"module 'dexlang.compiled' has no attribute {name!r}")

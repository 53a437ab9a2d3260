"""Where the shipped ``grammar/`` and ``stdlib/`` folders are at run time.

In a checkout (or an editable install) they are the top-level folders next to ``dexlang/``;
in an installed wheel they are inside the package as ``dexlang/_data/grammar`` and
``dexlang/_data/stdlib`` (see ``[tool.hatch.build.targets.wheel.force-include]``).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

from dexlang.errors import DexError

__all__ = ["grammar_dir", "stdlib_dir"]

_PACKAGE = Path(__file__).resolve().parent


@cache
def _find(name: str) -> Path:
    for candidate in (_PACKAGE / "_data" / name, _PACKAGE.parent / name):
        if candidate.is_dir():
            return candidate
    raise DexError(f"dexlang installation is incomplete: no '{name}' folder found near {_PACKAGE}")


def grammar_dir() -> Path:
    """The folder holding ``*.lark``."""
    return _find("grammar")


def stdlib_dir() -> Path:
    """The root of the standard library of ``.dex`` modules (``use hands.karlsruhe``)."""
    return _find("stdlib")

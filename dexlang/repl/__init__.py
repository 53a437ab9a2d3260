"""The interactive REPL (``dex repl``): :class:`~dexlang.repl.core.ReplCore` (lines in, text
out), the session's moves planned as they are typed (:mod:`~dexlang.repl.moves`),
:mod:`~dexlang.repl.completion`, the progress bar (:mod:`~dexlang.repl.progress`), the terminal
:mod:`~dexlang.repl.frontend` and the ``repl`` subcommand in :mod:`~dexlang.repl.cli`.

Importing this package or its ``cli`` module loads neither prompt_toolkit nor the runtime.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ReplCore"]


def __getattr__(name: str) -> Any:
    """Load :class:`ReplCore` on first use."""
    if name == "ReplCore":
        from dexlang.repl.core import ReplCore

        return ReplCore
    raise AttributeError(f"module 'dexlang.repl' has no attribute {name!r}")

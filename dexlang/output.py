"""Writing the command line's JSON outputs (compiled programs, plans)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, TextIO

from dexlang.errors import UsageError

__all__ = ["write_json"]


def write_json(data: Any, target: str, log: TextIO, *, indent: int | None = 1) -> None:
    """Write ``data`` as JSON to the file ``target`` (``-``: standard output), saying so on
    ``log``.  ``indent=None`` writes it compactly (large plans)."""
    separators = (",", ":") if indent is None else None
    text = json.dumps(data, indent=indent, separators=separators, allow_nan=False) + "\n"
    if target == "-":
        sys.stdout.write(text)
        return
    try:
        Path(target).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"cannot write {target}: {exc.strerror}") from None
    print(f"wrote {target}", file=log)

"""Helpers of the REPL tests (the unique module name keeps it apart from other folders')."""

from __future__ import annotations

__all__ = ["table_rows"]


def table_rows(table: str) -> list[list[str]]:
    """The move rows of a result table (``dexlang.runtime.report``), each split into its words;
    the header, the rule, the notes under the moves and the legend are dropped."""
    lines = table.splitlines()
    head = next(k for k, line in enumerate(lines) if line.startswith("#"))
    assert lines[head].split()[:3] == ["#", "move", "line"] and set(lines[head + 1]) == {"-"}
    return [line.split() for line in lines[head + 2 :] if line[:2].strip().isdigit()]

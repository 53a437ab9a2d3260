"""The completion engine's expected dimensions, checked against every unit the shipped
programs and the stdlib write after a number: where the engine says which dimensions a value
may have, the unit written there has one of them (no silent drift from the checker, which
accepts these programs).  It may not know only where the program does not say: a constant's
definition and a factor of a product."""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import pytest

from dexlang.completion import expected_dims
from dexlang.dimensions import unit_value
from dexlang.lsp.documents import check_document
from dexlang.semantics.modules import read_source
from dexlang.syntax.parser import grammar_parser

ROOT = Path(__file__).resolve().parents[2]
FILES = sorted((ROOT / "programs").rglob("*.dex")) + sorted((ROOT / "stdlib").rglob("*.dex"))


def units_after_values(text: str) -> list[tuple[int, int, str]]:
    """(offset after the value, line, unit) of every unit written after a number or bracket."""
    tokens = list(grammar_parser().parse_interactive(text, start="start").iter_parse())
    starts = [0]
    for line in text.split("\n")[:-1]:
        starts.append(starts[-1] + len(line) + 1)
    return [
        (starts[a.end_line - 1] + a.end_column - 1, a.line, str(b))
        for a, b in pairwise(tokens)
        if b.type == "UNIT" and a.type in ("NUMBER", "RPAR", "RSQB")
    ]


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_unit_written_has_the_dimension_completion_expects(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    checked = check_document(path.as_uri(), text, 1, read_source)
    assert checked.errors == []
    scope = checked.scope()
    lines = text.split("\n")
    found = units_after_values(text)
    assert found
    for offset, line, unit in found:
        dims = expected_dims(text, offset, scope)
        source = lines[line - 1]
        if dims is None:
            assert source.lstrip().startswith("const") or "*" in source[: source.index(unit)], source
        else:
            assert unit_value(unit.replace("·", "*"))[1] in dims, (source, unit, dims)

"""dexlang's code-point columns and LSP's code units, in each position encoding."""

from __future__ import annotations

import pytest
from lsprotocol import types

from dexlang.errors import SourceSpan
from dexlang.lsp.positions import LineIndex, code_units

TEXT = 'hand h from urdf "a\U0001f600é.urdf" { finger ff tip_frame "t" radius 8 zz }\r\nnext\n'
COLUMN = TEXT.index("zz") + 1  # as dex check reports it (code points)


@pytest.mark.parametrize(
    ("encoding", "extra"),
    [("utf-16", 1), ("utf-8", 3 + 1), ("utf-32", 0)],  # the emoji: 2/4/1 units, é: 1/2/1
)
def test_a_column_after_wide_characters_in_each_encoding(encoding: str, extra: int) -> None:
    lines = LineIndex(TEXT, encoding)
    start = lines.position(1, COLUMN)
    assert start == types.Position(0, COLUMN - 1 + extra)
    assert lines.line_column(start) == (1, COLUMN)  # and back
    assert lines.offset(start) == TEXT.index("zz")


def test_the_caret_range_is_the_one_dex_check_underlines() -> None:
    lines = LineIndex(TEXT)
    one_line = SourceSpan("f", 1, COLUMN, 1, COLUMN + 2)  # UTF-16: the emoji before it is 2 units
    assert lines.caret_range(one_line) == types.Range(
        types.Position(0, COLUMN), types.Position(0, COLUMN + 2)
    )
    several = SourceSpan("f", 1, COLUMN, 2, 3)  # a span over lines: one caret, as dex check prints
    assert lines.caret_range(several).end == types.Position(0, COLUMN + 1)
    past_end = SourceSpan("f", 2, 5, 2, 9)  # past the line's end (an end-of-file error): at its end
    assert lines.caret_range(past_end) == types.Range(types.Position(1, 4), types.Position(1, 4))


def test_a_line_ends_at_newline_only() -> None:
    text = "a\u2028b\rc\nd"  # a line separator and a lone CR do not end a line for Lark
    lines = LineIndex(text)
    assert lines.position(2, 1) == types.Position(1, 0)
    assert lines.position(1, 5) == types.Position(0, 4)
    assert lines.position_of_offset(text.index("d")) == types.Position(1, 0)


def test_code_units() -> None:
    assert [code_units("\U0001f600", e) for e in ("utf-16", "utf-8", "utf-32")] == [2, 4, 1]

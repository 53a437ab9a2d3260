"""Positions: dexlang's (line, column) in code points and LSP's (line, character) in code units.

dexlang counts lines and columns from 1, a line ending at ``"\\n"`` only (as Lark counts), and a
column in Unicode code points.  LSP counts from 0 and its ``character`` is in the code units of
the negotiated position encoding: UTF-16 unless the client asks for UTF-8 or UTF-32, so a
character beyond the Basic Multilingual Plane (an emoji in a comment) is two UTF-16 units and
four UTF-8 units.  A ``"\\r"`` before the ``"\\n"`` stays part of its line, as for Lark.
"""

from __future__ import annotations

from lsprotocol import types

from dexlang.errors import SourceSpan

__all__ = ["LineIndex", "code_units"]


def code_units(text: str, encoding: str) -> int:
    """The length of ``text`` in code units of ``encoding`` (``utf-16``, ``utf-8``, ``utf-32``)."""
    if encoding == types.PositionEncodingKind.Utf32:
        return len(text)
    if encoding == types.PositionEncodingKind.Utf8:
        return len(text.encode("utf-8", "surrogatepass"))
    return len(text) + sum(1 for ch in text if ord(ch) > 0xFFFF)


class LineIndex:
    """A document's lines, converting between dexlang spans, string offsets and LSP positions."""

    def __init__(self, text: str, encoding: str = types.PositionEncodingKind.Utf16) -> None:
        self.text = text
        self.encoding = encoding
        self.lines = text.split("\n")
        self._starts = [0]
        for line in self.lines[:-1]:
            self._starts.append(self._starts[-1] + len(line) + 1)

    def position(self, line: int, column: int) -> types.Position:
        """The LSP position of dexlang's 1-based ``line`` and ``column`` (clamped to the text)."""
        row = min(max(line - 1, 0), len(self.lines) - 1)
        text = self.lines[row]
        return types.Position(row, code_units(text[: max(column - 1, 0)], self.encoding))

    def range(self, span: SourceSpan) -> types.Range:
        """The LSP range of a span (its end exclusive, as LSP's)."""
        end_line = span.end_line or span.line
        end_column = span.end_column or span.column + 1
        return types.Range(self.position(span.line, span.column), self.position(end_line, end_column))

    def caret_range(self, span: SourceSpan) -> types.Range:
        """The range ``dex check`` puts its carets under: the span on its first line, at least one
        character wide, cut at the line's end (see :meth:`dexlang.errors.SourceError.render`)."""
        line = self.lines[min(max(span.line - 1, 0), len(self.lines) - 1)].rstrip("\r")
        width = 1
        if span.end_line == span.line and span.end_column:
            width = span.end_column - span.column
        width = max(1, min(width, max(1, len(line) - span.column + 1)))
        return types.Range(
            self.position(span.line, span.column), self.position(span.line, span.column + width)
        )

    def offset(self, position: types.Position) -> int:
        """The string offset of an LSP position (a character past the line's end: its end)."""
        row = min(max(position.line, 0), len(self.lines) - 1)
        text = self.lines[row]
        units = 0
        for index, ch in enumerate(text):
            if units >= position.character:
                return self._starts[row] + index
            units += code_units(ch, self.encoding)
        return self._starts[row] + len(text)

    def line_column(self, position: types.Position) -> tuple[int, int]:
        """dexlang's 1-based (line, column) of an LSP position."""
        offset = self.offset(position)
        row = min(max(position.line, 0), len(self.lines) - 1)
        return row + 1, offset - self._starts[row] + 1

    def position_of_offset(self, offset: int) -> types.Position:
        """The LSP position of a string offset."""
        before = self.text[:offset]
        row = before.count("\n")
        return types.Position(row, code_units(before[before.rfind("\n") + 1 :], self.encoding))

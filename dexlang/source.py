"""What a line of source text is, and how a line is shown under a caret.

One notion of *line* for the whole front end (the parser, the checker's diagnostics, the caret
renderer, the REPL and the language server): a line ends at ``"\\n"`` only, exactly as Lark
counts lines and columns.  A ``"\\r"`` just before the ``"\\n"`` (CRLF files) is not part of the
line's text; every other character - form feed, vertical tab, 0x1C-0x1E, U+0085, U+2028,
U+2029, a lone ``"\\r"`` - is *inside* its line (``str.splitlines`` would split at all of
them and put carets under the wrong line).  Columns count code points from 1, as Lark does.

A span's file name, as the parser makes it, is a :class:`SourceName`: a ``str`` that also holds
the text it names, so that a diagnostic finds the right line even when several texts share a
name (every REPL input is ``<repl>``).

Showing a line: control and other invisible characters are drawn as one visible column each
(Unicode control pictures such as ``␌`` for form feed, ``␤`` for U+0085 and U+2028, ``¶``
for U+2029, ``�`` for other format characters such as bidirectional overrides, so that
nothing hidden can reorder or hide the text); a tab is one space (as the renderer always did);
East Asian wide characters take two columns and combining marks none, so the caret line is
padded to match.  Lines wider than :data:`SHOWN_COLUMNS` are cut to a window around the caret.
"""

from __future__ import annotations

import unicodedata

__all__ = [
    "SHOWN_COLUMNS",
    "SourceName",
    "text_of",
    "split_lines",
    "line_text",
    "shown",
    "printable",
    "render_caret",
]

#: The widest source line shown in full under a diagnostic (display columns); a wider one is
#: cut to a window around the caret, with ``...`` where it was cut.
SHOWN_COLUMNS = 160
#: Columns of context kept before the caret when a line is cut.
_CONTEXT_BEFORE = 60
_CUT = "..."

_PICTURES = {
    "\t": " ",
    "\x7f": "\u2421",  # SYMBOL FOR DELETE
    "\x85": "\u2424",  # NEL: SYMBOL FOR NEWLINE
    "\u2028": "\u2424",  # LINE SEPARATOR
    "\u2029": "\u00b6",  # PARAGRAPH SEPARATOR: pilcrow
}
_INVISIBLE = frozenset({"Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"})


class SourceName(str):
    """A file name (compared, hashed and printed as the plain name) that holds its ``text``."""

    __slots__ = ("text",)
    text: str

    def __new__(cls, name: str, text: str) -> SourceName:
        named = super().__new__(cls, name)
        named.text = text
        return named


def text_of(name: str) -> str | None:
    """The text a :class:`SourceName` holds; None for a plain name."""
    return name.text if isinstance(name, SourceName) else None


def split_lines(text: str) -> list[str]:
    """The lines of ``text``: split at ``"\\n"`` only, each without a ``"\\r"`` that ended it.

    A text ending in ``"\\n"`` has an empty last line (Lark puts the end of file there).
    """
    return [line[:-1] if line.endswith("\r") else line for line in text.split("\n")]


def line_text(text: str, number: int) -> str | None:
    """Line ``number`` (from 1) of ``text`` as :func:`split_lines` cuts it; None past the end."""
    if number < 1:
        return None
    start = 0
    for _ in range(number - 1):
        start = text.find("\n", start) + 1
        if start == 0:
            return None
    end = text.find("\n", start)
    line = text[start:] if end < 0 else text[start:end]
    return line[:-1] if line.endswith("\r") else line


def _glyph(ch: str) -> tuple[str, int]:
    """How one character is drawn and how many columns it takes."""
    picture = _PICTURES.get(ch)
    if picture is not None:
        return picture, 1
    code = ord(ch)
    if code < 0x20:
        return chr(0x2400 + code), 1  # the control pictures block: ␀ .. ␟
    if unicodedata.category(ch) in _INVISIBLE:
        return "\ufffd", 1
    if unicodedata.combining(ch):
        return ch, 0
    return ch, 2 if unicodedata.east_asian_width(ch) in ("W", "F") else 1


def shown(line: str) -> tuple[str, list[int]]:
    """The line as drawn, and the display column where each character starts (0-based), with
    one more entry for the end of the line."""
    parts: list[str] = []
    starts: list[int] = []
    column = 0
    for ch in line:
        glyph, width = _glyph(ch)
        starts.append(column)
        parts.append(glyph)
        column += width
    starts.append(column)
    return "".join(parts), starts


def printable(text: str) -> str:
    """``text`` (a message, a hint) with every invisible character but the line feed drawn as
    :func:`shown` draws it: user text in a message can neither hide itself nor send escape
    sequences to the terminal."""
    return "\n".join(shown(part)[0] for part in text.split("\n"))


def render_caret(source_line: str, column: int, width: int = 1) -> str:
    """The source line and a caret line under ``width`` characters from ``column`` (1-based),
    both indented by four spaces; see the module docstring for how characters are drawn."""
    line = source_line[:-1] if source_line.endswith("\n") else source_line
    text, starts = shown(line)
    first = min(max(column, 1), len(line) + 1) - 1
    last = min(first + max(width, 1), max(len(line), first + 1))
    left = starts[first]
    carets = max(1, starts[min(last, len(line))] - left)
    if starts[-1] > SHOWN_COLUMNS:
        text, left, drawn = _window(line, starts, first, left)
        carets = max(1, min(carets, drawn - left))
    return f"    {text}\n    {' ' * left}{'^' * carets}"


def _window(line: str, starts: list[int], first: int, left: int) -> tuple[str, int, int]:
    """A cut of a too-wide line keeping :data:`_CONTEXT_BEFORE` columns before the caret;
    returns the drawn text, the caret's display column in it and the text's display width."""
    begin = first
    while begin > 0 and left - starts[begin - 1] <= _CONTEXT_BEFORE:
        begin -= 1
    end = begin
    budget = SHOWN_COLUMNS - 2 * len(_CUT)
    while end < len(line) and starts[end + 1] - starts[begin] <= budget:
        end += 1
    text, _ = shown(line[begin:end])
    prefix = _CUT if begin > 0 else ""
    suffix = _CUT if end < len(line) else ""
    drawn = len(prefix) + starts[end] - starts[begin]
    return prefix + text + suffix, left - starts[begin] + len(prefix), drawn

"""Words for the parser's messages: terminal names in human words, units, open brackets, and
where a line's code, strings and comment are (one scanner, :func:`_scan`, for all of them)."""

from __future__ import annotations

from collections.abc import Iterator

from lark import Lark

from dexlang.dimensions import UNITS
from dexlang.source import split_lines

__all__ = [
    "UNIT_NAMES",
    "KEYWORD_TERMINALS",
    "describe_terminal",
    "unclosed_bracket",
    "bracket_balance",
    "without_comment",
    "line_state",
]

#: The unit names the lexer knows, in the unit table's order (:data:`dexlang.dimensions.UNITS`,
#: their source); compound units join them with ``*``, ``·`` or ``/``.
UNIT_NAMES: tuple[str, ...] = tuple(UNITS)

#: Regex terminals of the grammar, described in words.
KEYWORD_TERMINALS: dict[str, str] = {
    "NAME": "a name",
    "NUMBER": "a number",
    "UNIT": "a unit",
    "STRING": 'a "string"',
    "FACE": "a box face (+x, -x, +y, -y, +z, -z)",
    "CMP": "a comparison (<, <=, >, >=)",
    "$END": "end of file",
}


def describe_terminal(parser: Lark, name: str) -> str:
    """A terminal as a user reads it: ``'{'``, ``'repeat'``, ``a number``."""
    if name in KEYWORD_TERMINALS:
        return KEYWORD_TERMINALS[name]
    try:
        term = parser.get_terminal(name)
    except KeyError:
        return name.lower()
    pattern = term.pattern
    if pattern.type == "str":
        return f"'{pattern.value}'"
    return name.lower()


_PAIRS = {"(": ")", "[": "]", "{": "}"}
_CLOSERS = {v: k for k, v in _PAIRS.items()}


def _scan(line: str) -> Iterator[tuple[int, str, bool]]:
    """``(column from 0, character, inside a string)`` for each character of a line before its
    comment (``//`` or ``#`` outside a string); a string's quotes count as inside it."""
    in_string = False
    for col, ch in enumerate(line):
        if ch == '"':
            in_string = not in_string
            yield col, ch, True
        elif in_string:
            yield col, ch, True
        elif ch == "#" or line.startswith("//", col):
            return
        else:
            yield col, ch, False


def line_state(line: str) -> str:
    """Where the end of a line is: in ``code``, a ``string`` or a ``comment``."""
    kept = [ch for _, ch, _ in _scan(line)]
    if len(kept) < len(line):
        return "comment"
    return "string" if kept.count('"') % 2 else "code"


def without_comment(line: str) -> str:
    """A line without its trailing comment (``//`` or ``#`` outside a string)."""
    return "".join(ch for _, ch, _ in _scan(line))


def bracket_balance(line: str) -> int:
    """Opening minus closing brackets on a line (outside strings and comments)."""
    code = "".join(ch for _, ch, quoted in _scan(line) if not quoted)
    return sum(code.count(c) for c in _PAIRS) - sum(code.count(c) for c in _CLOSERS)


def unclosed_bracket(text: str) -> tuple[str, int, int] | None:
    """The innermost bracket left open at the end of ``text`` (bracket, line, column), or None.

    Brackets inside strings and comments are skipped.
    """
    stack: list[tuple[str, int, int]] = []
    for line_no, line in enumerate(split_lines(text), start=1):
        for col, ch, quoted in _scan(line):
            if quoted:
                continue
            if ch in _PAIRS:
                stack.append((ch, line_no, col + 1))
            elif ch in _CLOSERS and stack and stack[-1][0] == _CLOSERS[ch]:
                stack.pop()
    return stack[-1] if stack else None

"""Words for the parser's messages: terminal names in human words, units, open brackets."""

from __future__ import annotations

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


def _code(line: str, *, strings: bool = False) -> str:
    """A line without its comment, and without the text of its strings unless ``strings``."""
    out, in_string = [], False
    for col, ch in enumerate(line):
        if in_string:
            in_string = ch != '"'
            if strings:
                out.append(ch)
        elif ch == '"':
            in_string = True
            if strings:
                out.append(ch)
        elif ch == "#" or line.startswith("//", col):
            break
        else:
            out.append(ch)
    return "".join(out)


def without_comment(line: str) -> str:
    """A line without its trailing comment (``//`` or ``#`` outside a string)."""
    return _code(line, strings=True)


def bracket_balance(line: str) -> int:
    """Opening minus closing brackets on a line (outside strings and comments)."""
    code = _code(line)
    return sum(code.count(c) for c in _PAIRS) - sum(code.count(c) for c in _CLOSERS)


def unclosed_bracket(text: str) -> tuple[str, int, int] | None:
    """The innermost bracket left open at the end of ``text`` (bracket, line, column), or None.

    Brackets inside strings and comments are skipped.
    """
    stack: list[tuple[str, int, int]] = []
    for line_no, line in enumerate(split_lines(text), start=1):
        in_string = False
        for col, ch in enumerate(line, start=1):
            if in_string:
                in_string = ch != '"'
            elif ch == '"':
                in_string = True
            elif ch == "#" or line.startswith("//", col - 1):
                break
            elif ch in _PAIRS:
                stack.append((ch, line_no, col))
            elif ch in _CLOSERS and stack and stack[-1][0] == _CLOSERS[ch]:
                stack.pop()
    return stack[-1] if stack else None

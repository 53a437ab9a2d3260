"""The lexicon's one line scanner: code, strings and comments (``//`` or ``#`` outside a string),
as the parser's messages, the REPL's continuation lines and completion see them."""

import pytest

from dexlang.syntax.lexicon import bracket_balance, line_state, unclosed_bracket, without_comment


@pytest.mark.parametrize(
    ("line", "state", "kept", "balance"),
    [
        ("MOVE (1, 2) mm", "code", "MOVE (1, 2) mm", 0),
        ("grasp g { // a { comment", "comment", "grasp g { ", 1),
        ("x = 3 # (", "comment", "x = 3 ", 0),
        ('import "a#b//c.dex" (', "code", 'import "a#b//c.dex" (', 1),
        ('urdf "hands/(x', "string", 'urdf "hands/(x', 0),
        ('s = "" // "', "comment", 's = "" ', 0),
        ('f("a)", [1]) ]', "code", 'f("a)", [1]) ]', -1),
        ("", "code", "", 0),
        ("#", "comment", "", 0),
    ],
)
def test_line_scanner(line, state, kept, balance):
    assert line_state(line) == state
    assert without_comment(line) == kept
    assert bracket_balance(line) == balance


def test_unclosed_bracket_skips_strings_and_comments():
    text = 'object o {\n  name "{(" // )\n  at (1, 2,\n'
    assert unclosed_bracket(text) == ("(", 3, 6)
    assert unclosed_bracket(text + "3) mm\n}\n") is None
    assert unclosed_bracket('a = ")" # (\n') is None

"""One notion of line (``dexlang.source``): a line ends at "\\n" only, as Lark counts; carets sit
under the right characters of the right line whatever the line holds."""

from __future__ import annotations

import pytest

from dexlang.errors import SourceErrors
from dexlang.semantics import check_source
from dexlang.source import SHOWN_COLUMNS, line_text, printable, render_caret, split_lines
from dexlang.syntax import parse

#: Characters str.splitlines() splits at but Lark (and dexlang) does not: whitespace to the
#: grammar, and characters it refuses.
WHITESPACE_NOT_LINE_ENDS = ["\x0c", "\r"]
REFUSED_NOT_LINE_ENDS = ["\x0b", "\x1c", "\x1d", "\x1e", "\x85", "\u2028", "\u2029"]


def test_lines_end_at_line_feeds_only() -> None:
    text = "a\r\nb\x0cc\u2028d\re\n\nf"
    assert split_lines(text) == ["a", "b\x0cc\u2028d\re", "", "f"]
    assert [line_text(text, n) for n in range(6)] == [None, "a", "b\x0cc\u2028d\re", "", "f", None]
    assert split_lines("x\n") == ["x", ""]  # Lark's end of file is on the empty last line


@pytest.mark.parametrize("char", WHITESPACE_NOT_LINE_ENDS)
def test_an_error_after_whitespace_that_is_no_line_end_is_on_the_line_lark_counts(char: str) -> None:
    """The caret's line is the line Lark counted (issue 10: 307 fuzz cases showed another line)."""
    text = f"const a = 1 mm{char}const b = 2 mm\nconst c = 1 mm + 2 s\n"
    with pytest.raises(SourceErrors) as info:
        check_source(text, "l.dex")
    (err,) = info.value.errors
    assert (err.span.line, err.source_line) == (2, "const c = 1 mm + 2 s")
    assert err.render().splitlines()[1:3] == ["    const c = 1 mm + 2 s", "              ^^^^^^^^^^"]


@pytest.mark.parametrize("char", REFUSED_NOT_LINE_ENDS)
def test_a_refused_character_is_shown_inside_its_line(char: str) -> None:
    text = f"const a = 1 mm{char}const b = 2 mm\nconst c = 1 mm\n"
    with pytest.raises(SourceErrors) as info:
        parse(text, "l.dex")
    err = info.value.errors[0]
    assert (err.span.line, err.span.column, err.source_line) == (1, 15, f"const a = 1 mm{char}const b = 2 mm")
    assert err.message.startswith(f"unexpected character U+{ord(char):04X}")
    assert err.render().splitlines()[2] == " " * 18 + "^"


def test_a_syntax_error_on_a_line_with_a_form_feed() -> None:
    with pytest.raises(SourceErrors) as info:
        parse(
            "task main() {\x0c grasp g\nFREE_MOVE translate (0,0,-1) mm over 1 s force wieght\n}\n", "f.dex"
        )
    (err,) = info.value.errors
    assert err.render().splitlines()[:3] == [
        "f.dex:2:48: error: unexpected 'wieght'; expected 'box', 'none', 'spectrum', 'weight' or 'wrench'",
        "    FREE_MOVE translate (0,0,-1) mm over 1 s force wieght",
        "                                                   ^^^^^^",
    ]


def test_crlf_files_show_their_lines_without_the_carriage_return() -> None:
    with pytest.raises(SourceErrors) as info:
        check_source("const a = 1 mm\r\nconst b = a + 2 s\r\n", "crlf.dex")
    assert info.value.render().splitlines() == [
        "crlf.dex:2:11: error: cannot add a length (mm) and a time (s)",
        "    const b = a + 2 s",
        "              ^^^^^^^",
    ]


def test_an_invisible_character_is_named_and_drawn_in_one_column() -> None:
    with pytest.raises(SourceErrors) as info:
        parse("const a = 1\x0b + 2\n", "v.dex")
    assert info.value.render().splitlines() == [
        "v.dex:1:12: error: unexpected character U+000B; expected ')', '*', '+', ',', '-', '/', ';', ']' or ...",
        "    const a = 1\u240b + 2",
        "               ^",
        "hint: an invisible character (drawn as \u240b above) is not allowed here; "
        "words are separated by spaces, tabs and line feeds only",
    ]


@pytest.mark.parametrize(
    ("line", "column", "width", "shown", "carets"),
    [
        ("a\tb = c", 5, 1, "a b = c", "    ^"),  # a tab is one column, as before
        ("a\x0cb\x00c = d", 7, 1, "a\u240cb\u2400c = d", "      ^"),  # control pictures
        ("x\u2028y = z\x85", 3, 1, "x\u2424y = z\u2424", "  ^"),
        ("\u202eabc = d", 2, 3, "\ufffdabc = d", " ^^^"),  # a bidi override cannot reorder the line
        ("n = 中文 + 1", 8, 1, "n = 中文 + 1", "         ^"),  # wide characters take two columns
        ("n = 中文 + 1", 5, 2, "n = 中文 + 1", "    ^^^^"),
        ("e\u0301 = x", 4, 1, "e\u0301 = x", "  ^"),  # a combining accent takes none
        ("abc", 4, 1, "abc", "   ^"),  # the end of the line
    ],
)
def test_carets_line_up_under_what_is_drawn(
    line: str, column: int, width: int, shown: str, carets: str
) -> None:
    assert render_caret(line, column, width) == f"    {shown}\n    {carets}"


def test_a_very_long_line_is_cut_around_the_caret() -> None:
    line = " + ".join(f"{i} mm" for i in range(2000)) + " + 3 s"
    column = len(line) - 2
    text, carets = render_caret(line, column, 5).split("\n")
    assert len(text) <= SHOWN_COLUMNS + 8 and text.startswith("    ...")
    assert text[carets.index("^") :].startswith("3 s")
    assert carets.strip() == "^^^"  # the five carets stop at the end of the line


def test_printable_keeps_line_feeds_and_draws_the_rest() -> None:
    assert printable("no file '\x1b[31mred'\nnext") == "no file '\u241b[31mred'\nnext"


def test_rendered_messages_cannot_drive_the_terminal(tmp_path) -> None:
    with pytest.raises(SourceErrors) as info:
        check_source('use "\x1b[2Jgone.dex"\n', "m.dex", tmp_path)
    rendered = info.value.render()
    assert "\x1b" not in rendered and "\u241b[2Jgone.dex" in rendered

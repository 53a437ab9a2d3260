"""The unit names have one source, :data:`dexlang.dimensions.UNITS`: the lexicon derives its
list from it, and the grammar's ``_UNIT_NAME`` terminal spells out exactly its names, in order,
each read as a unit after a number (and nothing else is)."""

import re

import pytest

from dexlang.dimensions import UNITS, unit_value
from dexlang.errors import SourceErrors
from dexlang.resources import grammar_dir
from dexlang.syntax import ast
from dexlang.syntax.lexicon import UNIT_NAMES
from dexlang.syntax.parser import parse_expression


def _grammar_units() -> list[str]:
    grammar = (grammar_dir() / "dexlang.lark").read_text(encoding="utf-8")
    found = re.findall(r"^_UNIT_NAME: /\(([^)]*)\)", grammar, flags=re.MULTILINE)
    assert len(found) == 1, "one _UNIT_NAME terminal"
    return found[0].split("|")


def test_the_lexicon_is_the_unit_table():
    assert tuple(UNITS) == UNIT_NAMES


def test_the_grammar_terminal_is_the_unit_table_exactly():
    assert _grammar_units() == list(UNITS)


@pytest.mark.parametrize("unit", list(UNITS))
def test_every_unit_of_the_table_is_read_as_a_unit(unit):
    number = parse_expression(f"3 {unit}")
    assert isinstance(number, ast.Number)
    assert (number.value, number.unit) == (3.0, unit)
    assert unit_value(unit) == UNITS[unit]


def test_a_word_outside_the_table_is_not_a_unit():
    with pytest.raises(SourceErrors) as err:
        parse_expression("3 km")
    assert str(err.value) == (
        "<expr>:1:3: error: unexpected 'km'\n"
        "    3 km\n"
        "      ^^\n"
        "hint: 'km' is not a unit; units are: um mm cm m deg rad ms s min mN N kN mg g kg"
    )

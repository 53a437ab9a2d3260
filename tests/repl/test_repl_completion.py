"""Tab completion: keywords from the grammar, names in scope, units, stdlib modules, commands."""

from __future__ import annotations

from prompt_toolkit.completion import CompleteEvent
from prompt_toolkit.document import Document

from dexlang.repl.completion import COMMANDS, DexCompleter, candidates, keywords, stdlib_modules
from dexlang.syntax.lexicon import UNIT_NAMES

NAMES = ["peg", "peg_radius", "tripod", "approach", "f1", "f2", "sqrt"]


def names() -> list[str]:
    return NAMES


def test_keywords_come_from_the_grammar() -> None:
    words = keywords()
    for word in (
        "FREE_MOVE",
        "GUARDED_MOVE",
        "COMPLIANT_MOVE",
        "translate",
        "rotate",
        "screw",
        "until",
        "stiffness",
        "grasp",
        "task",
        "repeat",
        "hemisphere",
        "spectrum",
        "use",
    ):
        assert word in words


def test_stdlib_modules_are_dotted_paths() -> None:
    assert "hands.karlsruhe" in stdlib_modules()


def test_move_keywords_complete() -> None:
    assert candidates("GU", names) == ("GU", ["GUARDED_MOVE"])
    assert candidates("  FREE", names) == ("FREE", ["FREE_MOVE"])


def test_names_in_scope_complete_after_keywords() -> None:
    assert candidates("grasp tri", names) == ("tri", ["tripod"])
    assert candidates("peg", names) == ("peg", ["peg_radius"])
    prefix, found = candidates("ap", names)
    assert prefix == "ap" and found == ["approach"]
    prefix, found = candidates("  s", names)
    assert "screw" in found and "sqrt" in found and "s" not in found


def test_units_complete_after_a_number() -> None:
    assert candidates("translate (0, 0, 1) m", names) == ("m", ["mN", "mg", "min", "mm", "ms"])
    prefix, found = candidates("over 2 ", names)
    assert prefix == "" and found == sorted(UNIT_NAMES)
    assert candidates("at 10 mm/s step 5 m", names)[1] == ["mN", "mg", "min", "mm", "ms"]


def test_a_name_ending_in_a_digit_is_not_a_number() -> None:
    assert candidates("contact f", names)[1][-2:] == ["f1", "f2"]
    assert candidates("contact f1", names) == ("f1", [])


def test_stdlib_modules_complete_after_use() -> None:
    assert candidates("use hands.k", names) == ("hands.k", ["hands.karlsruhe"])
    _prefix, found = candidates("use ", names)
    assert "hands.karlsruhe" in found


def test_commands_complete_at_the_line_start() -> None:
    assert candidates(":sh", names) == (":sh", [":show"])
    assert candidates(":", names)[1] == sorted(COMMANDS)
    assert candidates(":load progr", names) == ("", [])


def test_prompt_toolkit_completer_replaces_the_word() -> None:
    completer = DexCompleter(names)
    doc = Document("grasp tri", cursor_position=9)
    completions = list(completer.get_completions(doc, CompleteEvent(completion_requested=True)))
    assert [(c.text, c.start_position) for c in completions] == [("tripod", -3)]


def test_keywords_follow_a_bracket_when_no_unit_fits() -> None:
    assert candidates("translate (0, 0, 1) mm i", names) == ("i", ["in", "into"])

"""The native tests' own machinery: annotations are read as documented, every distinct message
of the check files is a golden one, and rendering matches the annotations' columns."""

from __future__ import annotations

from pathlib import Path

import pytest

from dexlang.errors import SourceErrors
from dexlang.semantics import check_file

from .conftest import Expected, read_annotations

HERE = Path(__file__).resolve().parent


def test_annotations_are_read_with_their_targets_hints_and_notes() -> None:
    text = "a  //~ error at 3-5: first\n//~ hint: fix it in {file}\nb\n//~^ error: second\n//~ note: n1\n//~ plan: ok"
    expected = read_annotations(text, Path("t.dex"), "t.dex")
    assert expected == Expected(
        diagnostics=[(1, "3-5", "first", "fix it in t.dex", ()), (3, None, "second", None, ("n1",))],
        status="ok",
    )


@pytest.mark.parametrize("text", ["x //~ eror: typo", "//~ hint: no error before it"])
def test_a_malformed_annotation_is_refused(text: str) -> None:
    with pytest.raises(ValueError, match=r"t\.dex:1"):
        read_annotations(text, Path("t.dex"), "t.dex")


def test_the_check_files_hold_at_least_fifteen_distinct_messages() -> None:
    messages = {
        diagnostic[2]
        for path in (HERE / "check").glob("*.dex")
        for diagnostic in read_annotations(path.read_text(encoding="utf-8"), path, path.name).diagnostics
    }
    assert len(messages) >= 15


def test_the_caret_is_drawn_under_the_annotated_columns() -> None:
    path = HERE / "check" / "interval_order.dex"
    with pytest.raises(SourceErrors) as info:
        check_file(path)
    _, source, caret, *_ = info.value.render().split("\n")
    ((line, at, *_),) = read_annotations(path.read_text(encoding="utf-8"), path, path.name).diagnostics
    start, end = (int(c) for c in at.split("-"))
    assert caret == " " * (4 + start - 1) + "^" * (end - start)
    assert source.startswith("    " + path.read_text(encoding="utf-8").split("\n")[line - 1][:20])

"""What the READMEs show is true: every ``dex`` program block checks clean as written, and every
shipped program is in the programs table (issue 14)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest

from dexlang.compiler import compile_file, compile_source
from dexlang.semantics import check_source

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", ROOT / "programs" / "README.md"]


def dex_blocks(path: Path) -> list[str]:
    return re.findall(r"^```dex\n(.*?)^```$", path.read_text(encoding="utf-8"), flags=re.M | re.S)


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_dex_block_checks_clean_as_written(doc: Path) -> None:
    blocks = dex_blocks(doc)
    for text in blocks:
        # as if the block were a file in programs/ (relative paths resolve there)
        check_source(text, str(ROOT / "programs" / f"{doc.stem}_block.dex"), ROOT / "programs")
    if doc.name == "README.md" and doc.parent == ROOT:
        assert blocks, "the tour shows a real program"


def _without_places(data: Any) -> Any:
    """Compiled JSON without what says where it was written (spans, file names)."""
    if isinstance(data, dict):
        return {k: _without_places(v) for k, v in data.items() if k not in ("span", "file", "sources")}
    if isinstance(data, list):
        return [_without_places(v) for v in data]
    return data


def test_the_tours_program_is_the_shipped_one() -> None:
    """The tour writes the sec. 7 task more briefly; compiled, it is the shipped program."""
    (tour,) = [block for block in dex_blocks(ROOT / "README.md") if "\nrun " in block]
    shown = compile_source(tour, "README.md", ROOT / "programs").to_json()
    shipped = compile_file(ROOT / "programs" / "peg_in_hole.dex").to_json()
    assert _without_places(shown) == _without_places(shipped)


def test_every_shipped_program_is_in_the_programs_table() -> None:
    table = (ROOT / "programs" / "README.md").read_text(encoding="utf-8")
    listed = set(re.findall(r"^\| `([^`]+\.dex)` \|", table, flags=re.M))
    shipped = {str(p.relative_to(ROOT / "programs")) for p in (ROOT / "programs").rglob("*.dex")}
    assert shipped == listed

"""The ``dex run`` table (dexlang.runtime.report) against golden text: numbers and units in
separate columns, events timed from the move's start and wrapped under their move, a move that
failed at its first step shown as failed, the legend; through the command line too.

The golden files are tests/runtime/golden/*.txt; after a deliberate change of the table, run
with DEXLANG_UPDATE_GOLDEN=1 once to rewrite them, and read the diff."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from dexlang.compiler import compile_file
from dexlang.runtime import plan_program
from dexlang.runtime.report import legend, summary_table

ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = Path(__file__).parent / "programs"
GOLDEN = Path(__file__).parent / "golden"
PEG = ROOT / "programs" / "peg_in_hole.dex"


def golden(name: str, text: str) -> None:
    path = GOLDEN / name
    if os.environ.get("DEXLANG_UPDATE_GOLDEN") == "1":
        path.write_text(text + "\n", encoding="utf-8")
    assert text + "\n" == path.read_text(encoding="utf-8"), f"{name} differs from the golden text"


@pytest.mark.parametrize(
    ("path", "name"),
    [
        (PEG, "peg_in_hole.txt"),
        (PROGRAMS / "press_twice.dex", "press_twice.txt"),
        (PROGRAMS / "regrasp_pair.dex", "regrasp_pair.txt"),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_the_table_is_the_golden_one(path, name):
    golden(name, summary_table(plan_program(compile_file(path))))


@pytest.mark.slow
def test_an_infeasible_plan_says_which_moves_and_why(tmp_path):
    variant = tmp_path / "slippery.dex"
    variant.write_text(PEG.read_text().replace("model PF mu 0.4 fmax 10 N", "model PF mu 0.05 fmax 10 N"))
    shutil.copytree(ROOT / "programs" / "lib", tmp_path / "lib")
    golden("slippery.txt", summary_table(plan_program(compile_file(variant))))


def test_a_move_that_failed_at_its_first_step_has_no_numbers_and_says_failed():
    plan = plan_program(compile_file(PROGRAMS / "press_twice.dex"))
    failed = plan.moves[1]
    assert failed.steps == 0 and failed.least_margin == float("inf")
    row = next(line for line in summary_table(plan).splitlines() if line.startswith("1 "))
    assert row.split() == ["1", "GUARDED_MOVE", "23", "-", "-", "-", "-", "-", "failed"]
    assert "inf" not in summary_table(plan)


def test_numbers_are_never_cut_on_a_narrow_screen():
    """Narrower than its columns, the table keeps them whole (the terminal wraps the lines)."""
    plan = plan_program(compile_file(PEG))
    narrow = summary_table(plan, width=50)
    assert "…" not in narrow and "3.3168" in narrow and "COMPLIANT_MOVE" in narrow
    assert max(len(line) for line in narrow.splitlines()) == 81  # the columns' own width


def test_the_legend_explains_margin_and_the_lambda_basis():
    plan = plan_program(compile_file(PEG))
    text = legend(plan)
    assert text.startswith("legend: least margin = the grip forces' least distance (N) to a force limit")
    assert "lambda basis pairwise-squeeze = the internal forces as squeezes between pairs of contacts" in text


@pytest.mark.slow
def test_dex_run_prints_the_table_under_its_headline():
    result = subprocess.run(
        [sys.executable, "-m", "dexlang", "run", "programs/peg_in_hole.dex"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "COLUMNS": "100"},
    )
    assert result.returncode == 0, result.stderr
    head, *table = result.stdout.rstrip("\n").splitlines()
    assert (
        head
        == "programs/peg_in_hole.dex: 513 steps, 3 of 3 moves, method lp, lambda basis pairwise-squeeze: ok"
    )
    assert "\n".join(table) + "\n" == (GOLDEN / "peg_in_hole.txt").read_text(encoding="utf-8")
    assert (
        "planning (lp)" not in result.stderr and "\x1b" not in result.stdout
    )  # no bar, no colour off a terminal


def test_the_readme_shows_the_table_as_dex_run_prints_it():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    headline = (
        "programs/peg_in_hole.dex: 513 steps, 3 of 3 moves, method lp, lambda basis pairwise-squeeze: ok\n"
    )
    assert headline + (GOLDEN / "peg_in_hole.txt").read_text(encoding="utf-8") in readme

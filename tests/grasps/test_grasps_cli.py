"""``dex grasps`` and ``dex run`` on a program with an open grasp: table, JSON, figure, errors."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from grasps_testlib import CHOICE, PEG
from PIL import Image

from dexlang.cli import main
from dexlang.grasps.report import GRASPS_FORMAT, ranking_table, search_to_json


@pytest.mark.slow
def test_the_table_ranks_the_top_with_where_they_bind(choice_search: Any) -> None:
    lines = ranking_table(choice_search, 3).splitlines()
    assert re.fullmatch(
        r".*peg_grasp_choice\.dex: 48 candidates \(seed 0\), \d+ evaluated, \d+ planned in full, method lp",
        lines[0],
    )
    assert lines[1].split() == [
        "rank", "task", "margin", "status", "binds", "at", "closest", "joint", "limit", "closest", "torque", "limit",
    ]  # fmt: skip
    rows = [line for line in lines if re.match(r"\s+\d+\s+\S+ N\s+(ok|infeasible)", line)]
    assert [int(r.split()[0]) for r in rows] == [1, 2, 3]
    best = choice_search.best
    assert f"{best.planned.margin:.4g} N  ok" in rows[0]
    assert f"move {best.planned.binding['move']} step {best.planned.binding['step']}:" in rows[0]
    assert lines[lines.index(rows[0]) + 1].strip().startswith("tripod: f1 side(")
    assert lines[-1] == "rejected: screen 1 (not pursued; most: the grip cannot balance the external wrench)"


@pytest.mark.slow
def test_the_json_has_every_candidate_in_si(choice_search: Any) -> None:
    data = search_to_json(choice_search)
    json.dumps(data, allow_nan=False)
    assert data["format"] == GRASPS_FORMAT and data["units"] == "SI"
    assert len(data["candidates"]) == len(choice_search.candidates)
    assert data["ranking"][0] == choice_search.best.index
    assert data["space"]["choices"] == [["tripod", "pinch"]]
    assert data["space"]["ranges"][0] == {
        "grasp": "tripod",
        "finger": "f1",
        "parameter": 0,
        "lo": pytest.approx(np.radians(70)),
        "hi": pytest.approx(np.radians(130)),
        "quantity": "angle",
    }
    best = data["candidates"][data["ranking"][0]]
    assert best["status"] == "ok" and best["stage"] == "plan"
    assert best["margin"] == choice_search.best.planned.margin
    assert best["joint_limit"]["finger"] in ("f1", "f2", "f3") and best["joint_limit"]["margin"] > 0
    assert best["torque_limit"]["margin"] > 0 and best["rolling"]["margin"] is not None
    rejected = [c for c in data["candidates"] if c["status"] == "rejected"]
    assert rejected and all(c["rejected"] and c["step"] is not None for c in rejected)
    assert set(data["timings"]["screen"]) == {"wall", "cpu"}


@pytest.mark.slow
def test_dex_grasps_prints_the_ranking_and_writes_json_and_the_figure(tmp_path: Path, capsys: Any) -> None:
    out, figures = tmp_path / "grasps.json", tmp_path / "figures"
    argv = [
        "grasps",
        str(CHOICE),
        "--candidates",
        "8",
        "--top",
        "2",
        "--json",
        str(out),
        "--plot",
        str(figures),
    ]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "8 candidates (seed 0)" in text and re.search(r"^\s+1\s+\S+ N\s+ok", text, re.M)
    assert f"wrote {out}" in text and f"wrote {figures / 'grasps_margin.png'}" in text
    data = json.loads(out.read_text())
    assert data["settings"]["candidates"] == 8 and len(data["ranking"]) >= 2
    image = np.asarray(Image.open(figures / "grasps_margin.png").convert("RGB"), dtype=float)
    assert image.shape[0] > 400 and image.shape[1] > 800 and image.std() > 10


@pytest.mark.slow
def test_a_program_without_ranges_ranks_its_own_grasp(capsys: Any) -> None:
    assert main(["grasps", str(PEG), "--candidates", "4", "--top", "1"]) == 0
    text = capsys.readouterr().out
    assert "nothing to choose (no contact range, no 'grasp best of'): the program's own grasp" in text
    assert "4 candidates (seed 0), 1 evaluated, 1 planned in full" in text


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--candidates", "0"], "argument --candidates: expected at least 1, got 0"),
        (["--top", "two"], "argument --top: expected a whole number, got 'two'"),
        (["--json", "."], "--json .: is a folder, not a file"),  # as dex run says it (dexlang.paths)
    ],
)
def test_usage_errors(args: list[str], message: str, capsys: Any) -> None:
    assert main(["grasps", str(CHOICE), *args]) == 2
    assert capsys.readouterr().err.startswith(f"error: {message}")


@pytest.mark.slow
def test_dex_run_plans_with_the_best_grasp_and_records_it(tmp_path: Path, capsys: Any) -> None:
    out = tmp_path / "plan.json"
    assert main(["run", str(CHOICE), "--candidates", "8", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    chosen = re.search(
        r"^grasp chosen: (tripod: .*): task margin (\S+) N, the best of 8 candidates", text, re.M
    )
    assert chosen is not None
    data = json.loads(out.read_text())
    record = data["grasp_choice"]
    assert record["choices"] == [{"options": ["tripod", "pinch"], "chosen": "tripod"}]
    assert record["task_margin"] == min(s["margin"] for s in data["steps"])
    assert f"{record['task_margin']:.4g}" == chosen.group(2)
    lo = np.radians([70, 190, 310])
    for k, contact in enumerate(record["grasps"]["tripod"]):
        angle, height = contact["params"]
        assert lo[k] <= angle <= lo[k] + np.radians(60) and -0.002 <= height <= 0.012
        assert data["steps"][0]["contacts"][k]["xi"] == pytest.approx(contact["params"], abs=1e-9)
    assert data["moves"][0]["grasp"] == "tripod"


def test_the_command_line_registers_grasps_without_numerics() -> None:
    code = (
        "import sys; from dexlang.cli import build_parser; build_parser(); "
        "heavy = [m for m in ('numpy', 'scipy', 'pinocchio') if m in sys.modules]; "
        "sys.exit(f'imported {heavy}' if heavy else 0)"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_when_no_candidate_can_reach_every_one_is_rejected_at_reach(tmp_path: Path, capsys: Any) -> None:
    text = CHOICE.read_text().replace("side([70, 130] deg, [-2, 12] mm)", "side([70, 130] deg, [25, 35] mm)")
    program = tmp_path / "unreachable.dex"
    program.write_text(text.replace("grasp best of tripod, pinch", "grasp tripod"))
    out = tmp_path / "grasps.json"
    assert main(["grasps", str(program), "--candidates", "16", "--top", "2", "--json", str(out)]) == 1
    captured = capsys.readouterr()
    assert f"{program}: no candidate carries the task within every limit" in captured.err
    data = json.loads(out.read_text())
    sampled = [c for c in data["candidates"] if c["origin"] == "sample"]
    assert len(sampled) == 16
    assert all(c["status"] == "rejected" and c["stage"] == "reach" for c in sampled)
    assert data["rejections"]["reach"] == 16
    (nominal,) = [c for c in data["candidates"] if c["origin"] == "nominal"]
    assert nominal["status"] == "failed" and nominal["rejected"].startswith("f1: contact out of reach")
    assert "rejected: reach 16 (most: f1 cannot reach its contact" in captured.out


@pytest.mark.slow
def test_on_a_dask_cluster_the_search_finds_what_it_finds_here(tmp_path: Path, capsys: Any) -> None:
    """--workers 2 (dex sweep's embedded cluster): the same candidates, margins and ranking."""
    here, there = tmp_path / "here.json", tmp_path / "there.json"
    common = ["grasps", str(CHOICE), "--candidates", "12", "--top", "2", "--seed", "3"]
    assert main([*common, "--json", str(here)]) == 0
    assert main([*common, "--json", str(there), "--workers", "2", "--dashboard", "127.0.0.1:0"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^dex grasps: candidates of .* on 2 worker thread\(s\)", out, re.M)
    a, b = json.loads(here.read_text()), json.loads(there.read_text())
    assert a["ranking"] == b["ranking"]
    keys = ("text", "status", "stage", "rejected", "margin")
    for x, y in zip(a["candidates"], b["candidates"], strict=True):
        assert [x[k] for k in keys] == [y[k] for k in keys]

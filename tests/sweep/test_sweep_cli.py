"""``dex sweep`` usage errors (exit 2) and program errors (exit 1): golden messages, all
found before any cluster starts (these tests start none)."""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import pytest
from sweep_testlib import QUICK

from dexlang.cli import main

Q = str(QUICK)
NAMES = (
    "parameter 'depth' (a length (mm)), constant 'err_phi' (an angle (deg)), constant 'err_x' (a length (mm)), "
    "constant 'hole_mu' (a plain number), constant 'mu' (a plain number)"
)


def _run(*args: str) -> tuple[int, str]:
    err = io.StringIO()
    status = main(["sweep", *args], stderr=err)
    return status, err.getvalue()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((Q,), "error: dex sweep: give at least one --param NAME=LO..HI:N"),
        (
            (Q, "--param", "err_y=-1mm..1mm:3"),
            "error: --param err_y=-1mm..1mm:3: the program has no constant or run-task parameter 'err_y'\n"
            f"hint: did you mean 'err_x'? it has: {NAMES}",
        ),
        (
            (Q, "--param", "err_x=-1deg..1deg:3"),
            "error: --param err_x=-1deg..1deg:3: constant 'err_x' (a length (mm)) cannot take an angle (deg)",
        ),
        (
            (Q, "--param", "mu=0.2..0.6:3", "--set", "depth=3"),
            "error: --set depth=3: parameter 'depth' (a length (mm)) cannot take a plain number\n"
            "hint: add a unit, e.g. 5 mm",
        ),
        (
            (Q, "--param", "mu=0.2..0.6:3", "--param", "mu=0.1..0.2:2"),
            "error: 'mu' is given twice (--param and --set name one value each)",
        ),
        (
            (Q, "--param", "mu=0.2..0.6:3", "--set", "mu=0.3"),
            "error: 'mu' is given twice (--param and --set name one value each)",
        ),
        ((Q, "--param", "mu=0.2..0.6:3", "--samples", "0"), "error: --samples: N must be at least 1"),
        (
            (Q, "--param", "mu=0.2..0.6:3", "--seed", "4"),
            "error: --seed draws the points of --samples; give --samples N too",
        ),
        ((Q, "--param", "mu=0.2..0.6:3", "--workers", "0"), "error: --workers: N must be at least 1"),
        (
            (Q, "--param", "mu=0.2..0.6:3", "--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"),
            "error: --workers sizes the embedded cluster; an existing one (--scheduler) has its own",
        ),
        (
            (
                Q,
                "--param",
                "mu=0.2..0.6:3",
                "--param",
                "depth=1mm..2mm:2",
                "--param",
                "hole_mu=0.1..0.2:2",
                "--plot",
                "f",
            ),
            "error: --plot draws the margin over one or two parameters; this sweep has 3\n"
            "hint: read the results file into your own plots",
        ),
        (("missing.dex", "--param", "mu=0.2..0.6:3"), "error: no such file: missing.dex"),
        (
            (Q, "--param", "mu=0.2..0.6:3", "--plot", "README.md/figs"),
            "error: --plot README.md/figs: cannot make the folder (Not a directory)",
        ),
        (
            (Q, "--param", "mu=0.2..0.6:3", "--out", "r.csv"),
            "error: --out r.csv: the results file must end in .parquet or .jsonl",
        ),
        (
            (Q, "--param", "mu=-0.5..0.6:2", "--param", "depth=10mm..20mm:2"),
            "error: --param mu=-0.5..0.6:2, --param depth=10mm..20mm:2: the program does not check at "
            f"mu = -0.5, depth = 10 mm:\n{QUICK.relative_to(Path.cwd())}:24:49: error: the friction coefficient "
            "mu must be positive, got -0.5\n"
            "      contact f1 on side(90 deg, 5 mm)  model PF mu mu fmax 10 N\n"
            "                                                    ^^\n",
        ),
    ],
)
def test_usage_errors(
    args: tuple[str, ...], message: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(Path(__file__).resolve().parents[2])
    if "--out" not in args:
        args = (*args, "--out", str(tmp_path / "r.jsonl"))
    status, err = _run(*args)
    assert status == 2
    if message.endswith("\n"):  # the first lines of a longer message
        assert err.startswith(message)
    else:
        assert err.rstrip("\n") == message
    assert not (tmp_path / "r.jsonl").exists()


def test_program_errors_exit_1(tmp_path: Path) -> None:
    (tmp_path / "bad.dex").write_text("use hands.karlsruhe\nconst x = 5 mm + 2 s\n")
    (tmp_path / "lib.dex").write_text("const x = 5 mm\n")
    status, err = _run(str(tmp_path / "bad.dex"), "--param", "x=1..2:2", "--out", str(tmp_path / "r.jsonl"))
    assert status == 1
    assert err.splitlines()[0].endswith("bad.dex:2:11: error: cannot add a length (mm) and a time (s)")
    status, err = _run(
        str(tmp_path / "lib.dex"), "--param", "x=1mm..2mm:2", "--out", str(tmp_path / "r.jsonl")
    )
    assert status == 1
    assert err.splitlines()[0].endswith(
        "lib.dex:1:1: error: this file has no 'run': it is a library, there is nothing to sweep"
    )


@pytest.mark.slow
def test_an_unreachable_scheduler_is_a_usage_error(tmp_path: Path) -> None:
    status, err = _run(
        Q, "--param", "mu=0.2..0.6:2", "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path / "r.jsonl")
    )
    assert status == 2
    assert err == "error: --scheduler tcp://127.0.0.1:9: cannot reach the scheduler (Connection refused)\n"
    status, err = _run(
        Q, "--param", "mu=0.2..0.6:2", "--scheduler", "tcp://localhost", "--out", str(tmp_path / "r.jsonl")
    )
    assert status == 2
    assert err == "error: --scheduler tcp://localhost: expected tcp://HOST:PORT, e.g. tcp://127.0.0.1:8786\n"
    assert not (tmp_path / "r.jsonl").exists()


def test_dex_check_imports_no_dask_nor_numpy() -> None:
    heavy = "('dask', 'distributed', 'numpy', 'pyarrow')"
    code = f"import sys, dexlang.cli; print(sorted(m for m in {heavy} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"

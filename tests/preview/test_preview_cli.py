"""``dex preview``: the subcommand's options, the URL it prints, loopback binding, --record."""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

from dexlang.preview.cli import add_parser, run_preview

ROOT = Path(__file__).resolve().parents[2]
PEG = "programs/peg_in_hole.dex"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="dex")
    add_parser(parser.add_subparsers(dest="command"))
    return parser


def test_defaults_are_loopback_port_8080_and_lp() -> None:
    args = _parser().parse_args(["preview", PEG])
    assert (args.host, args.port, args.record, args.method) == ("127.0.0.1", 8080, None, "lp")
    assert args.handler is run_preview
    args = _parser().parse_args(
        ["preview", PEG, "--port", "9000", "--host", "0.0.0.0", "--method", "hooke-jeeves"]
    )
    assert (args.host, args.port, args.method) == ("0.0.0.0", 9000, "hooke-jeeves")


def _listening_addresses(port: int) -> set[str]:
    """Local IPv4 addresses (hex, /proc/net/tcp form) listening on ``port``."""
    found = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        address, hex_port = local.split(":")
        if int(hex_port, 16) == port and state == "0A":  # 0A = LISTEN
            found.add(address)
    return found


@pytest.mark.slow
def test_dex_preview_prints_the_url_and_binds_loopback() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "dexlang", "preview", PEG, "--port", "0"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert line.startswith(f"dexlang preview of {PEG}: http://127.0.0.1:"), line + proc.stderr.read()
        url = line.split(": ", 1)[1].strip()
        port = int(url.rstrip("/").rsplit(":", 1)[1])
        assert _listening_addresses(port) == {"0100007F"}  # 127.0.0.1 only, not 0.0.0.0
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200
            assert b"Viser" in page.read()
    finally:
        proc.send_signal(signal.SIGTERM)
        _out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err


@pytest.mark.slow
def test_dex_preview_record_writes_a_file_and_exits(tmp_path: Path) -> None:
    out = tmp_path / "peg.viser"
    done = subprocess.run(
        [sys.executable, "-m", "dexlang", "preview", PEG, "--port", "0", "--record", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"wrote {out} (")
    assert out.stat().st_size > 10_000


def test_dex_preview_usage_errors() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "dexlang", "preview", PEG, "--method", "fastest"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    assert "fastest" in done.stderr


@pytest.mark.slow
@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--port", "70000"], "port 70000 is not a TCP port (0-65535)"),
        (["--host", "10.255.255.1"], "cannot listen on host '10.255.255.1'"),
    ],
)
def test_dex_preview_refuses_what_it_cannot_listen_on(option, message) -> None:
    """A bad port or an interface the machine lacks is a usage error, not a hang."""
    done = subprocess.run(
        [sys.executable, "-m", "dexlang", "preview", PEG, *option],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr


TABLE = "programs/table_approach.dex"


def _dex(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "dexlang", *args], cwd=cwd, capture_output=True, text=True, timeout=180
    )


@pytest.fixture(scope="module")
def table_plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The plan file ``dex run --json`` writes for programs/table_approach.dex."""
    out = tmp_path_factory.mktemp("plans") / "table.json"
    done = _dex("run", TABLE, "--json", str(out))
    assert done.returncode == 0, done.stderr
    return out


@pytest.mark.slow
def test_a_plan_file_is_shown_as_it_was_planned(table_plan: Path, tmp_path: Path) -> None:
    """``dex preview PLAN.json`` shows the plan read back, not planned again: the preview's
    fingertips at each step are the plan file's; the hand comes from the program it records."""
    import json

    import numpy as np

    from dexlang.preview.cli import plan_file_for_preview
    from dexlang.preview.server import start_preview

    data = json.loads(table_plan.read_text())
    assert data["program"] == TABLE  # relative to the folder dex ran in
    plan, program, hand = plan_file_for_preview(str(table_plan), str(ROOT / TABLE))
    assert plan.step_count == len(data["steps"]) and program.hand.name == data["hand"]["name"]
    preview = start_preview(plan, program, hand, port=0)
    try:
        for step in (0, plan.step_count // 2, plan.step_count - 1):
            preview.set_step(step)
            shown = [preview.node_pose(f"/hand/{f}/tip")[1] for f in preview.view.finger_names]
            want = [f["position"] for f in data["steps"][step]["fingertips"]]
            np.testing.assert_allclose(shown, want, atol=1e-12)
    finally:
        preview.stop()
    out = tmp_path / "table.viser"
    done = _dex("preview", str(table_plan), "--record", str(out))
    assert done.returncode == 0, done.stderr
    assert done.stdout == f"wrote {out} ({len(data['steps'])} steps)\n"


@pytest.mark.slow
def test_a_plan_files_program_must_be_found_and_hold_its_hand(table_plan: Path, tmp_path: Path) -> None:
    """A plan whose program has moved says so (exit 1, before any server starts); --program
    points at it; a program with another hand is refused; --program with a .dex FILE is a
    usage error (exit 2)."""
    import json

    from dexlang.errors import DexError
    from dexlang.preview.cli import plan_file_for_preview

    moved = tmp_path / "moved.json"
    moved.write_text(json.dumps(dict(json.loads(table_plan.read_text()), program="gone/table.dex")))
    done = _dex("preview", str(moved), "--port", "0")
    assert (done.returncode, done.stderr) == (
        1,
        f"error: {moved}: the plan's program 'gone/table.dex' is not found; give the program it was "
        "made from with --program FILE\n",
    )
    plan, program, _ = plan_file_for_preview(moved, str(ROOT / TABLE))
    assert plan.program == "gone/table.dex" and Path(program.file).resolve() == (ROOT / TABLE).resolve()
    ball = str(ROOT / "programs" / "urdf_hand_ball.dex")
    with pytest.raises(DexError) as refused:
        plan_file_for_preview(table_plan, ball)
    message = str(refused.value)
    assert message.startswith(
        f"{table_plan}: the plan was made for hand 'karlsruhe' (fingers f1, f2, f3), but {ball} defines hand "
    ), message
    assert message.endswith("give the program the plan was made from with --program FILE")
    done = _dex("preview", TABLE, "--program", TABLE, "--port", "0")
    assert done.returncode == 2
    assert "--program is for a plan file (.json): a .dex FILE is its own program" in done.stderr

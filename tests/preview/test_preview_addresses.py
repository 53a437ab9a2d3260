"""``dex preview`` says where it really listens: the bound address (IPv6 in brackets), a warning
beyond loopback, and a note when the port asked for was busy (issue 10).  Real servers, real
sockets, a short real plan."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

from dexlang.preview.server import is_loopback

PROGRAM = (
    "use hands.karlsruhe\nobject peg { cylinder radius 9 mm length 120 mm mass 50 g at (0, 0, -160) mm }\n"
    "grasp g {\n  contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N\n"
    "  contact f2 on side(210 deg, 0 mm) model PF mu 0.4 fmax 5 N\n"
    "  contact f3 on side(330 deg, 0 mm) model PF mu 0.4 fmax 5 N\n}\n"
    "task main() { grasp g\n FREE_MOVE translate (0, 0, -1) mm over 0.05 s force weight }\nrun main()\n"
)


def _ipv6_loopback() -> bool:
    try:
        with socket.socket(socket.AF_INET6, socket.SOCK_STREAM) as probe:
            probe.bind(("::1", 0))
    except OSError:
        return False
    return True


def preview(tmp_path: Path, *options: str) -> tuple[str, str]:
    """Start ``dex preview``, read its URL line, fetch the page, stop it: (URL line, stderr)."""
    (tmp_path / "p.dex").write_text(PROGRAM)
    proc = subprocess.Popen(
        [sys.executable, "-m", "dexlang", "preview", "p.dex", *options],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert line.startswith("dexlang preview of p.dex: http://"), line + (
            proc.stderr.read() if proc.stderr else ""
        )
        url = line.split(": ", 1)[1].strip()
        local = url.replace("0.0.0.0", "127.0.0.1").replace("[::]", "[::1]")
        with urllib.request.urlopen(local, timeout=10) as page:
            assert page.status == 200
    finally:
        proc.send_signal(signal.SIGTERM)
        _out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0 and "Traceback" not in err, err
    return line.strip(), err


def test_loopback_hosts() -> None:
    assert is_loopback("127.0.0.1") and is_loopback("localhost") and is_loopback("::1")
    assert not is_loopback("0.0.0.0") and not is_loopback("::") and not is_loopback("")
    assert not is_loopback("no-such-host.invalid")


@pytest.mark.slow
def test_every_interface_is_printed_as_such_and_warned_about(tmp_path: Path) -> None:
    """`--host 0.0.0.0` listened everywhere but printed http://127.0.0.1:PORT/."""
    line, err = preview(tmp_path, "--host", "0.0.0.0", "--port", "0")
    port = int(line.rsplit(":", 1)[1].rstrip("/"))
    assert line == f"dexlang preview of p.dex: http://0.0.0.0:{port}/"
    assert (
        f"warning: the preview listens on every network interface (0.0.0.0): anyone who can reach this "
        f"machine on port {port} can see the plan; on this machine open http://127.0.0.1:{port}/"
    ) in err.splitlines()


@pytest.mark.slow
@pytest.mark.skipif(not _ipv6_loopback(), reason="no IPv6 loopback on this machine")
def test_an_ipv6_address_is_printed_in_brackets(tmp_path: Path) -> None:
    """`--host ::1` printed http://::1:PORT/."""
    line, err = preview(tmp_path, "--host", "::1", "--port", "0")
    assert line.startswith("dexlang preview of p.dex: http://[::1]:")
    assert "warning" not in err


@pytest.mark.slow
def test_a_busy_port_is_said_to_be_busy(tmp_path: Path) -> None:
    """A busy port silently moved to another."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        taken = busy.getsockname()[1]
        line, err = preview(tmp_path, "--port", str(taken))
    port = int(line.rsplit(":", 1)[1].rstrip("/"))
    assert port != taken and line == f"dexlang preview of p.dex: http://127.0.0.1:{port}/"
    assert f"note: port {taken} is in use; the preview took port {port}" in err.splitlines()
    assert "warning" not in err

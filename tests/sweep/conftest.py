"""Fixtures of the sweep tests: a real Dask cluster started as separate ``dask scheduler``
and ``dask worker`` processes on loopback.  The helpers live in ``sweep_testlib.py`` beside
this file, which is put on ``sys.path`` here."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

DASK = Path(sys.executable).with_name("dask")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stop(process: subprocess.Popen[bytes]) -> None:
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """``dask scheduler`` and ``dask worker`` (two worker processes of one thread, each
    under a nanny) as separate processes on 127.0.0.1; yields the scheduler's address."""
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = tmp_path_factory.mktemp("dask")
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    with (logs / "scheduler.log").open("wb") as slog, (logs / "worker.log").open("wb") as wlog:
        scheduler = subprocess.Popen(
            [
                str(DASK),
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                str(port),
                "--dashboard-address",
                "127.0.0.1:0",
            ],
            stdout=slog,
            stderr=subprocess.STDOUT,
            env=env,
        )
        worker = subprocess.Popen(
            [
                str(DASK),
                "worker",
                address,
                "--nworkers",
                "2",
                "--nthreads",
                "1",
                "--host",
                "127.0.0.1",
                "--no-dashboard",
                "--local-directory",
                str(logs),
            ],
            stdout=wlog,
            stderr=subprocess.STDOUT,
            env=env,
        )
        try:
            with Client(address, timeout=60) as client:
                client.wait_for_workers(2, timeout=120)
            yield address
        finally:
            _stop(worker)
            _stop(scheduler)

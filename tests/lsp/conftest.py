"""Fixtures of the language-server tests: a copy of the shipped programs as the workspace, and
a real ``dex lsp`` process driven over stdio by the client in ``lsp_client.py`` (put on
``sys.path`` here)."""

from __future__ import annotations

import shutil
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from lsp_client import LspClient

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A workspace folder holding a copy of ``programs/`` (the server's working directory)."""
    root = tmp_path_factory.mktemp("workspace")
    shutil.copytree(ROOT / "programs", root / "programs")
    return root


@pytest.fixture(scope="module")
def client(workspace: Path) -> Iterator[LspClient]:
    """One server for the module's tests (each test opens its own documents)."""
    lsp = LspClient(workspace)
    yield lsp
    assert lsp.close() == 0


@pytest.fixture(autouse=True)
def _fresh_documents(request: pytest.FixtureRequest) -> Iterator[None]:
    """Each test using the shared server starts with no document open."""
    yield
    if "client" in request.fixturenames:
        request.getfixturevalue("client").close_all()

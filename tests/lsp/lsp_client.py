"""A small LSP client for the tests: JSON-RPC 2.0 with Content-Length framing over the real
``dex lsp`` process's stdin and stdout.

A reader thread parses every message the server sends: responses are matched to their
requests by id, notifications are queued (``publishDiagnostics`` by URI), and requests from the
server (``client/registerCapability``, ``window/workDoneProgress/create``) are answered with a
null result, as a real client does.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["LspClient", "uri"]

TIMEOUT = 30.0


def uri(path: Path) -> str:
    """The file URI of a path."""
    return path.resolve().as_uri()


class LspClient:
    """The client end of one ``dex lsp`` server process."""

    def __init__(self, cwd: Path, capabilities: dict[str, Any] | None = None) -> None:
        self.cwd = cwd
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.process = subprocess.Popen(
            [sys.executable, "-m", "dexlang", "lsp"],
            cwd=cwd,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=env,
        )
        self._next_id = 0
        self.opened: set[str] = set()
        self._responses: dict[int, dict[str, Any]] = {}
        self.notifications: list[dict[str, Any]] = []
        self._cond = threading.Condition()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        self.initialize_result = self.request(
            "initialize",
            {
                "processId": os.getpid(),
                "rootUri": uri(cwd),
                "workspaceFolders": [{"uri": uri(cwd), "name": cwd.name}],
                "capabilities": capabilities if capabilities is not None else default_capabilities(),
            },
        )
        self.notify("initialized", {})

    # ------------------------------------------------------------------ framing
    def _send(self, message: dict[str, Any]) -> None:
        body = json.dumps(message).encode("utf-8")
        assert self.process.stdin is not None
        self.process.stdin.write(f"Content-Length: {len(body)}\r\n\r\n".encode("ascii") + body)
        self.process.stdin.flush()

    def _read(self) -> None:
        stream = self.process.stdout
        assert stream is not None
        while True:
            length = None
            while True:
                line = stream.readline()
                if not line:
                    return
                line = line.strip()
                if not line:
                    break
                name, _, value = line.decode("ascii").partition(":")
                if name.lower() == "content-length":
                    length = int(value)
            assert length is not None, "a message without Content-Length"
            message = json.loads(stream.read(length).decode("utf-8"))
            if "method" in message and "id" in message:  # a request from the server
                self._send({"jsonrpc": "2.0", "id": message["id"], "result": None})
                continue
            with self._cond:
                if "id" in message:
                    self._responses[message["id"]] = message
                else:
                    self.notifications.append(message)
                self._cond.notify_all()

    # ------------------------------------------------------------------ messages
    def request(self, method: str, params: Any, timeout: float = TIMEOUT) -> Any:
        """Send a request and return its result (an error response fails the test)."""
        self._next_id += 1
        ident = self._next_id
        self._send({"jsonrpc": "2.0", "id": ident, "method": method, "params": params})
        with self._cond:
            if not self._cond.wait_for(lambda: ident in self._responses, timeout):
                raise TimeoutError(f"no response to {method} in {timeout} s")
            response = self._responses.pop(ident)
        assert "error" not in response, response["error"]
        return response.get("result")

    def notify(self, method: str, params: Any) -> None:
        """Send a notification."""
        self._send({"jsonrpc": "2.0", "method": method, "params": params})

    def wait_for(self, match: Callable[[dict[str, Any]], bool], timeout: float = TIMEOUT) -> dict[str, Any]:
        """The first notification (received so far or later) that ``match`` accepts; it is
        removed from the queue."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                for note in self.notifications:
                    if match(note):
                        self.notifications.remove(note)
                        return note
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no matching notification in {timeout} s: {self.notifications}")
                self._cond.wait(left)

    def diagnostics(self, document: str, version: int | None = None, timeout: float = TIMEOUT) -> list[dict]:
        """The next diagnostics published for a document (of that version, if given)."""
        note = self.wait_for(
            lambda n: (
                n["method"] == "textDocument/publishDiagnostics"
                and n["params"]["uri"] == document
                and (version is None or n["params"].get("version") == version)
            ),
            timeout,
        )
        return note["params"]["diagnostics"]

    def published_versions(self, document: str) -> list[int | None]:
        """The versions of every diagnostics notification still queued for a document."""
        with self._cond:
            return [
                n["params"].get("version")
                for n in self.notifications
                if n["method"] == "textDocument/publishDiagnostics" and n["params"]["uri"] == document
            ]

    # ------------------------------------------------------------------ documents
    def open(self, path: Path, text: str | None = None, version: int = 1) -> str:
        """Open a document (its text from disk unless given); returns its URI.  Diagnostics
        still queued for it from an earlier opening are dropped."""
        document = uri(path)
        content = path.read_text(encoding="utf-8") if text is None else text
        with self._cond:
            self.notifications = [n for n in self.notifications if n.get("params", {}).get("uri") != document]
        self.opened.add(document)
        self.notify(
            "textDocument/didOpen",
            {"textDocument": {"uri": document, "languageId": "dexlang", "version": version, "text": content}},
        )
        return document

    def close_document(self, document: str) -> None:
        """Close a document (the server clears its diagnostics)."""
        self.notify("textDocument/didClose", {"textDocument": {"uri": document}})
        self.wait_for(
            lambda n: (
                n["method"] == "textDocument/publishDiagnostics"
                and n["params"]["uri"] == document
                and not n["params"]["diagnostics"]
                and "version" not in n["params"]
            )
        )
        self.opened.discard(document)

    def close_all(self) -> None:
        """Close every document still open and forget what was published for them."""
        for document in sorted(self.opened):
            self.close_document(document)
        with self._cond:
            self.notifications.clear()

    def change(self, document: str, text: str, version: int) -> None:
        """Replace a document's whole text (full synchronisation)."""
        self.notify(
            "textDocument/didChange",
            {"textDocument": {"uri": document, "version": version}, "contentChanges": [{"text": text}]},
        )

    def at(self, method: str, document: str, line: int, character: int, **extra: Any) -> Any:
        """A request about a position of a document (0-based line and character)."""
        params = {"textDocument": {"uri": document}, "position": {"line": line, "character": character}}
        return self.request(method, {**params, **extra})

    def close(self) -> int:
        """Shut the server down as a client does (shutdown, exit); returns its exit status."""
        try:
            self.request("shutdown", None, timeout=10)
            self.notify("exit", None)
            return self.process.wait(timeout=10)
        finally:
            if self.process.poll() is None:
                self.process.kill()
                self.process.wait()


def default_capabilities(related_information: bool = True) -> dict[str, Any]:
    """What the tests' client supports: related information in diagnostics, Markdown hovers."""
    return {
        "textDocument": {
            "publishDiagnostics": {"relatedInformation": related_information},
            "hover": {"contentFormat": ["markdown", "plaintext"]},
            "completion": {"completionItem": {"snippetSupport": False}},
            "documentSymbol": {"hierarchicalDocumentSymbolSupport": True},
        },
        "general": {"positionEncodings": ["utf-16"]},
    }

"""``dex lsp``: the dexlang language server (pygls 3, JSON-RPC over stdio).

Documents are synchronised in full (``TextDocumentSyncKind.Full``: the editor sends the whole
text, so no edit range is interpreted with a line model other than dexlang's).  A document
is checked when it opens and :data:`DEBOUNCE` seconds after the last change (typing does
not check every keystroke), in a worker thread; the diagnostics of a check are published
only if the document has not changed meanwhile.  When a document changes, the other open
documents whose programs read it are checked again; so are they when a file they read changes
on disk (``workspace/didChangeWatchedFiles``, which the VS Code extension sends for ``.dex``
and ``.urdf`` files).  Requests that point into the document
(hover, definition, references, symbols) check it first if their result is stale; completion
uses the current text and the definitions of the last check that parsed.

Features: diagnostics (:mod:`dexlang.lsp.diagnostics`), hover (:mod:`dexlang.lsp.hover`),
completion (:mod:`dexlang.completion`), go-to-definition and find-references across ``use``
imports (:mod:`dexlang.lsp.index`; references are also searched in the ``.dex`` files of the
workspace folders, up to :data:`MAX_WORKSPACE_FILES`), document symbols
(:mod:`dexlang.lsp.symbols`).
"""

from __future__ import annotations

import asyncio
import logging
import os
from collections.abc import Iterator
from pathlib import Path

from lsprotocol import types
from pygls.lsp.server import LanguageServer
from pygls.uris import from_fs_path, to_fs_path

from dexlang import __version__
from dexlang.completion import Candidate, Scope, complete
from dexlang.errors import DexError, SourceError, SourceSpan
from dexlang.lsp.diagnostics import diagnostics, uri_of
from dexlang.lsp.documents import Checked, check_document, document_path
from dexlang.lsp.hover import hover_text
from dexlang.lsp.index import Occurrence, ProgramIndex, Symbol
from dexlang.lsp.positions import LineIndex
from dexlang.lsp.symbols import document_symbols
from dexlang.semantics.modules import Reader, load_program, read_source
from dexlang.syntax import ast

__all__ = ["DEBOUNCE", "MAX_WORKSPACE_FILES", "DexLanguageServer", "create_server"]

logger = logging.getLogger(__name__)

#: Seconds after the last change before a document is checked.
DEBOUNCE = 0.15
#: The most ``.dex`` files of the workspace searched for references.
MAX_WORKSPACE_FILES = 500

_COMPLETION_KINDS: dict[str, types.CompletionItemKind] = {
    "keyword": types.CompletionItemKind.Keyword,
    "unit": types.CompletionItemKind.Unit,
    "module": types.CompletionItemKind.Module,
    "file": types.CompletionItemKind.File,
    "folder": types.CompletionItemKind.Folder,
    "function": types.CompletionItemKind.Function,
    "component": types.CompletionItemKind.Field,
    "field": types.CompletionItemKind.Field,
    "surface": types.CompletionItemKind.EnumMember,
    "sensor": types.CompletionItemKind.EnumMember,
    "parameter": types.CompletionItemKind.Variable,
    "finger": types.CompletionItemKind.Property,
    "constant": types.CompletionItemKind.Constant,
    "hand": types.CompletionItemKind.Class,
    "object": types.CompletionItemKind.Struct,
    "table": types.CompletionItemKind.Field,
    "hole": types.CompletionItemKind.Field,
    "grasp": types.CompletionItemKind.Struct,
    "task": types.CompletionItemKind.Function,
}

_SKIPPED_DIRS = {".git", ".venv", "venv", "node_modules", "__pycache__", "build", "dist"}


class DexLanguageServer(LanguageServer):
    """The server's state: the last check of every open document."""

    def __init__(self, debounce: float = DEBOUNCE) -> None:
        super().__init__("dexlang", __version__, text_document_sync_kind=types.TextDocumentSyncKind.Full)
        self.debounce = debounce
        self.checked: dict[str, Checked] = {}
        self.parsed: dict[str, Checked] = {}  # the last check that parsed, for completion
        self._timers: dict[str, asyncio.TimerHandle] = {}
        self._running: dict[str, asyncio.Future[Checked]] = {}

    # ------------------------------------------------------------------ checking
    @property
    def encoding(self) -> str:
        """The position encoding agreed with the client (UTF-16 unless it chose another)."""
        return str(self.workspace.position_encoding or types.PositionEncodingKind.Utf16)

    def reader(self) -> Reader:
        """Reads files as the editor has them: open documents' unsaved text, else the disk."""
        overlay = {document_path(uri): doc.source for uri, doc in self.workspace.text_documents.items()}

        def read(path: Path, name: str) -> str:
            text = overlay.get(path)
            return text if text is not None else read_source(path, name)

        return read

    def schedule(self, uri: str, delay: float) -> None:
        """Check a document after ``delay`` seconds, replacing a check scheduled before."""
        timer = self._timers.pop(uri, None)
        if timer is not None:
            timer.cancel()
        loop = asyncio.get_running_loop()
        self._timers[uri] = loop.call_later(delay, lambda: asyncio.ensure_future(self.check(uri)))

    async def check(self, uri: str) -> Checked | None:
        """Check a document now (in a worker thread), publish its diagnostics, and schedule
        the open documents that read it."""
        self._timers.pop(uri, None)
        document = self.workspace.text_documents.get(uri)
        if document is None:
            return None
        text, version, read = document.source, document.version, self.reader()
        loop = asyncio.get_running_loop()
        future = loop.run_in_executor(None, _check_safely, uri, text, version, read)
        self._running[uri] = future
        checked = await future
        current = self.workspace.text_documents.get(uri)
        if current is None or current.source != text:
            return checked  # changed meanwhile: a newer check is scheduled
        self.checked[uri] = checked
        if checked.parsed:
            self.parsed[uri] = checked
        self.publish(checked)
        if checked.path is not None:
            for other, result in list(self.checked.items()):
                if other != uri and checked.path in result.files:
                    self.schedule(other, self.debounce)
        return checked

    def publish(self, checked: Checked) -> None:
        """Send a check's diagnostics."""
        capabilities = self.client_capabilities.text_document
        publish = capabilities.publish_diagnostics if capabilities is not None else None
        related = bool(publish is not None and publish.related_information)
        found = diagnostics(checked, self.encoding, related)
        self.text_document_publish_diagnostics(
            types.PublishDiagnosticsParams(uri=checked.uri, diagnostics=found, version=checked.version)
        )

    async def fresh(self, uri: str) -> Checked | None:
        """The check of the document's current text (checking it now if it is stale)."""
        document = self.workspace.text_documents.get(uri)
        checked = self.checked.get(uri)
        if document is None:
            return checked
        if checked is not None and checked.text == document.source:
            return checked
        return await self.check(uri)

    def files_changed(self, paths: set[Path | None]) -> None:
        """Files changed on disk: check again the open documents that read one of them (any
        document, when a URDF file changed: the checker reads hands' URDF files itself)."""
        urdf = any(p is not None and p.suffix == ".urdf" for p in paths)
        for uri, result in list(self.checked.items()):
            if urdf or (result.files - {result.path}) & paths:
                self.schedule(uri, self.debounce)

    def forget(self, uri: str) -> None:
        """A document closed: drop its state and clear its diagnostics."""
        timer = self._timers.pop(uri, None)
        if timer is not None:
            timer.cancel()
        self.checked.pop(uri, None)
        self.parsed.pop(uri, None)
        self.text_document_publish_diagnostics(types.PublishDiagnosticsParams(uri=uri, diagnostics=[]))

    # ------------------------------------------------------------------ places
    def lines(self, checked: Checked) -> LineIndex:
        """The line index of a check's text in the agreed encoding."""
        return LineIndex(checked.text, self.encoding)

    def occurrence(self, checked: Checked, position: types.Position) -> Occurrence | None:
        """What is written at an LSP position of the document."""
        line, column = self.lines(checked).line_column(position)
        return checked.index.at(checked.file, line, column)

    def location(self, checked: Checked, span: SourceSpan, modules: list[ast.Module]) -> types.Location:
        """The LSP location of a span in the document or in another file of ``modules``."""
        uri = checked.uri if span.file == checked.file else uri_of(span.file)
        text = next((m.text for m in modules if m.file == span.file), None)
        if text is None:
            try:
                text = Path(span.file).read_text(encoding="utf-8-sig")
            except (OSError, UnicodeDecodeError):
                text = ""
        return types.Location(uri, LineIndex(text, self.encoding).range(span))

    def workspace_files(self) -> Iterator[Path]:
        """The ``.dex`` files of the workspace folders (hidden and build folders skipped)."""
        roots = [to_fs_path(f.uri) for f in self.workspace.folders.values()] or [self.workspace.root_path]
        count = 0
        for root in roots:
            if not root:
                continue
            for folder, dirs, files in os.walk(root):
                dirs[:] = sorted(d for d in dirs if d not in _SKIPPED_DIRS and not d.startswith("."))
                for name in sorted(files):
                    if name.endswith(".dex"):
                        count += 1
                        if count > MAX_WORKSPACE_FILES:
                            return
                        yield Path(folder, name).resolve()


def _check_safely(uri: str, text: str, version: int | None, read: Reader) -> Checked:
    """:func:`check_document`, an unexpected failure reported as a diagnostic (a bug)."""
    try:
        return check_document(uri, text, version, read)
    except Exception as exc:  # a bug in dexlang: keep serving, say so where the user looks
        logger.exception("checking %s failed", uri)
        path = document_path(uri)
        message = f"internal error: {type(exc).__name__}: {exc} (this is a bug in dexlang; please report it)"
        return Checked(uri, text, version, uri, path, errors=[SourceError(message, None)])


def _completion_item(candidate: Candidate, order: int, edit_range: types.Range) -> types.CompletionItem:
    return types.CompletionItem(
        label=candidate.label,
        kind=_COMPLETION_KINDS.get(candidate.kind, types.CompletionItemKind.Text),
        detail=candidate.detail or candidate.kind,
        sort_text=f"{order:04d}",
        text_edit=types.TextEdit(edit_range, candidate.label),
    )


def create_server(debounce: float = DEBOUNCE) -> DexLanguageServer:
    """The language server with every feature registered."""
    server = DexLanguageServer(debounce)

    @server.feature(types.TEXT_DOCUMENT_DID_OPEN)
    def did_open(ls: DexLanguageServer, params: types.DidOpenTextDocumentParams) -> None:
        ls.schedule(params.text_document.uri, 0.0)

    @server.feature(types.TEXT_DOCUMENT_DID_CHANGE)
    def did_change(ls: DexLanguageServer, params: types.DidChangeTextDocumentParams) -> None:
        ls.schedule(params.text_document.uri, ls.debounce)

    @server.feature(types.TEXT_DOCUMENT_DID_CLOSE)
    def did_close(ls: DexLanguageServer, params: types.DidCloseTextDocumentParams) -> None:
        ls.forget(params.text_document.uri)

    @server.feature(types.WORKSPACE_DID_CHANGE_WATCHED_FILES)
    def watched(ls: DexLanguageServer, params: types.DidChangeWatchedFilesParams) -> None:
        ls.files_changed({document_path(change.uri) for change in params.changes} - {None})

    @server.feature(types.TEXT_DOCUMENT_HOVER)
    async def hover(ls: DexLanguageServer, params: types.HoverParams) -> types.Hover | None:
        checked = await ls.fresh(params.text_document.uri)
        occurrence = ls.occurrence(checked, params.position) if checked is not None else None
        if checked is None or occurrence is None:
            return None
        text = hover_text(checked, occurrence)
        if text is None:
            return None
        return types.Hover(
            types.MarkupContent(types.MarkupKind.Markdown, text), ls.lines(checked).range(occurrence.span)
        )

    @server.feature(types.TEXT_DOCUMENT_DEFINITION)
    async def definition(
        ls: DexLanguageServer, params: types.DefinitionParams
    ) -> list[types.Location] | None:
        checked = await ls.fresh(params.text_document.uri)
        occurrence = ls.occurrence(checked, params.position) if checked is not None else None
        if checked is None or occurrence is None:
            return None
        if occurrence.role == "module":
            target = checked.index.module_target(occurrence)
            if target is None:
                return None
            start = types.Position(0, 0)
            return [types.Location(from_fs_path(str(target)) or str(target), types.Range(start, start))]
        symbol = checked.index.resolve(occurrence)
        return [ls.location(checked, symbol.name_span, checked.modules)] if symbol is not None else None

    @server.feature(types.TEXT_DOCUMENT_REFERENCES)
    async def references(ls: DexLanguageServer, params: types.ReferenceParams) -> list[types.Location] | None:
        checked = await ls.fresh(params.text_document.uri)
        occurrence = ls.occurrence(checked, params.position) if checked is not None else None
        symbol = checked.index.resolve(occurrence) if checked is not None and occurrence is not None else None
        if checked is None or symbol is None:
            return None
        found: dict[tuple[str, int, int], types.Location] = {}
        for index in _indexes_reading(ls, checked, symbol):
            for ref in index.references(symbol):
                if ref.role == "definition" and not params.context.include_declaration:
                    continue
                key = (ref.span.file, ref.span.line, ref.span.column)
                found.setdefault(key, ls.location(checked, ref.span, index.modules))
        return [found[k] for k in sorted(found)]

    @server.feature(types.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    async def symbols(
        ls: DexLanguageServer, params: types.DocumentSymbolParams
    ) -> list[types.DocumentSymbol]:
        checked = await ls.fresh(params.text_document.uri)
        if checked is None or not checked.parsed:
            return []
        return document_symbols(checked.modules[-1], ls.lines(checked))

    @server.feature(
        types.TEXT_DOCUMENT_COMPLETION,
        types.CompletionOptions(trigger_characters=[".", "(", "{", '"', "/", "*"]),
    )
    def completion(ls: DexLanguageServer, params: types.CompletionParams) -> types.CompletionList:
        uri = params.text_document.uri
        document = ls.workspace.get_text_document(uri)
        lines = LineIndex(document.source, ls.encoding)
        cursor = lines.offset(params.position)
        checked = ls.parsed.get(uri)
        path = document_path(uri)
        scope = (
            checked.scope() if checked is not None else Scope(base_dir=path.parent if path else Path.cwd())
        )
        result = complete(document.source, cursor, scope)
        start = lines.position_of_offset(cursor - len(result.prefix))
        edit_range = types.Range(start, params.position)
        items = [_completion_item(c, i, edit_range) for i, c in enumerate(result.candidates)]
        return types.CompletionList(is_incomplete=False, items=items)

    return server


def _indexes_reading(ls: DexLanguageServer, checked: Checked, symbol: Symbol) -> Iterator[ProgramIndex]:
    """The document's program index, then that of every workspace program that reads the
    symbol's file."""
    yield checked.index
    read = ls.reader()
    seen = {checked.path}
    for path in ls.workspace_files():
        if path in seen:
            continue
        seen.add(path)
        try:
            modules = load_program(path, read=read).modules
        except (DexError, OSError, UnicodeDecodeError):
            continue
        if any(m.file == symbol.span.file for m in modules):
            yield ProgramIndex(modules)

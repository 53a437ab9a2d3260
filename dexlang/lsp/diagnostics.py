"""The checker's errors as LSP diagnostics.

Each error keeps the message ``dex check`` prints; its range is where ``dex check`` puts the
carets (:meth:`~dexlang.lsp.positions.LineIndex.caret_range`); its severity is Error, its
source ``dex``.  The hint and the notes go into the diagnostic's related information when the
client supports it (each at the error's own place), else they are appended to the message as
``hint: ...`` and ``note: ...`` lines, as ``dex check`` prints them.  An error in an imported
file is shown on the document's ``use`` that (directly or through other modules) imports the
file, its message prefixed with the error's place, with the place itself as related
information; an error without a place is shown at the start of the document.
"""

from __future__ import annotations

from pathlib import Path

from lsprotocol import types
from msgspec.structs import replace
from pygls.uris import from_fs_path

from dexlang.errors import SourceError, SourceSpan
from dexlang.lsp.documents import Checked
from dexlang.lsp.positions import LineIndex

__all__ = ["diagnostics", "uri_of"]

_SOURCE = "dex"


def uri_of(file: str) -> str:
    """The URI of a file as spans name it (relative to the working directory, or absolute)."""
    return from_fs_path(str(Path(file).resolve())) or file


def _imports(checked: Checked) -> dict[Path, SourceSpan]:
    """For each file the document imports (directly or not), the span of the document's
    ``use`` that brings it in.  A file that does not parse has no module but is a target."""
    targets: dict[Path, list[Path]] = {}
    uses: list[tuple[SourceSpan, Path]] = []
    for occurrence in checked.index.occurrences:
        target = checked.index.module_target(occurrence) if occurrence.role == "module" else None
        if target is None:
            continue
        targets.setdefault(Path(occurrence.span.file).resolve(), []).append(target)
        if occurrence.span.file == checked.file:
            uses.append((occurrence.span, target))
    found: dict[Path, SourceSpan] = {}
    for span, first in uses:
        stack = [first]
        while stack:
            path = stack.pop()
            if path not in found:
                found[path] = span
                stack.extend(targets.get(path, ()))
    return found


def _extra(error: SourceError) -> list[str]:
    lines = [f"hint: {error.hint}"] if error.hint else []
    return lines + [f"note: {note}" for note in error.notes]


def _caret(span: SourceSpan, error: SourceError, checked: Checked, lines: LineIndex) -> types.Range:
    """The carets' range at an error's place in the document or in another file (whose line
    the error carries)."""
    if span.file == checked.file:
        return lines.caret_range(span)
    own = LineIndex(error.source_line or "", lines.encoding)
    single = replace(span, line=1, end_line=1 if span.end_line == span.line else None)
    carets = own.caret_range(single)
    return types.Range(
        types.Position(span.line - 1, carets.start.character),
        types.Position(span.line - 1, carets.end.character),
    )


def diagnostics(checked: Checked, encoding: str, related: bool) -> list[types.Diagnostic]:
    """The document's diagnostics; ``related``: the client shows related information."""
    lines = LineIndex(checked.text, encoding)
    imports = _imports(checked) if checked.modules else {}
    start = types.Range(types.Position(0, 0), types.Position(0, 0))
    out = []
    for error in checked.errors:
        span, message = error.span, error.message
        infos: list[types.DiagnosticRelatedInformation] = []
        if span is None:
            where = start
        elif span.file == checked.file:
            where = lines.caret_range(span)
        else:
            use = imports.get(Path(span.file).resolve())
            where = lines.caret_range(use) if use is not None else start
            message = f"{span}: {message}"
            infos.append(_related(span, error.message, error, checked, lines))
        extra = _extra(error)
        if related and span is not None:
            infos += [_related(span, text, error, checked, lines) for text in extra]
        elif extra:
            message = "\n".join([message, *extra])
        out.append(
            types.Diagnostic(
                where,
                message,
                severity=types.DiagnosticSeverity.Error,
                source=_SOURCE,
                related_information=infos or None,
            )
        )
    return out


def _related(
    span: SourceSpan, message: str, error: SourceError, checked: Checked, lines: LineIndex
) -> types.DiagnosticRelatedInformation:
    uri = checked.uri if span.file == checked.file else uri_of(span.file)
    return types.DiagnosticRelatedInformation(
        types.Location(uri, _caret(span, error, checked, lines)), message
    )

"""The error hierarchy of dexlang.

Every error dexlang raises on purpose derives from :class:`DexError`.  Three families:

* :class:`SourceError` - a problem in the user's program text.  It carries a
  :class:`SourceSpan` (file, line, column) and renders like a compiler::

      programs/bad.dex:4:12: error: unknown finger 'thumbb'
          contact thumbb on side(0 deg, 10 mm) model PF mu 0.4 fmax 5 N
                  ^^^^^^
      hint: did you mean 'thumb'?

  Several independent source errors are collected in one :class:`SourceErrors`.
* :class:`UsageError` - a bad command line or REPL command (exit status 2).
* :class:`PhysicsError` - the program is well formed but its physics is not
  feasible (a pose out of reach, a singular finger, a grasp that cannot hold,
  a jam).  It holds the failing data as attributes (``step``, ``finger``, ...)
  so that callers can report or inspect it.

Exit statuses used by the command line: 1 for program and physics errors, 2 for usage errors.
Rendered text draws invisible characters visibly (:func:`dexlang.source.printable`): text
from a program or a command line cannot hide itself or drive the terminal.
"""

from __future__ import annotations

from typing import Any

from msgspec import Struct

from dexlang.source import printable, render_caret

__all__ = [
    "DexError",
    "SourceSpan",
    "SourceError",
    "SourceErrors",
    "UsageError",
    "PhysicsError",
    "render_caret",
    "render_diagnostic",
    "caret_width",
]


class DexError(Exception):
    """Root of every error dexlang raises deliberately."""

    exit_status: int = 1

    def render(self) -> str:
        """The text a user sees for this error (no traceback; invisible characters drawn)."""
        return printable(f"error: {self}")


class SourceSpan(Struct, frozen=True):
    """A region of a source file; lines and columns count from 1, ``end_*`` is exclusive."""

    file: str
    line: int
    column: int
    end_line: int | None = None
    end_column: int | None = None

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"

    def to_json(self) -> dict[str, Any]:
        return {"file": self.file, "line": self.line, "column": self.column}


class SourceError(DexError):
    """An error at a place in the user's program text.

    ``source_line`` is the text of the offending line as :func:`dexlang.source.line_text` cuts
    it (filled in by whoever has the source, so that rendering needs no file access; drawn by
    :func:`~dexlang.source.render_caret`); ``hint`` is a likely fix.
    """

    def __init__(
        self,
        message: str,
        span: SourceSpan | None,
        *,
        hint: str | None = None,
        source_line: str | None = None,
        notes: tuple[str, ...] = (),
    ) -> None:
        super().__init__(message)
        self.message = message
        self.span = span
        self.hint = hint
        self.source_line = source_line
        self.notes = notes

    def render(self) -> str:
        head = f"error: {self.message}" if self.span is None else f"{self.span}: error: {self.message}"
        return render_diagnostic(head, self.span, self.source_line, self.hint, self.notes)

    def __str__(self) -> str:
        return self.render()


class SourceErrors(DexError):
    """Several independent :class:`SourceError` s found in one run, in source order."""

    def __init__(self, errors: list[SourceError]) -> None:
        self.errors = sorted(
            errors,
            key=lambda e: (e.span.file, e.span.line, e.span.column) if e.span else ("", 0, 0),
        )
        super().__init__(f"{len(self.errors)} error(s)")

    def render(self) -> str:
        return "\n".join(e.render() for e in self.errors)

    def __str__(self) -> str:
        return self.render()


class UsageError(DexError):
    """A bad command line or REPL command."""

    exit_status = 2


class PhysicsError(DexError):
    """Infeasible physics: the program is well formed but cannot be executed.

    Keyword arguments become attributes and are listed in :meth:`render`, e.g.
    ``PhysicsError("contact out of reach", step=0, finger="f1", distance=0.012)``.
    ``span`` (optional) points at the move or grasp in the source that failed.
    """

    def __init__(
        self, message: str, *, span: SourceSpan | None = None, hint: str | None = None, **data: Any
    ) -> None:
        super().__init__(message)
        self.message = message
        self.span = span
        self.hint = hint
        self.data = data
        #: the text of the source line at ``span`` (filled in by whoever has the source)
        self.source_line: str | None = None
        for key, value in data.items():
            setattr(self, key, value)

    def render(self) -> str:
        where = f"{self.span}: " if self.span else ""
        details = ", ".join(f"{k}={_fmt(v)}" for k, v in self.data.items())
        head = f"{where}error: {self.message}" + (f" ({details})" if details else "")
        return render_diagnostic(head, self.span, self.source_line, self.hint)

    def __str__(self) -> str:
        return self.render()


def caret_width(span: SourceSpan, source_line: str) -> int:
    """How many characters of ``source_line`` the caret underlines for ``span``: the span on its
    line, or the rest of the first line for a span over several lines (a whole move)."""
    if span.end_line is not None and span.end_line != span.line:
        return max(1, len(source_line.rstrip()) - span.column + 1)
    if span.end_column:
        return max(1, span.end_column - span.column)
    return 1


def render_diagnostic(
    head: str,
    span: SourceSpan | None,
    source_line: str | None,
    hint: str | None = None,
    notes: tuple[str, ...] = (),
) -> str:
    """A diagnostic as the user reads it: the head line, the source line with a caret under the
    span (when the line is known), the hint and the notes, all drawn printable."""
    parts = [printable(head)]
    if span is not None and source_line is not None:
        parts.append(render_caret(source_line, span.column, caret_width(span, source_line)))
    if hint:
        parts.append(printable(f"hint: {hint}"))
    parts.extend(printable(f"note: {note}") for note in notes)
    return "\n".join(parts)


def _fmt(value: Any) -> str:
    if type(value) is not float and isinstance(value, float):  # a Physical shows its unit
        return str(value)
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)

"""Native tests: ``.dex`` files whose expected diagnostics and outcomes are written in the file
itself, as rustc's UI tests and hy's native tests do (issue 11).

``tests/native/check/*.dex`` are checked as ``dex check`` checks them; ``tests/native/run/*.dex``
are checked, then planned as ``dex run`` plans them.  Annotations are comments starting ``//~``:

* ``//~ error at C-E: MESSAGE`` - an error whose span starts on this line at column ``C`` and
  ends on it before column ``E`` (``at C``: starts at ``C``, ends anywhere; no ``at``: anywhere
  on the line); ``//~^ error ...`` is about the line above (one ``^`` per line), for errors on
  lines that cannot hold a comment;
* ``//~ hint: TEXT`` / ``//~ note: TEXT`` - the hint / a note of the error annotated before it
  (an error without a ``hint`` annotation must have none)
  (``{file}`` in a text stands for the test file's name as messages show it);
* ``//~ plan: STATUS`` - the plan's status (``ok``, ``infeasible``, ``failed``); a ``failed`` plan's
  error is annotated with ``error`` at its move, as a check error is;
* ``//~ event: TEXT`` - an event of the move on this line contains TEXT.

A check file without ``error`` annotations must check clean; every error found must be
annotated and every annotation found, in the order of the source.  ``pytest tests/native``
runs them; a failure shows the expected and the actual annotations side by side.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

ANNOTATION = re.compile(
    r"//~(?P<up>\^*)\s+(?P<kind>error|hint|note|plan|event)(?:\s+at\s+(?P<at>\d+(?:-\d+)?))?:\s*(?P<text>.*?)\s*$"
)


@dataclass
class Expected:
    """What a native test file says should happen."""

    diagnostics: list[tuple[int, str | None, str, str | None, tuple[str, ...]]] = field(default_factory=list)
    status: str | None = None
    events: list[tuple[int, str]] = field(default_factory=list)


def read_annotations(text: str, path: Path, shown: str) -> Expected:
    """The annotations of a native test's text (``ValueError`` for a malformed one); ``{file}``
    in an annotation stands for the file's name as messages show it (``shown``)."""
    expected = Expected()
    last_error: list[Any] | None = None
    rows: list[list[Any]] = []
    for number, line in enumerate(text.split("\n"), start=1):
        if "//~" not in line:
            continue
        found = ANNOTATION.search(line)
        if found is None:
            raise ValueError(f"{path}:{number}: malformed annotation: {line.strip()}")
        target = number - len(found["up"])
        kind, text_ = found["kind"], found["text"].replace("{file}", shown)
        if kind == "error":
            last_error = [target, found["at"], text_, None, []]
            rows.append(last_error)
        elif kind in ("hint", "note"):
            if last_error is None:
                raise ValueError(f"{path}:{number}: a {kind} needs an error annotated before it")
            if kind == "hint":
                last_error[3] = text_
            else:
                last_error[4].append(text_)
        elif kind == "plan":
            expected.status = text_
        else:
            expected.events.append((target, text_))
    expected.diagnostics = [(r[0], r[1], r[2], r[3], tuple(r[4])) for r in rows]
    return expected


def _at(span: Any) -> str:
    if span.end_line == span.line and span.end_column:
        return f"{span.column}-{span.end_column}"
    return str(span.column)


def found_diagnostic(error: Any, file: str) -> tuple[int, str | None, str, str | None, tuple[str, ...]]:
    """A diagnostic as an annotation would write it (its place in ``file``)."""
    span = error.span
    assert span is not None and span.file == file, f"an error outside the test file: {error.render()}"
    return (span.line, _at(span), error.message, error.hint, tuple(getattr(error, "notes", ())))


def _as_annotated(found: tuple[Any, ...], at: str | None) -> tuple[Any, ...]:
    """``found`` as precisely as its annotation says: no ``at``, any column; ``at C``, the start."""
    if at is None:
        return (found[0], None, *found[2:])
    if "-" not in at:
        return (found[0], found[1].split("-")[0], *found[2:])
    return found


def _compare(expected: list[Any], found: list[Any]) -> None:
    got = [_as_annotated(f, e[1]) for e, f in zip(expected, found, strict=False)] + found[len(expected) :]
    if expected != got:
        raise NativeFailure(expected, got)


class NativeFailure(Exception):
    def __init__(self, expected: list[Any], found: list[Any]) -> None:
        super().__init__("annotations differ")
        self.expected, self.found = expected, found


class NativeFile(pytest.File):
    def collect(self):  # type: ignore[no-untyped-def]
        yield NativeItem.from_parent(self, name=self.path.stem)


class NativeItem(pytest.Item):
    def runtest(self) -> None:
        from dexlang.errors import SourceErrors
        from dexlang.semantics.modules import display_name

        shown = display_name(self.path.resolve())
        expected = read_annotations(self.path.read_text(encoding="utf-8"), self.path, shown)
        found: list[Any] = []
        try:
            if self.path.parent.name == "run":
                self._run(expected, shown)
                return
            from dexlang.semantics import check_file

            check_file(self.path)
        except SourceErrors as errors:
            found = [found_diagnostic(e, shown) for e in errors.errors]
        _compare(expected.diagnostics, found)

    def _run(self, expected: Expected, shown: str) -> None:
        from dexlang.compiler import compile_file
        from dexlang.runtime import plan_program

        assert expected.status is not None, "a run test says '//~ plan: STATUS'"
        plan = plan_program(compile_file(self.path))
        if plan.status != expected.status:
            raise NativeFailure([("plan", expected.status)], [("plan", plan.status)])
        found = [found_diagnostic(plan.error, shown)] if plan.error is not None else []
        _compare(expected.diagnostics, found)
        for line, text in expected.events:
            moves = [m for m in plan.moves if m.span is not None and m.span.line == line]
            messages = [e.message for m in moves for e in m.events]
            if not any(text in message for message in messages):
                raise NativeFailure([("event", line, text)], [("events", line, messages)])

    def repr_failure(self, excinfo: Any, style: Any = None) -> str:
        if isinstance(excinfo.value, NativeFailure):
            failure = excinfo.value
            lines = [f"{self.path}: the annotations and the result differ", "expected:"]
            lines += [f"  {e}" for e in failure.expected]
            lines += ["found:"] + [f"  {f}" for f in failure.found]
            return "\n".join(lines)
        return str(super().repr_failure(excinfo, style))

    def reportinfo(self) -> tuple[Path, int, str]:
        return self.path, 0, f"native: {self.path.parent.name}/{self.path.name}"


def pytest_collect_file(parent: pytest.Collector, file_path: Path) -> NativeFile | None:
    if file_path.suffix == ".dex" and file_path.parent.parent == Path(__file__).parent:
        return NativeFile.from_parent(parent, path=file_path)
    return None

"""The grammar-aware fuzzer of issue 10: mutations of the shipped programs and the oracle.

Imported by the fuzz tests as ``fuzz_testlib`` (``conftest.py`` puts this folder on
``sys.path``).  A case is a shipped source (``programs/*.dex``, ``stdlib/**/*.dex``) with one
to three mutations the issue lists - token deletion, duplication and swaps, numbers replaced by
0, -1, 1e308, 1e-320, nan, 1e400 or huge integers, unit swaps, truncation, deep nesting (brackets,
unary signs, long flat sums, nested ``repeat``), control characters, line separators, a BOM,
CRLF or CR line ends, NUL - spliced into the text at token boundaries, so that most of the
program stays as it was and a mutated case gets as far as the mutation allows.

:func:`run_case` takes a case through check, compile and a short run (``max_steps=30``, hand
models reused per hand) in process and returns what went wrong, if anything: an exception
that is not a :class:`~dexlang.errors.DexError` (or one with an exit status other than 1 or 2),
a NaN or infinity in the compiled program's or the plan's JSON, or a caret whose line text is
not the text of that line of its file (or a line beyond the file's end).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import signal
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hypothesis import strategies as st

from dexlang.compiled.ir import Program
from dexlang.compiler import compile_checked, compile_source
from dexlang.errors import DexError, SourceError, SourceErrors
from dexlang.limits import MAX_NESTING
from dexlang.semantics import check_source
from dexlang.semantics.session import CheckedRun
from dexlang.source import line_text

__all__ = ["SOURCES", "Case", "cases", "run_case", "run_feed", "Outcome"]

ROOT = Path(__file__).resolve().parents[2]
#: Every shipped source, by absolute path (imports resolve against its folder).
SOURCES: dict[Path, str] = {
    p: p.read_text(encoding="utf-8")
    for p in sorted((ROOT / "programs").rglob("*.dex")) + sorted((ROOT / "stdlib").rglob("*.dex"))
}
_PATHS = list(SOURCES)

#: Tokens at whose boundaries mutations splice: strings, comments, numbers, units, names,
#: any other single character.
_TOKEN = re.compile(
    r'"[^"\n]*"|(?://|#)[^\n]*|\d+(?:\.\d*)?(?:[eE][+-]?\d+)?|[A-Za-z_][A-Za-z0-9_]*(?:[*/·][A-Za-z]+)*|\S'
)
_NUMBER = re.compile(r"\d+(?:\.\d*)?(?:[eE][+-]?\d+)?")
_UNITS = ("mm", "cm", "m", "um", "deg", "rad", "s", "ms", "min", "N", "mN", "kN", "g", "kg", "mg",
          "N*mm", "N/mm", "mm/s", "deg/s", "N*mm/rad", "N*m", "s/mm")  # fmt: skip
_NUMBERS = ("0", "-1", "1e308", "1e-320", "nan", "1e400", "1" + "0" * 30, "0.0", "1e-9", "-0", "4294967297")
_CONTROLS = ("\x00", "\x0b", "\x0c", "\x1c", "\x1d", "\x1e", "\x7f", "\x85", "\u2028", "\u2029", "\ufeff",
             "\r", "\t", "\x1b[31m", "\u202e", "\u200b", "中")  # fmt: skip
_LINE_ENDS = ("\r\n", "\r", "\u2028", "\u2029", "\x85", "\x0c\n", "\x0b")
_DEPTHS = (MAX_NESTING - 2, MAX_NESTING, MAX_NESTING + 1, 300, 1000)


def compiled(run: CheckedRun) -> Program:
    """The program of a run the session checked."""
    return compile_checked(run.program, run.sources)


@dataclass(frozen=True)
class Case:
    """A mutated source: the file it stands in for and its text."""

    path: Path
    text: str
    mutations: tuple[str, ...]

    def __repr__(self) -> str:
        return f"Case({self.path.relative_to(ROOT)}, {self.mutations}, text={self.text[:2000]!r})"


def _tokens(text: str) -> list[re.Match[str]]:
    return list(_TOKEN.finditer(text))


def _pick(draw: st.DrawFn, items: list[Any]) -> Any:
    return items[draw(st.integers(0, len(items) - 1))]


def _splice(text: str, match: re.Match[str], new: str) -> str:
    return text[: match.start()] + new + text[match.end() :]


def _mutate(draw: st.DrawFn, text: str) -> tuple[str, str]:
    """One mutation of ``text``: (new text, what was done)."""
    tokens = _tokens(text)
    kind = draw(st.sampled_from(_KINDS))
    if kind in ("delete", "duplicate", "swap", "replace") and tokens:
        tok = _pick(draw, tokens)
        if kind == "delete":
            return _splice(text, tok, ""), kind
        if kind == "duplicate":
            return _splice(text, tok, tok.group() + " " + tok.group()), kind
        other = _pick(draw, tokens).group()
        return _splice(text, tok, other), kind
    if kind == "number":
        numbers = [t for t in tokens if _NUMBER.fullmatch(t.group())]
        if numbers:
            return _splice(text, _pick(draw, numbers), draw(st.sampled_from(_NUMBERS))), kind
    if kind == "unit":
        units = [t for t in tokens if t.group() in _UNITS or "/" in t.group() or "*" in t.group()]
        if units:
            return _splice(text, _pick(draw, units), draw(st.sampled_from(_UNITS))), kind
    if kind == "truncate":
        return text[: draw(st.integers(0, len(text)))], kind
    if kind == "nest":
        return _nest(draw, text, tokens), kind
    if kind == "control":
        at = draw(st.integers(0, len(text)))
        return text[:at] + draw(st.sampled_from(_CONTROLS)) + text[at:], kind
    if kind == "line_end":
        end = draw(st.sampled_from(_LINE_ENDS))
        if draw(st.booleans()):
            return text.replace("\n", end), f"all line ends {end!r}"
        lines = text.split("\n")
        k = draw(st.integers(0, max(0, len(lines) - 2)))
        return "\n".join(lines[:k]) + ("\n" if k else "") + end.join(lines[k : k + 2]) + "\n" + "\n".join(
            lines[k + 2 :]
        ), f"one line end {end!r}"
    if kind == "bom":
        at = 0 if draw(st.booleans()) else draw(st.integers(0, len(text)))
        return text[:at] + "\ufeff" + text[at:], kind
    return text, "none"


def _nest(draw: st.DrawFn, text: str, tokens: list[re.Match[str]]) -> str:
    """Deep nesting at a number: brackets, unary signs, a long flat sum or nested repeats."""
    numbers = [t for t in tokens if _NUMBER.fullmatch(t.group())]
    depth = draw(st.sampled_from(_DEPTHS))
    form = draw(st.sampled_from(("paren", "list", "neg", "sum", "repeat", "call")))
    if form == "repeat":
        at = text.find("grasp ", text.find("task "))
        if at < 0:
            return text
        return text[:at] + "repeat 1 { " * depth + "grasp g " + "} " * depth + text[at:]
    if not numbers:
        return text
    tok = _pick(draw, numbers)
    value = tok.group()
    new = {
        "paren": "(" * depth + value + ")" * depth,
        "list": "[" * depth + value + "]" * depth,
        "neg": "-" * depth + value,
        "sum": " + ".join([value] * (depth * 5)),
        "call": "abs(" * depth + value + ")" * depth,
    }[form]
    return _splice(text, tok, new)


_KINDS = (
    "delete", "duplicate", "swap", "replace", "number", "number", "unit", "truncate", "nest",
    "control", "line_end", "bom",
)  # fmt: skip


@st.composite
def cases(draw: st.DrawFn) -> Case:
    """A shipped source with one to three mutations."""
    path = _pick(draw, _PATHS)
    text = SOURCES[path]
    done = []
    for _ in range(draw(st.integers(1, 3))):
        text, what = _mutate(draw, text)
        done.append(what)
    return Case(path, text, tuple(done))


# ---------------------------------------------------------------------- the oracle


@dataclass
class Outcome:
    """How far a case got (``stage``: check, compile, run) and the failure found, if any."""

    stage: str
    failure: str | None = None


class CaseTimeout(Exception):
    """A case ran longer than its budget (raised by a timer signal)."""


@contextmanager
def _budget(seconds: float) -> Iterator[None]:
    def expire(signum: int, frame: Any) -> None:
        raise CaseTimeout(f"the case ran longer than {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


_HAND_MODELS: dict[str, Any] = {}
#: The outcome of the run of each compiled program (by the hash of its JSON) run so far.
_RUN: dict[str, str | None] = {}


def _hand_model(program: Any) -> Any:
    """The Pinocchio model of the program's hand, built once per distinct hand."""
    from dexlang.compiled.ir import to_jsonable
    from dexlang.kinematics import HandModel

    key = json.dumps(to_jsonable(program.hand), sort_keys=True, default=str)
    if key not in _HAND_MODELS:
        _HAND_MODELS[key] = HandModel.from_def(program.hand, Path(program.file).parent)
    return _HAND_MODELS[key]


def _file_text(case: Case, file: str) -> str | None:
    """The text of the file a span names, as the user has it (read afresh, not taken from the
    span: the oracle must not trust what it checks)."""
    if str(file) == str(case.path):
        return case.text
    path = Path(str(file)).resolve()
    if path == case.path:
        return case.text
    if path in SOURCES:
        return SOURCES[path]
    return None


def _caret_problem(case: Case, err: SourceError) -> str | None:
    """Why the caret of ``err`` is under the wrong text, or None."""
    if err.span is None or err.source_line is None:
        return None
    text = _file_text(case, err.span.file)
    if text is None:
        return f"caret in a file whose text is unknown: {err.span}"
    expected = line_text(text, err.span.line)
    if expected is None:
        return f"caret on line {err.span.line}, beyond the end of {err.span.file}: {err.render()}"
    if err.source_line != expected:
        return f"caret line {err.source_line!r} is not line {err.span.line} of the file: {expected!r}"
    if err.span.column > len(expected) + 1:
        return f"caret at column {err.span.column}, beyond the line: {err.render()}"
    return None


def _not_finite(data: Any, where: str = "") -> str | None:
    """The JSON path of the first NaN or infinity in ``data``, or None (no recursion: plans nest
    little, but the walk keeps its own stack anyway)."""
    todo: list[tuple[Any, str]] = [(data, where)]
    while todo:
        value, path = todo.pop()
        if isinstance(value, float) and not math.isfinite(value):
            return f"{path} = {value}"
        if isinstance(value, dict):
            todo.extend((v, f"{path}.{k}") for k, v in value.items())
        elif isinstance(value, list):
            todo.extend((v, f"{path}[{i}]") for i, v in enumerate(value))
    return None


def _dex_error_problem(case: Case, exc: DexError) -> str | None:
    if exc.exit_status not in (1, 2):
        return f"exit status {exc.exit_status}: {exc.render()}"
    exc.render()
    errors = exc.errors if isinstance(exc, SourceErrors) else [exc] if isinstance(exc, SourceError) else []
    return next((p for p in (_caret_problem(case, e) for e in errors) if p is not None), None)


def run_case(case: Case, budget: float = 60.0) -> Outcome:
    """Check, compile and briefly run ``case``; the outcome says what went wrong.

    A library is checked; a program is compiled, which checks it first (the same walk
    ``dex check`` makes, then the expansion), and run.
    """
    stage = "check"
    try:
        with _budget(budget):
            name, base = str(case.path), case.path.parent
            if not re.search(r"^\s*run\s", case.text, re.MULTILINE):
                check_source(case.text, name, base)  # a library
                return Outcome(stage)
            stage = "check and compile"  # compiling checks first, with the same checker
            program = compile_source(case.text, name, base)
            compiled = program.to_json()
            bad = _not_finite(compiled, "program")
            if bad is not None:
                return Outcome(stage, f"not finite in the compiled program: {bad}")
            key = hashlib.sha256(json.dumps(compiled, sort_keys=True).encode()).hexdigest()
            if key in _RUN:  # the plan is a function of the compiled program: run each once
                return Outcome("run (same program)", _RUN[key])
            stage = "run"
            from dexlang.plan import plan_to_json
            from dexlang.runtime import plan_program

            plan = plan_program(program, hand_model=_hand_model(program), max_steps=30)
            bad = _not_finite(plan_to_json(plan), "plan")
            _RUN[key] = None if bad is None else f"not finite in the plan: {bad}"
            return Outcome(stage, _RUN[key])
    except DexError as exc:
        return Outcome(stage, _dex_error_problem(case, exc))
    except Exception as exc:
        return Outcome(stage, f"{type(exc).__name__} in {stage}: {exc}\n{traceback.format_exc(limit=-6)}")


def run_feed(case: Case, budget: float = 60.0) -> Outcome:
    """Feed ``case`` to a REPL session (as one typed input, file ``<repl>``) and compile its
    ``run``: the same oracle, carets checked against the text typed."""
    from dexlang.semantics import Session

    typed = Case(Path("<repl>"), case.text, case.mutations)
    try:
        with _budget(budget):
            session = Session(case.path.parent)
            session.feed(case.text)
            if session.run_call is not None:
                bad = _not_finite(compiled(session.check_run()).to_json(), "program")
                return Outcome("feed", None if bad is None else f"not finite in the compiled program: {bad}")
            return Outcome("feed")
    except DexError as exc:
        return Outcome("feed", _dex_error_problem(typed, exc))
    except Exception as exc:
        return Outcome("feed", f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=-6)}")

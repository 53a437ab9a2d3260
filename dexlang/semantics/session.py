"""An incremental checking session: the language side of the REPL (issue 6).

Text fed to a :class:`Session` accumulates: each :meth:`Session.feed` adds its definitions
(and its imports) to what earlier feeds defined.  Text with errors raises
:class:`~dexlang.errors.SourceErrors` and leaves the session unchanged.  A ``run TASK(args)``
fed to the session is remembered as the session's program entry.

Checking is incremental (a :class:`~dexlang.semantics.checker.Checker` kept across feeds): a
feed is checked against what the session holds, at a cost that does not grow with the session
(the 4,000th definition costs what the 1st did), and undone on error.  The result is what
checking all the feeds at once would give: a feed that changes the hand or the object also
checks the session's grasps and tasks again against it.  Checking a run (a ``run``, typed
statements) walks only the call being checked and gives a :class:`CheckedRun`, which the
compiler (:func:`dexlang.compiler.compile_checked`, a later stage) compiles.  Statements typed
one entry after the other are each checked on their own, after the grasp the earlier ones
ended with (the REPL carries the pose, numbering and samples on: :mod:`dexlang.repl.moves`).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any, NamedTuple

from dexlang.errors import SourceErrors, SourceSpan, UsageError
from dexlang.semantics.checker import Checker
from dexlang.semantics.evaluate import FUNCTIONS, did_you_mean
from dexlang.semantics.model import CheckedProgram
from dexlang.semantics.modules import load_source
from dexlang.semantics.tasks import NO_GRASP
from dexlang.source import split_lines
from dexlang.syntax import ast, parse, parse_statements
from dexlang.syntax.lexicon import unclosed_bracket

__all__ = ["Session", "Defined", "CheckedRun"]

#: (name, kind) of one definition, kind among constant, hand, object, table, hole, grasp,
#: task and run.
Defined = tuple[str, str]

_REPL_TASK = "__repl__"


class CheckedRun(NamedTuple):
    """A run checked against the session: the program, the text of every source it uses (for
    error carets) and the grasp its moves end with (``""``: none), what
    :func:`dexlang.compiler.compile_checked` takes (``compile_checked(run.program, run.sources)``)."""

    program: CheckedProgram
    sources: dict[str, str]
    grasp: str = NO_GRASP


def _strip_runs(module: ast.Module) -> tuple[ast.Module, list[ast.RunAst]]:
    runs = [i for i in module.items if isinstance(i, ast.RunAst)]
    items = tuple(i for i in module.items if not isinstance(i, ast.RunAst))
    return ast.Module(module.file, module.text, items), runs


def _defined(module: ast.Module) -> list[Defined]:
    out: list[Defined] = []
    for item in module.items:
        if isinstance(item, ast.EnvAst):
            out.extend((p.name.name, p.kind.name) for p in item.parts)
        elif isinstance(item, ast.Const):
            out.append((item.name.name, "constant"))
        elif isinstance(item, (ast.HandAst, ast.UrdfHandAst)):
            out.append((item.name.name, "hand"))
        elif isinstance(item, ast.ObjectAst):
            out.append((item.name.name, "object"))
        elif isinstance(item, ast.GraspAst):
            out.append((item.name.name, "grasp"))
        elif isinstance(item, ast.TaskAst):
            out.append((item.name.name, "task"))
    return out


def _items_named(module: ast.Module, name: str) -> Iterator[Any]:
    for item in module.items:
        if isinstance(item, ast.EnvAst):
            yield from (p for p in item.parts if p.name.name == name)
        elif not isinstance(item, (ast.Use, ast.RunAst)) and item.name.name == name:
            yield item


def _span_text(text: str, span: SourceSpan) -> str:
    lines = split_lines(text)[span.line - 1 : span.end_line]
    if lines and span.end_column is not None:
        lines[-1] = lines[-1][: span.end_column - 1]
    if lines:
        lines[0] = lines[0][span.column - 1 :]
    return "\n".join(lines)


class Session:
    """Definitions accumulated over several inputs; ``base_dir`` anchors ``use "file.dex"``."""

    def __init__(self, base_dir: str | Path = ".") -> None:
        self.base_dir = Path(base_dir).resolve()
        self._modules: list[ast.Module] = []
        self._loaded: set[Path] = set()
        self._run: ast.RunAst | None = None
        self._run_text: dict[str, str] = {}
        self._checker = Checker()

    # ------------------------------------------------------------------ feeding
    def feed(self, text: str, filename: str = "<repl>") -> list[Defined]:
        """Add the definitions in ``text``; returns what it defined (imports included).

        Whatever stops it - an error in ``text``, or an exception such as ``KeyboardInterrupt``
        (Ctrl-C at the REPL) anywhere on the way - leaves the session as it was."""
        loaded, done = load_source(text, filename, self.base_dir, self._loaded)
        if loaded.errors:
            raise SourceErrors(loaded.errors)
        main, runs = _strip_runs(loaded.main)
        new_modules = loaded.modules[:-1] + [main]
        checker = self._checker
        mark = checker.mark()
        before = len(self._modules), self._loaded, self._run, self._run_text
        try:
            diag = checker.diagnostics()
            hand, obj = checker.defs.hand, checker.defs.object
            tasks = checker.define(new_modules, diag, main=None)
            if checker.defs.hand is not hand or checker.defs.object is not obj:
                checker.recheck(self._modules, diag)
            checker.check_alone(tasks, diag)
            if diag.errors:
                raise SourceErrors(diag.errors)
            self._modules.extend(new_modules)
            self._loaded = done
            if runs:
                self._run, self._run_text = runs[-1], {filename: text}
        except BaseException:
            checker.rollback(mark)
            del self._modules[before[0] :]
            self._loaded, self._run, self._run_text = before[1:]
            raise
        defined = [d for m in new_modules for d in _defined(m)]
        if runs:
            defined.append((runs[-1].task.name, "run"))
        return defined

    def is_complete(self, text: str) -> bool:
        """False while a bracket or block is open (more lines to come).  Strings cannot span
        lines, so an unclosed one ends the entry and the parser reports it."""
        return unclosed_bracket(text) is None

    # ------------------------------------------------------------------ queries
    def names(self) -> list[str]:
        """Every name in scope: definitions, fingers of the hands, built-in functions."""
        defs = self._checker.defs
        fingers = {f.name for hand in defs.hands.values() for f in hand.fingers}
        return sorted(set(defs.where) | fingers | set(FUNCTIONS))

    def kinds(self) -> dict[str, str]:
        """Each defined name with its kind (constant, hand, object, table, hole, grasp, task)."""
        return {name: kind for name, (kind, _) in self._checker.defs.where.items()}

    def definition(self, name: str) -> str:
        """The source text of the definition of ``name``."""
        for module in reversed(self._modules):
            for item in _items_named(module, name):
                return _span_text(module.text, item.span)
        hint = did_you_mean(name, self._checker.defs.where)
        raise UsageError(f"nothing named '{name}' is defined" + (f"; {hint}" if hint else ""))

    def resolved(self, name: str) -> Any:
        """The resolved value of ``name``: an IR definition, a Quantity, or a task's AST."""
        defs = self._checker.defs
        for table in (defs.consts, defs.hands, defs.objects, defs.environment, defs.grasps, defs.tasks):
            if name in table:
                return table[name]
        return None

    @property
    def run_call(self) -> str | None:
        """The text of the last ``run`` fed, e.g. ``main()``, or None."""
        if self._run is None:
            return None
        text = self._run_text.get(self._run.span.file, "")
        return _span_text(text, self._run.span).removeprefix("run").strip()

    # ------------------------------------------------------------------ runs
    def check_run(self, run_call: str | None = None, filename: str = "<run>") -> CheckedRun:
        """The checked program for ``run TASK(args)`` (``run_call`` like ``insert(2 mm)``, or a
        whole ``run`` line, which may stand at a later line of ``filename`` after empty ones;
        default: the last ``run`` fed)."""
        if run_call is None:
            if self._run is None:
                raise UsageError("nothing to run: give a task call, e.g. main()")
            return self._check_run(self._run, self._run_text, [])
        stripped = run_call.strip()
        text = run_call if stripped.startswith("run ") else f"run {stripped}"
        module = parse(text, filename)
        runs = [i for i in module.items if isinstance(i, ast.RunAst)]
        if len(runs) != 1 or len(module.items) != 1:
            raise UsageError(f"not a task call: {stripped}")
        return self._check_run(runs[0], {filename: text}, [])

    def check_statements(self, text: str, filename: str = "<repl>", grasp: str = NO_GRASP) -> CheckedRun:
        """The checked program of task-body statements typed on their own (moves, calls,
        ``grasp``), after earlier ones that ended holding ``grasp``; checking costs the new
        statements alone, so a session's moves typed one by one are each checked once."""
        body = parse_statements(text, filename)
        span = body[0].span if body else None
        if span is None:
            raise UsageError("no statements to run")
        task = ast.TaskAst(ast.Ident(_REPL_TASK, span), (), body, span)
        run = ast.RunAst(ast.Ident(_REPL_TASK, span), (), span)
        extra = ast.Module(f"{filename}\0task", "", (task,))
        return self._check_run(run, {filename: text}, [extra], grasp)

    def _check_run(
        self, run: ast.RunAst, sources: dict[str, str], extra: list[ast.Module], grasp: str = NO_GRASP
    ) -> CheckedRun:
        """Check ``extra`` (statements typed on their own) and walk ``run`` against the session
        from ``grasp``, expanding its moves; the session is left as it was."""
        checker = self._checker
        mark = checker.mark()
        diag = checker.diagnostics(sources)
        try:
            checker.define(extra, diag, main=None)
            walker = checker.walker(diag)
            moves = checker.moves(run, diag, walker, compile_mode=True, grasp=grasp)
            if diag.errors:
                raise SourceErrors(diag.errors)
            assert moves is not None  # None only with an error reported
            program = checker.program(run.span.file, moves)
        finally:
            checker.rollback(mark)
        return CheckedRun(program, dict(diag.sources), walker.grasp)

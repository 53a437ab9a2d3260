"""The REPL's core: lines in, text out, no terminal involved (the front end is separate).

:class:`ReplCore` is fed one line at a time (:meth:`ReplCore.feed_line`).  Lines gather into
an *entry* while a block or bracket is open or the parser expects more (the prompt is then
``...``; a blank line ends an entry that has no open bracket); a complete entry is

* a **command** (:data:`~dexlang.repl.completion.COMMANDS`: ``:help``, ``:load FILE``,
  ``:list``, ``:show NAME``, ``:plan [TASK]``, ``:method [NAME]``, ``:reset [all]``,
  ``:save FILE``, ``:preview [PORT]``, ``:quit``),
* **statements** (moves, task calls, ``grasp NAME``, ``repeat``): they run at once, going on
  from where the session's earlier statements ended, and only the new moves are compiled and
  planned (:mod:`dexlang.repl.moves`: the plan is step for step the plan of the same
  statements in a file).  The table of the new moves is printed, with ``dex run``'s verdict
  when the plan is not ok (:mod:`dexlang.runtime.report`).  Statements whose plan fails are
  not kept: their table and located error are printed and the session goes on as before;
* **definitions** (``use``, ``const``, ``hand``, ``object``, ``environment``, ``grasp {...}``,
  ``task``, ``run``): added to the :class:`dexlang.semantics.Session`.  ``run TASK(...)`` also
  plans that call.

Places in typed entries read ``<repl>:LINE:COLUMN``, LINE counting every line entered in the
session (commands and blank lines too; piped input thus reads as its own line numbers), so
that a place names one line however many entries were typed.  Every error is printed as the
compiler renders it (place, source line, caret, hint) and leaves the session as it was.
Ctrl-C (``KeyboardInterrupt``) while an entry runs stops only that entry: nothing of it is
kept, and the definitions and moves before it stay.  The last plan can be shown in the browser
(``:preview``), which is then kept in step with every later plan.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import msgspec.structs
from msgspec import Struct

from dexlang.compiled.ir import Program
from dexlang.compiler import compile_checked
from dexlang.errors import DexError, SourceErrors, UsageError
from dexlang.forces.methods import method_names, method_summary
from dexlang.paths import path_problem
from dexlang.repl.moves import Interrupted, Outcome, SessionMoves, Typed, stopped_at
from dexlang.repl.progress import Progress, no_progress
from dexlang.semantics.modules import read_source
from dexlang.semantics.session import CheckedRun, Session
from dexlang.syntax import parse, parse_statements

__all__ = ["PROMPT", "CONTINUATION_PROMPT", "REPL_FILE", "ReplCore", "help_text"]

PROMPT = "dex> "
CONTINUATION_PROMPT = "... "
REPL_FILE = "<repl>"

_STATEMENT_START = re.compile(
    r"^\s*(FREE_MOVE|GUARDED_MOVE|COMPLIANT_MOVE|repeat)\b|^\s*[A-Za-z_]\w*\s*\(|^\s*grasp\s+\w+\s*(;|$)"
)
_RUN_LINE = re.compile(r"^\s*run\s+[A-Za-z_]\w*\s*\(.*\)\s*;?\s*$")


def help_text(method: str | None = None) -> str:
    """The text of ``:help``: every command and every force method (``method``: the one in use)."""
    from dexlang.repl.completion import COMMANDS

    lines = [
        "Type definitions (hand, object, environment, grasp, task, const, use) and they are kept;",
        "type statements (moves, task calls, grasp NAME) and they run at once, each entry going on",
        "from where the last one ended.  Lines continue while a { ( [ is open.",
        "Commands:",
    ]
    lines += [f"  {name:<9} {hint}" for name, hint in COMMANDS.items()]
    names = method_names()
    width = max(len(n) for n in names)
    lines.append("Force methods (:method NAME" + (f"; in use: {method}" if method else "") + "):")
    lines += [f"  {name:<{width}}  {method_summary(name)}" for name in names]
    lines += [
        "Keys: Tab completes; Ctrl-C stops the entry that runs (or drops the one being typed),",
        "keeping the session; Ctrl-D leaves.",
        "Errors in typed entries read <repl>:LINE:COLUMN, LINE counting the lines entered so far.",
    ]
    return "\n".join(lines)


class _Entry(Struct):
    """One accepted definitions input: its text as typed or read, and where it came from."""

    text: str
    origin: str = REPL_FILE


#: A path a file names relative to itself: ``use "FILE"``, ``hand NAME from urdf "FILE"``.
_USE_FILE = re.compile(r'^(\s*(?:use|hand\s+[A-Za-z_]\w*\s+from\s+urdf)\s+)"([^"]+)"', re.MULTILINE)


def _absolute_imports(text: str, directory: Path) -> str:
    """A loaded file's own relative paths (``use "relative.dex"`` imports, a hand's ``from urdf
    "hand.urdf"``) made absolute: they resolve against the file's folder, not the REPL's, and
    stay valid in a ``:save`` d program anywhere."""

    def absolute(match: re.Match[str]) -> str:
        target = Path(match.group(2))
        if target.is_absolute():
            return match.group(0)
        return f'{match.group(1)}"{(directory / target).resolve()}"'

    return _USE_FILE.sub(absolute, text)


class ReplCore:
    """A dexlang session driven line by line.

    ``base_dir`` anchors ``use "file.dex"`` and relative paths of ``:load``/``:save``;
    ``method`` is the internal-force method used for planning; ``preview_port`` the port
    ``:preview`` asks for by default; ``progress`` the indicator shown while a plan runs
    (the terminal front end gives one; default none).
    """

    def __init__(
        self,
        base_dir: str | Path = ".",
        method: str = "lp",
        preview_port: int = 8080,
        progress: Progress | None = None,
    ) -> None:
        _check_method(method)
        self.base_dir = Path(base_dir).resolve()
        self.session = Session(self.base_dir)
        self.moves = SessionMoves(self.session)
        self.method = method
        self.preview_port = preview_port
        self.progress: Progress = progress or no_progress
        self.finished = False
        self.entries: list[_Entry] = []  # the definitions, in order
        self.plan: Any = None  # dexlang.plan.Plan shown last (the session's moves, or a :plan)
        self.program: Any = None  # the program of the moves planned last
        self.preview: Any = None  # dexlang.preview.PreviewServer once started
        self.line = 0  # lines entered so far
        self._lines: list[str] = []
        self._entry_line = 1

    # ------------------------------------------------------------------ state
    @property
    def prompt(self) -> str:
        """``dex> `` at the start of an entry, ``... `` while it continues."""
        return CONTINUATION_PROMPT if self._lines else PROMPT

    @property
    def pending(self) -> bool:
        """Whether an incomplete entry is waiting for more lines."""
        return bool(self._lines)

    def names(self) -> list[str]:
        """Names in scope, for completion."""
        return self.session.names()

    def entry_is_complete(self, text: str) -> bool:
        """Whether ``text`` (one or more lines) is a whole entry.

        An entry continues while a bracket, block or string is open, or while the parser
        still expects more at its end (``FREE_MOVE translate (0, 0, 1) mm`` needs its time
        law); a blank line ends an entry that has no open bracket.
        """
        if text.lstrip().startswith(":") or not text.strip():
            return True
        if not self.session.is_complete(text):
            return False
        return text.endswith("\n") or not _awaits_more(text)

    def reset_entry(self) -> None:
        """Drop the lines of an incomplete entry (Ctrl-C while typing)."""
        self._lines.clear()

    def statements_text(self) -> str:
        """The statements kept so far, one entry after the other."""
        return self.moves.text()

    # ------------------------------------------------------------------ input
    def feed_line(self, line: str) -> str:
        """Take one line (the session's next); returns what to print (empty while an entry
        continues)."""
        self.line += 1
        if line.strip().startswith(":"):
            # a command is never part of an entry: it drops an unfinished one (e.g. :quit)
            self._lines.clear()
            return self.command(line.strip(), line)
        if not self._lines and not line.strip():
            return ""
        if not self._lines:
            self._entry_line = self.line
        self._lines.append(line)
        text = "\n".join(self._lines)
        two_blank = len(self._lines) >= 2 and not self._lines[-1].strip() and not self._lines[-2].strip()
        if not two_blank and not self.entry_is_complete(text):
            return ""
        self._lines.clear()
        return self.enter(text.rstrip("\n"), self._entry_line)

    def flush_entry(self) -> str:
        """Enter an incomplete entry as it is (at end of input): it reports what is unclosed."""
        text = "\n".join(self._lines)
        self._lines.clear()
        return self.enter(text, self._entry_line) if text.strip() else ""

    def enter(self, text: str, line: int = 1) -> str:
        """Run one complete entry of statements or definitions typed from session line ``line``."""
        typed = Typed(text, line)
        try:
            if self._is_statements(text):
                return self._run_statements(typed)
            return self._define(typed.source, REPL_FILE)
        except DexError as err:
            return err.render()
        except KeyboardInterrupt as stop:
            return _interrupted(stop, "the entry", "and the session is as it was before it")

    @staticmethod
    def _is_statements(text: str) -> bool:
        """Statements parse as a task body; text that starts like one is treated as one too."""
        if _STATEMENT_START.match(text):
            return True
        try:
            return bool(parse_statements(text, REPL_FILE))
        except SourceErrors:
            return False

    # ------------------------------------------------------------------ definitions
    def _define(self, text: str, origin: str) -> str:
        """Feed definitions to the session; a typed ``run`` is planned at once (Ctrl-C stops
        that plan; the definitions and the run stay)."""
        defined = self.session.feed(text, filename=origin)
        self.entries.append(_Entry(text.lstrip("\n") if origin == REPL_FILE else text, origin))
        runs = [name for name, kind in defined if kind == "run"]
        described = ", ".join(f"{kind} {name}" for name, kind in defined if kind != "run")
        out = [f"defined {described}"] if described else []
        if runs and origin == REPL_FILE:
            call = f"run {self.session.run_call}"
            try:
                out.append(self._plan_program(self._compiled(self.session.check_run()), call))
            except KeyboardInterrupt as stop:
                kept = "the definitions and the run stay (:plan plans it again)"
                out.append(_interrupted(stop, f"the plan of {call}", kept))
        elif runs:
            out.append(f"(has run {self.session.run_call}: :plan plans it)")
        return "\n".join(out)

    # ------------------------------------------------------------------ statements
    def _run_statements(self, typed: Typed) -> str:
        """Plan the statements of ``typed`` after the session's; print the new moves' table,
        and ``dex run``'s verdict when they fail or break a limit."""
        from dexlang.runtime.report import summary_table, verdict_text

        outcome = self.moves.run(typed, self.method, self.progress)
        plan, program = outcome.plan, self.moves.program
        if plan is None:
            return "ok (no moves)"
        assert program is not None  # the entry's, compiled before it was planned
        new = [m for m in plan.moves if m.index >= outcome.first]
        lines = [*_replanned(outcome), summary_table(msgspec.structs.replace(plan, moves=new))]
        if outcome.kept:
            self._adopt(plan, program)
        if plan.status == "failed" or any(m.infeasible_steps for m in new):
            lines.append(verdict_text(plan, program) or "")
        elif plan.verdict is not None:  # infeasible since an earlier entry: said then
            first = plan.moves[plan.verdict.first_move]
            lines.append(
                f"note: the session's plan is infeasible since move {first.index} (line {first.line}); "
                ":show plan gives its verdict"
            )
        return "\n".join(lines)

    @staticmethod
    def _compiled(run: CheckedRun) -> Program:
        """The program of a run the session checked."""
        return compile_checked(run.program, run.sources)

    def _adopt(self, plan: Any, program: Any) -> None:
        """Make ``plan`` the session's current plan and show it in a running preview."""
        self.plan, self.program = plan, program
        if self.preview is not None:
            self.preview.update(plan, program, self.moves.hand_model(program))

    def _plan_program(self, program: Any, what: str) -> str:
        """Plan a whole program (a task call); it becomes the current plan.  Ctrl-C stops it
        and the current plan stays."""
        from dexlang.runtime.executor import Executor
        from dexlang.runtime.report import summary_table

        executor = Executor(program, self.method, hand_model=self.moves.hand_model(program))
        total = sum(len(m.trajectory.times) for m in program.moves)
        with self.progress(total, f"planning {what}") as on_step:
            executor.on_step = on_step
            try:
                plan = executor.run()
            except KeyboardInterrupt:
                raise Interrupted(stopped_at(executor)) from None
        self._adopt(plan, program)
        return _with_verdict(summary_table(plan), plan, program)

    # ------------------------------------------------------------------ commands
    def command(self, line: str, typed: str | None = None) -> str:
        """Run a ``:command`` line (``typed``: the line as entered, for the places of errors)."""
        name, _, argument = line.partition(" ")
        argument = argument.strip()
        handlers: dict[str, Callable[[str], str]] = {
            ":help": self._help,
            ":load": self._load,
            ":list": self._list,
            ":show": self._show,
            ":plan": lambda arg: self._plan(arg, typed if typed is not None else line),
            ":method": self._method,
            ":reset": self._reset,
            ":save": self._save,
            ":preview": self._preview,
            ":quit": self._quit,
        }
        handler = handlers.get(name)
        try:
            if handler is None:
                raise UsageError(f"unknown command '{name}' (:help lists the commands)")
            return handler(argument)
        except DexError as err:
            return err.render()
        except OSError as err:
            return f"error: {err.strerror or err}: {err.filename}" if err.filename else f"error: {err}"
        except KeyboardInterrupt as stop:
            return _interrupted(stop, name, "and the session is as it was before it")

    def _help(self, argument: str) -> str:
        """:help"""
        return help_text(self.method)

    def _path(self, argument: str, command: str) -> Path:
        """A command's file argument, relative to ``base_dir``."""
        if not argument:
            raise UsageError(f"{command} needs a file name, e.g. {command} programs/peg_in_hole.dex")
        problem = path_problem(argument)
        if problem is not None:
            raise UsageError(f"{command}: {problem}")
        path = Path(argument).expanduser()
        return path if path.is_absolute() else self.base_dir / path

    def _load(self, argument: str) -> str:
        """:load FILE"""
        path = self._path(argument, ":load")
        if not path.is_file():
            raise UsageError(f"no such file: {argument}")
        text = _absolute_imports(read_source(path, argument), path.parent)
        out = self._define(text, argument)
        return f"loaded {argument}" + (f"\n{out}" if out else "")

    def _list(self, argument: str) -> str:
        """:list"""
        kinds = self.session.kinds()
        if not kinds and not self.moves.count:
            return "(nothing defined yet)"
        lines = [f"  {kind:<9} {name}" for name, kind in sorted(kinds.items(), key=lambda kv: (kv[1], kv[0]))]
        if self.moves.count:
            lines.append(f"  {self.moves.count} move(s) run in this session")
        return "\n".join(lines)

    def _show(self, argument: str) -> str:
        """:show NAME (a definition) or :show plan (the plan summary and its verdict)"""
        if not argument:
            raise UsageError(":show needs a name, or 'plan' for the plan summary")
        if argument == "plan" and argument not in self.session.kinds():
            if self.plan is None:
                return "nothing planned yet: type a move or :plan TASK"
            from dexlang.runtime.report import summary_table

            return _with_verdict(summary_table(self.plan), self.plan, self.program)
        return self.session.definition(argument)

    def _plan(self, argument: str, typed: str) -> str:
        """:plan [TASK] (default: the session's run); a call's places are on the command's line"""
        if not argument:
            if not self.session.run_call:
                raise UsageError(":plan needs a task call, e.g. :plan main()")
            return self._plan_program(
                self._compiled(self.session.check_run()), f"run {self.session.run_call}"
            )
        call = argument if "(" in argument else f"{argument}()"
        # the call where it was typed: 'run' ends where ':plan' did, so columns are the line's
        column = typed.index(argument, typed.index(":plan") + len(":plan"))
        source = "\n" * (self.line - 1) + f"{'run':<{column}}{call}"
        try:
            program = self._compiled(self.session.check_run(source, REPL_FILE))
        except SourceErrors as errors:
            for error in errors.errors:
                if error.span is not None and error.span.file == REPL_FILE and error.span.line == self.line:
                    error.source_line = typed
            raise
        return self._plan_program(program, f":plan {call}")

    def _method(self, argument: str) -> str:
        """:method [NAME]"""
        if not argument:
            return f"method {self.method} (choose {', '.join(method_names())})"
        _check_method(argument)
        self.method = argument
        return f"method {self.method}"

    def _reset(self, argument: str) -> str:
        """:reset (the moves run) or :reset all (the whole session)"""
        if argument not in ("", "all"):
            raise UsageError(f":reset takes nothing or 'all', not '{argument}'")
        forgot = self.moves.reset()
        self.plan = self.program = None
        if argument == "all":
            self.session = Session(self.base_dir)
            self.moves = SessionMoves(self.session)
            self.entries.clear()
            return f"reset: the session is empty ({forgot} move(s) and every definition forgotten)"
        return f"reset: {forgot} move(s) forgotten; the next move starts from the object's declared pose"

    def _save(self, argument: str) -> str:
        """:save FILE"""
        path = self._path(argument, ":save")
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.source(), encoding="utf-8")
        return f"saved {argument}"

    def source(self) -> str:
        """The session as one program: definitions as typed (their ``run`` lines dropped), the
        statements run so far in a task ``repl_session``, and one ``run`` at the end."""
        parts: list[str] = []
        for entry in self.entries:
            text = "\n".join(line for line in entry.text.split("\n") if not _RUN_LINE.match(line))
            header = f"// from {entry.origin}\n" if entry.origin != REPL_FILE else ""
            parts.append(header + text.strip("\n"))
        if self.moves.typed:
            body = "\n".join("    " + line for typed in self.moves.typed for line in typed.text.split("\n"))
            parts.append(f"task repl_session() {{\n{body}\n}}\n\nrun repl_session()")
        elif self.session.run_call:
            parts.append(f"run {self.session.run_call}")
        return "\n\n".join(parts) + "\n"

    def _preview(self, argument: str) -> str:
        """:preview [PORT]: start the preview of the current plan, or say where it runs"""
        if self.plan is None:
            return "nothing planned yet: type a move or :plan TASK, then :preview"
        port = self.preview_port
        if argument:
            if not argument.isdigit():
                raise UsageError(f":preview takes a port number, not '{argument}'")
            port = int(argument)
        notices: list[str] = []
        if self.preview is None:
            from dexlang.preview import start_preview

            self.preview = start_preview(
                self.plan, self.program, self.moves.hand_model(self.program), port=port
            )
            self.preview.set_step(self.preview.step_count - 1)
            notices = self.preview.notices()
        return "\n".join([*notices, f"preview at {self.preview.url} (follows the session)"])

    def _quit(self, argument: str) -> str:
        """:quit"""
        self.finished = True
        return ""

    def close(self) -> None:
        """Stop the preview, if one runs."""
        if self.preview is not None:
            self.preview.stop()
            self.preview = None


def _check_method(name: str) -> None:
    """A UsageError unless ``name`` is a force method (:func:`dexlang.forces.methods.method_names`)."""
    if name not in method_names():
        raise UsageError(f"unknown method '{name}' (choose {', '.join(method_names())})")


def _awaits_more(text: str) -> bool:
    """Whether ``text`` stops short: it parses neither as statements nor as definitions, and at
    least one of the two parsers failed only because the text ended."""
    at_end = False
    for parser in (parse_statements, parse):
        try:
            parser(text, REPL_FILE)
            return False
        except SourceErrors as errors:
            at_end = at_end or all("end of file" in e.message for e in errors.errors)
    return at_end


def _interrupted(stop: KeyboardInterrupt, what: str, rest: str) -> str:
    """The message for Ctrl-C during ``what``."""
    where = f" {stop.where}" if isinstance(stop, Interrupted) else ""
    return f"interrupted: {what} was stopped{where}; nothing of it is kept, {rest}"


def _replanned(outcome: Outcome) -> list[str]:
    """The note that the earlier moves were planned again (the method or the world changed)."""
    if not outcome.replanned:
        return []
    note = (
        f"note: {outcome.why} changed: the session's {outcome.replanned} earlier move(s) were planned again"
    )
    if outcome.earlier_failed:
        return [note + ", and they fail now (this entry did not run; :reset forgets them)"]
    return [note]


def _with_verdict(table: str, plan: Any, program: Any) -> str:
    """The table and, when the plan is not ok, the same verdict as ``dex run`` gives."""
    from dexlang.runtime.report import verdict_text

    verdict = verdict_text(plan, program)
    return table if verdict is None else f"{table}\n{verdict}"

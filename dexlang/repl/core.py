"""The REPL's core: lines in, text out, no terminal involved (the front end is separate).

:class:`ReplCore` is fed one line at a time (:meth:`ReplCore.feed_line`).  Lines gather into
an *entry* while a block or bracket is open or the parser expects more (the prompt is then
``...``; a blank line ends an entry that has no open bracket); a complete entry is

* a **command** (``:help``, ``:load FILE``, ``:list``, ``:show NAME``, ``:plan [TASK]``,
  ``:method [NAME]``, ``:save FILE``, ``:preview [PORT]``, ``:quit``),
* **statements** (moves, task calls, ``grasp NAME``, ``repeat``): they run at once.  The
  session's statements so far plus the new ones are compiled together (so every move starts
  where the previous one ended) and planned by the runtime; the result table of the new moves is
  printed.  A physics error prints its place and caret and the statements are not kept;
* **definitions** (``use``, ``const``, ``hand``, ``object``, ``environment``, ``grasp {...}``,
  ``task``, ``run``): added to the :class:`dexlang.semantics.Session`.  ``run TASK(...)`` also
  plans that call.

Every error is printed as the compiler renders it (place, source line, caret, hint) and leaves
the session as it was.  The last plan can be shown in the browser (``:preview``), which is then
kept in step with every later plan.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from typing import Any

from dexlang.compiler import compile_checked
from dexlang.errors import (
    DexError,
    PhysicsError,
    SourceError,
    SourceErrors,
    SourceSpan,
    UsageError,
)
from dexlang.paths import path_problem
from dexlang.semantics.modules import read_source
from dexlang.semantics.session import Session
from dexlang.source import line_text
from dexlang.syntax import parse, parse_statements

__all__ = ["PROMPT", "CONTINUATION_PROMPT", "METHODS", "REPL_FILE", "ReplCore", "help_text"]

PROMPT = "dex> "
CONTINUATION_PROMPT = "... "
from dexlang.runtime.cli import METHODS  # noqa: E402  (one list for every front end)

REPL_FILE = "<repl>"

_STATEMENT_START = re.compile(
    r"^\s*(FREE_MOVE|GUARDED_MOVE|COMPLIANT_MOVE|repeat)\b|^\s*[A-Za-z_]\w*\s*\(|^\s*grasp\s+\w+\s*(;|$)"
)
_RUN_LINE = re.compile(r"^\s*run\s+[A-Za-z_]\w*\s*\(.*\)\s*;?\s*$")


def help_text() -> str:
    """The text of ``:help``."""
    from dexlang.repl.completion import COMMANDS

    lines = [
        "Type definitions (hand, object, environment, grasp, task, const, use) and they are",
        "kept; type statements (moves, task calls, grasp NAME) and they run at once.",
        "Lines continue while a { ( [ is open.  Commands:",
    ]
    lines += [f"  {name:<9} {hint}" for name, hint in COMMANDS.items()]
    return "\n".join(lines)


@dataclasses.dataclass
class _Entry:
    """One accepted input: its text and whether it was statements or definitions."""

    text: str
    kind: str  # "definitions" or "statements"
    origin: str = REPL_FILE


_USE_FILE = re.compile(r'^(\s*use\s+)"([^"]+)"', re.MULTILINE)


def _absolute_imports(text: str, directory: Path) -> str:
    """A loaded file's own ``use "relative.dex"`` imports made absolute: they resolve against
    the file's folder, not the REPL's, and stay valid in a ``:save`` d program anywhere."""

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
    ``:preview`` asks for by default.
    """

    def __init__(self, base_dir: str | Path = ".", method: str = "lp", preview_port: int = 8080) -> None:
        if method not in METHODS:
            raise UsageError(f"unknown method '{method}' (choose {', '.join(METHODS)})")
        self.base_dir = Path(base_dir).resolve()
        self.session = Session(self.base_dir)
        self.method = method
        self.preview_port = preview_port
        self.finished = False
        self.entries: list[_Entry] = []
        self.plan: Any = None  # dexlang.runtime Plan of the last planning
        self.program: Any = None
        self.preview: Any = None  # dexlang.preview.PreviewServer once started
        self._lines: list[str] = []
        self._moves_run = 0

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
        """Drop the lines of an incomplete entry (Ctrl-C)."""
        self._lines.clear()

    def statements_text(self) -> str:
        """The statements run so far, one entry after the other."""
        return "\n".join(e.text for e in self.entries if e.kind == "statements")

    # ------------------------------------------------------------------ input
    def feed_line(self, line: str) -> str:
        """Take one line; returns what to print (empty while an entry continues)."""
        if line.strip().startswith(":"):
            # a command is never part of an entry: it drops an unfinished one (e.g. :quit)
            self._lines.clear()
            return self.command(line.strip())
        if not self._lines and not line.strip():
            return ""
        self._lines.append(line)
        text = "\n".join(self._lines)
        two_blank = len(self._lines) >= 2 and not self._lines[-1].strip() and not self._lines[-2].strip()
        if not two_blank and not self.entry_is_complete(text):
            return ""
        self._lines.clear()
        return self.enter(text.rstrip("\n"))

    def flush_entry(self) -> str:
        """Enter an incomplete entry as it is (at end of input): it reports what is unclosed."""
        text = "\n".join(self._lines)
        self._lines.clear()
        return self.enter(text) if text.strip() else ""

    def enter(self, text: str) -> str:
        """Run one complete entry of statements or definitions."""
        try:
            if self._is_statements(text):
                return self._run_statements(text)
            return self._define(text, REPL_FILE)
        except DexError as err:
            return err.render()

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
        """Feed definitions to the session; a typed ``run`` is planned at once."""
        defined = self.session.feed(text, filename=origin)
        self.entries.append(_Entry(text, "definitions", origin))
        runs = [name for name, kind in defined if kind == "run"]
        described = ", ".join(f"{kind} {name}" for name, kind in defined if kind != "run")
        out = [f"defined {described}"] if described else []
        if runs and origin == REPL_FILE and self.session.run_call:
            out.append(self._plan_call(self.session.run_call))
        elif runs:
            out.append(f"(has run {self.session.run_call}: :plan plans it)")
        return "\n".join(out)

    # ------------------------------------------------------------------ statements
    def _run_statements(self, text: str) -> str:
        """Compile the session's statements plus ``text`` and plan them; keep ``text`` if it worked."""
        before = self.statements_text()
        offset = len(before.split("\n")) if before else 0
        joined = f"{before}\n{text}" if before else text
        try:
            program = compile_checked(*self.session.check_statements(joined, REPL_FILE))
        except SourceErrors as errors:
            raise SourceErrors([_relocate(e, offset) for e in errors.errors]) from None
        first_new = self._moves_run
        if len(program.moves) == first_new:
            self.entries.append(_Entry(text, "statements"))
            return "ok (no moves)"
        plan = self._planned(program)
        table = _table(plan, first_new)
        if plan.error is not None:
            return "\n".join([table, _physics(plan.error, joined, offset)])
        self.entries.append(_Entry(text, "statements"))
        self._moves_run = len(program.moves)
        self._adopt(plan, program)
        return _with_verdict(table, plan, program)

    def _planned(self, program: Any) -> Any:
        """Plan ``program`` with the current method."""
        from dexlang.runtime import plan_program

        return plan_program(program, self.method)

    def _adopt(self, plan: Any, program: Any) -> None:
        """Make ``plan`` the session's current plan and show it in a running preview."""
        self.plan, self.program = plan, program
        if self.preview is not None:
            from dexlang.plan import plan_to_json

            self.preview.update(plan_to_json(plan), program, _hand_model(program))

    def _plan_call(self, call: str) -> str:
        """Compile and plan a task call; it becomes the current plan."""
        program = compile_checked(*self.session.check_run(call))
        plan = self._planned(program)
        self._adopt(plan, program)
        from dexlang.runtime.report import summary_table

        return _with_verdict(summary_table(plan), plan, program)

    # ------------------------------------------------------------------ commands
    def command(self, line: str) -> str:
        """Run a ``:command`` line."""
        name, _, argument = line.partition(" ")
        argument = argument.strip()
        handlers = {
            ":help": self._help,
            ":load": self._load,
            ":list": self._list,
            ":show": self._show,
            ":plan": self._plan,
            ":method": self._method,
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

    def _help(self, argument: str) -> str:
        """:help"""
        return help_text()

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
        if not kinds and not self._moves_run:
            return "(nothing defined yet)"
        lines = [f"  {kind:<9} {name}" for name, kind in sorted(kinds.items(), key=lambda kv: (kv[1], kv[0]))]
        if self._moves_run:
            lines.append(f"  {self._moves_run} move(s) run in this session")
        return "\n".join(lines)

    def _show(self, argument: str) -> str:
        """:show NAME (a definition) or :show plan (the plan summary)"""
        if not argument:
            raise UsageError(":show needs a name, or 'plan' for the plan summary")
        if argument == "plan" and argument not in self.session.kinds():
            if self.plan is None:
                return "nothing planned yet: type a move or :plan TASK"
            from dexlang.runtime.report import summary_table

            return summary_table(self.plan)
        return self.session.definition(argument)

    def _plan(self, argument: str) -> str:
        """:plan [TASK] (default: the session's run)"""
        call = argument or self.session.run_call
        if not call:
            raise UsageError(":plan needs a task call, e.g. :plan main()")
        if "(" not in call:
            call = f"{call}()"
        return self._plan_call(call)

    def _method(self, argument: str) -> str:
        """:method [NAME]"""
        if not argument:
            return f"method {self.method} (choose {', '.join(METHODS)})"
        if argument not in METHODS:
            raise UsageError(f"unknown method '{argument}' (choose {', '.join(METHODS)})")
        self.method = argument
        return f"method {self.method}"

    def _save(self, argument: str) -> str:
        """:save FILE"""
        path = self._path(argument, ":save")
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.source(), encoding="utf-8")
        return f"saved {argument}"

    def source(self) -> str:
        """The session as one program: definitions as typed (their ``run`` lines dropped), the
        statements run so far in a task ``repl_session``, and one ``run`` at the end."""
        statements = [e.text for e in self.entries if e.kind == "statements"]
        parts: list[str] = []
        for entry in self.entries:
            if entry.kind != "definitions":
                continue
            text = "\n".join(line for line in entry.text.split("\n") if not _RUN_LINE.match(line))
            header = f"// from {entry.origin}\n" if entry.origin != REPL_FILE else ""
            parts.append(header + text.strip("\n"))
        if statements:
            body = "\n".join("    " + line for text in statements for line in text.split("\n"))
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
            from dexlang.plan import plan_to_json
            from dexlang.preview import start_preview

            self.preview = start_preview(
                plan_to_json(self.plan), self.program, _hand_model(self.program), port=port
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


def _hand_model(program: Any) -> Any:
    """The program's Pinocchio hand model."""
    from dexlang.kinematics import HandModel

    return HandModel.from_def(program.hand, Path(program.file).parent)


def _relocate(error: SourceError, offset: int) -> SourceError:
    """An error in the joined statements text, placed in the entry that was just typed."""
    span = error.span
    if span is None or span.file != REPL_FILE or span.line <= offset:
        return error
    end_line = span.end_line - offset if span.end_line is not None else None
    error.span = SourceSpan(span.file, span.line - offset, span.column, end_line, span.end_column)
    return error


def _table(plan: Any, first_move: int) -> str:
    """The result table of the moves from ``first_move`` on (without the stop line)."""
    from dexlang.runtime.report import summary_table

    return summary_table(dataclasses.replace(plan, moves=[m for m in plan.moves if m.index >= first_move]))


def _with_verdict(table: str, plan: Any, program: Any) -> str:
    """The table and, when the plan is not ok, the same verdict as ``dex run`` gives."""
    from dexlang.runtime.report import verdict_text

    verdict = verdict_text(plan, program)
    return table if verdict is None else f"{table}\n{verdict}"


def _physics(error: PhysicsError, joined: str, offset: int) -> str:
    """A physics error with its place in the typed entry and a caret under the move."""
    span = error.span
    if span is None or span.file != REPL_FILE or span.line <= offset:
        return error.render()
    error.source_line = line_text(joined, span.line)
    end_line = span.end_line - offset if span.end_line is not None else None
    error.span = SourceSpan(span.file, span.line - offset, span.column, end_line, span.end_column)
    return error.render()

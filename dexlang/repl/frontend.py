"""The REPL's terminal front end: prompt_toolkit on a terminal, a plain line loop otherwise.

On a terminal (stdin and stdout both TTYs) the prompt has line editing, a history kept across
runs in ``~/.dexlang_history`` (``DEXLANG_HISTORY`` overrides the path), tab completion
(:mod:`dexlang.repl.completion`), multi-line input (Enter inserts a new line while a block or
bracket is still open, ``... `` continuation prompt, and submits the whole entry once it is
complete) and a progress bar while a plan runs (:mod:`dexlang.repl.progress`).  Ctrl-C drops
the entry being typed, or stops the entry that runs (the core keeps the session as it was
before it); Ctrl-D on an empty line leaves at once, asking nothing.  Without a terminal
(pipes, files) lines are read one by one and fed to the same
:class:`~dexlang.repl.core.ReplCore`, so scripts behave like typed input (no progress bar).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import TextIO

from prompt_toolkit import PromptSession
from prompt_toolkit.history import FileHistory
from prompt_toolkit.key_binding import KeyBindings, KeyPressEvent

from dexlang.repl.completion import DexCompleter
from dexlang.repl.core import CONTINUATION_PROMPT, PROMPT, ReplCore
from dexlang.repl.progress import terminal_progress

__all__ = ["HISTORY_ENV", "history_path", "run_terminal", "run_plain", "run"]

HISTORY_ENV = "DEXLANG_HISTORY"
BANNER = "dexlang REPL - :help for commands, Ctrl-C stops a plan, :quit or Ctrl-D to leave"
#: What is printed when Ctrl-C arrives between entries (while output is written).
INTERRUPTED = "interrupted"


def history_path() -> Path:
    """Where the history lives: ``$DEXLANG_HISTORY`` or ``~/.dexlang_history``."""
    override = os.environ.get(HISTORY_ENV)
    return Path(override).expanduser() if override else Path.home() / ".dexlang_history"


def _key_bindings(core: ReplCore) -> KeyBindings:
    """Enter submits a complete entry and opens a new line inside an incomplete one."""
    bindings = KeyBindings()

    @bindings.add("enter")
    def _enter(event: KeyPressEvent) -> None:
        """Submit a complete entry, else open a new line."""
        buffer = event.current_buffer
        if core.entry_is_complete(buffer.text):
            buffer.validate_and_handle()
        else:
            buffer.insert_text("\n")

    return bindings


def _write(out: TextIO, text: str) -> None:
    """Write ``text`` with a final newline (nothing when empty)."""
    if text:
        out.write(text if text.endswith("\n") else text + "\n")
        out.flush()


def run_terminal(core: ReplCore) -> int:
    """The interactive loop on a terminal; returns the exit status."""
    path = history_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    session: PromptSession[str] = PromptSession(
        history=FileHistory(str(path)),
        completer=DexCompleter(core),
        complete_while_typing=False,
        multiline=True,
        key_bindings=_key_bindings(core),
        prompt_continuation=lambda width, line_number, soft_wrap: CONTINUATION_PROMPT,
    )
    core.progress = terminal_progress(sys.stdout)
    print(BANNER, flush=True)
    while not core.finished:
        try:
            text = session.prompt(PROMPT)
        except KeyboardInterrupt:  # while typing: the entry is dropped
            core.reset_entry()
            continue
        except EOFError:  # Ctrl-D
            break
        _feed_lines(core, text.split("\n"), sys.stdout)
    core.close()
    return 0


def _feed_lines(core: ReplCore, lines: list[str], out: TextIO) -> None:
    """Feed lines and write what they print.  The core turns Ctrl-C inside an entry into its
    message; one that arrives between lines (while output is written) drops the rest."""
    try:
        for line in lines:
            _write(out, core.feed_line(line))
    except KeyboardInterrupt:
        core.reset_entry()
        _write(out, INTERRUPTED)


def run_plain(core: ReplCore, stdin: TextIO, stdout: TextIO, prompts: bool) -> int:
    """Read lines from ``stdin`` until EOF or ``:quit``; prompts are written when ``prompts``."""
    while not core.finished:
        if prompts:
            stdout.write(core.prompt)
            stdout.flush()
        try:
            line = stdin.readline()
        except KeyboardInterrupt:
            core.reset_entry()
            _write(stdout, INTERRUPTED)
            continue
        if not line:
            break
        _feed_lines(core, [line.rstrip("\n")], stdout)
    if core.pending:
        _write(stdout, core.flush_entry())
    core.close()
    return 0


def run(core: ReplCore) -> int:
    """prompt_toolkit when both ends are terminals, else the plain loop."""
    if sys.stdin.isatty() and sys.stdout.isatty():
        return run_terminal(core)
    return run_plain(core, sys.stdin, sys.stdout, prompts=False)

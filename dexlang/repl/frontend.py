"""The REPL's terminal front end: prompt_toolkit on a terminal, a plain line loop otherwise.

On a terminal (stdin and stdout both TTYs) the prompt has line editing, a history kept across
runs in ``~/.dexlang_history`` (``DEXLANG_HISTORY`` overrides the path), tab completion
(:mod:`dexlang.repl.completion`) and multi-line input: Enter inserts a new line while a block
or bracket is still open (``... `` continuation prompt) and submits the whole entry once it is
complete.  Without a terminal (pipes, files) lines are read one by one and fed to the same
:class:`~dexlang.repl.core.ReplCore`, so scripts behave like typed input.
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

__all__ = ["HISTORY_ENV", "history_path", "run_terminal", "run_plain", "run"]

HISTORY_ENV = "DEXLANG_HISTORY"
BANNER = "dexlang REPL - :help for commands, :quit or Ctrl-D to leave"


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
    print(BANNER, flush=True)
    while not core.finished:
        try:
            text = session.prompt(PROMPT)
        except KeyboardInterrupt:
            core.reset_entry()
            continue
        except EOFError:
            break
        for line in text.split("\n"):
            _write(sys.stdout, core.feed_line(line))
    core.close()
    return 0


def run_plain(core: ReplCore, stdin: TextIO, stdout: TextIO, prompts: bool) -> int:
    """Read lines from ``stdin`` until EOF or ``:quit``; prompts are written when ``prompts``."""
    while not core.finished:
        if prompts:
            stdout.write(core.prompt)
            stdout.flush()
        line = stdin.readline()
        if not line:
            break
        _write(stdout, core.feed_line(line.rstrip("\n")))
    if core.pending:
        _write(stdout, core.flush_entry())
    core.close()
    return 0


def run(core: ReplCore) -> int:
    """prompt_toolkit when both ends are terminals, else the plain loop."""
    if sys.stdin.isatty() and sys.stdout.isatty():
        return run_terminal(core)
    return run_plain(core, sys.stdin, sys.stdout, prompts=False)

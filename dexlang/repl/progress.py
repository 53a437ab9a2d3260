"""The progress indicator shown while the REPL plans (on a terminal; nothing on pipes).

A :data:`Progress` is called with the number of steps to plan (at most: a guarded move may stop
early) and what is planned, and gives a context whose value is the callback the executor tells
of every ``n`` steps planned (``on_step``), or None.  :func:`no_progress` shows nothing (pipes,
tests); :func:`terminal_progress` draws the runtime's rich progress bar (steps done of the
total, elapsed and remaining time, and that Ctrl-C stops the plan) once a plan has run for
:data:`SHOW_AFTER` seconds, so that quick entries print only their result, and erases it when
the plan ends.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from typing import TextIO

from dexlang.runtime.progress import DelayedBar

__all__ = ["Progress", "SHOW_AFTER", "no_progress", "terminal_progress"]

#: A progress indicator: ``progress(total_steps, what)`` is a context giving ``on_step`` or None.
Progress = Callable[[int, str], AbstractContextManager[Callable[[int], None] | None]]

#: Seconds a plan runs before its progress bar is drawn.
SHOW_AFTER = 0.4


@contextmanager
def no_progress(total: int, what: str) -> Iterator[None]:
    """No indicator."""
    yield None


def terminal_progress(stream: TextIO) -> Progress:
    """The indicator for a terminal ``stream``: :class:`dexlang.runtime.progress.DelayedBar`
    after :data:`SHOW_AFTER` seconds, saying that Ctrl-C stops the plan."""

    @contextmanager
    def progress(total: int, what: str) -> Iterator[Callable[[int], None]]:
        with DelayedBar(total, what, "steps", stream, SHOW_AFTER, note="(Ctrl-C stops it)") as advance:
            yield advance

    return progress

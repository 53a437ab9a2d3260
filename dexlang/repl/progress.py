"""The progress indicator shown while the REPL plans (on a terminal; nothing on pipes).

A :data:`Progress` is called with the number of steps to plan (at most: a guarded move may stop
early) and what is planned, and gives a context whose value is the callback the executor tells
of every ``n`` steps planned (``on_step``), or None.  :func:`no_progress` shows nothing (pipes,
tests); :func:`terminal_progress` draws a rich progress bar (steps done of the total, elapsed
time, and that Ctrl-C stops the plan) once a plan has run for :data:`SHOW_AFTER` seconds, so
that quick entries print only their result, and erases it when the plan ends.  The bar redraws
on a timer of its own, so that it moves even while one long chunk of steps is being planned.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from typing import Any, TextIO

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
    """The indicator for a terminal ``stream``: a transient rich progress bar."""

    @contextmanager
    def progress(total: int, what: str) -> Iterator[Callable[[int], None]]:
        bar = _DelayedBar(stream, total, what)
        try:
            yield bar.advance
        finally:
            bar.close()

    return progress


class _DelayedBar:
    """A rich progress bar that appears after SHOW_AFTER seconds and is erased when closed."""

    def __init__(self, stream: TextIO, total: int, what: str) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self._progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("steps"),
            TimeElapsedColumn(),
            TextColumn("(Ctrl-C stops it)"),
            console=Console(file=stream),
            transient=True,
        )
        self._task: Any = self._progress.add_task(what, total=max(total, 1))
        self._lock = threading.Lock()
        self._shown = self._closed = False
        self._timer = threading.Timer(SHOW_AFTER, self._show)
        self._timer.daemon = True
        self._timer.start()

    def _show(self) -> None:
        with self._lock:
            if not self._closed:
                self._progress.start()
                self._shown = True

    def advance(self, steps: int) -> None:
        """``steps`` more steps are planned."""
        self._progress.advance(self._task, steps)

    def close(self) -> None:
        """Stop the timer and erase the bar (if it was drawn)."""
        self._timer.cancel()
        with self._lock:
            self._closed = True
            if self._shown:
                self._progress.stop()

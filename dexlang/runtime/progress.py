"""Progress bars for work that takes more than a second, on a terminal only: one rich bar.

:class:`DelayedBar` is a context manager around the work; its value is the callback that counts
the work done (``advance(n)``).  Nothing is drawn unless the output is a terminal and the work
is still running ``delay`` seconds after it started (quick work stays silent; a pipe or a log
file never gets a bar); then a rich progress bar shows what is done, how much of the total, the
elapsed and the remaining time.  rich redraws it from a thread of its own, so that it keeps
moving while a slow step (a ``planning`` chunk, a sweep's chunk) computes.  The bar is erased
when the work ends, before what is printed next.

The three users: ``dex run`` (:class:`PlanProgress`: the steps planned, whatever the method),
the REPL (:mod:`dexlang.repl.progress`: the same, saying that Ctrl-C stops the plan) and
``dex sweep`` (the points planned, at once).
"""

from __future__ import annotations

import sys
import threading
from types import TracebackType
from typing import IO, TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Callable

    from rich.progress import Progress, TaskID

__all__ = ["DELAY", "DelayedBar", "PlanProgress"]

#: Seconds a plan runs before its progress bar appears.
DELAY = 1.0


class DelayedBar:
    """``with DelayedBar(total, label, unit) as advance: ...``: ``total`` the most units of work
    (the bar's end), ``label`` what is done (``planning (lp)``), ``unit`` its unit (``steps``),
    ``file`` where the bar goes (standard error), ``delay`` the seconds before it appears (0: at
    once), ``note`` a last column (``(Ctrl-C stops it)``)."""

    def __init__(
        self,
        total: int,
        label: str,
        unit: str,
        file: IO[str] | None = None,
        delay: float = DELAY,
        note: str | None = None,
    ) -> None:
        self.total = max(total, 1)
        self.label, self.unit, self.note = label, unit, note
        self.file = file if file is not None else sys.stderr
        self.delay = delay
        self.done = 0
        self._lock = threading.Lock()
        self._closed = False
        self._progress: Progress | None = None
        self._task: TaskID | None = None
        self._timer: threading.Timer | None = None

    def __enter__(self) -> Callable[[int], None]:
        return self.start()

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self.close()

    def start(self) -> Callable[[int], None]:
        """Start the delay (on a terminal); returns :meth:`advance`."""
        if not self.file.isatty():
            return self.advance
        if self.delay <= 0.0:  # at once
            self._start()
        else:
            self._timer = threading.Timer(self.delay, self._start)
            self._timer.daemon = True
            self._timer.start()
        return self.advance

    def advance(self, count: int) -> None:
        """Count ``count`` more units done."""
        with self._lock:
            self.done += count
            if self._progress is not None and self._task is not None:
                self._progress.update(self._task, completed=min(self.done, self.total))

    def _start(self) -> None:
        """Show the bar (on the timer's thread), unless the work has ended meanwhile."""
        from rich.console import Console
        from rich.markup import escape
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            SpinnerColumn,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        with self._lock:
            if self._closed:
                return
            note = () if self.note is None else (TextColumn(escape(self.note)),)
            self._progress = Progress(
                SpinnerColumn(),
                TextColumn(escape(self.label)),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn(escape(self.unit)),
                TimeElapsedColumn(),
                TextColumn("remaining"),
                TimeRemainingColumn(),
                *note,
                console=Console(file=self.file, force_terminal=True),
                transient=True,
            )
            self._task = self._progress.add_task(self.label, total=self.total, completed=self.done)
            self._progress.start()

    def close(self) -> None:
        """Stop the delay and erase the bar (if it was drawn)."""
        if self._timer is not None:
            self._timer.cancel()
        with self._lock:
            self._closed = True
            if self._progress is not None:
                self._progress.stop()


class PlanProgress(DelayedBar):
    """``with PlanProgress(total, method) as on_step: plan_program(program, method, on_step)``:
    ``total`` the program's samples (the most steps the plan can have; a guarded move stops
    early), ``file`` where the bar goes (standard error), ``delay`` the seconds before it appears."""

    def __init__(self, total: int, method: str, file: IO[str] | None = None, delay: float = DELAY) -> None:
        super().__init__(total, f"planning ({method})", "steps", file, delay)
        self.method = method

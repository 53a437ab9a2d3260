"""A progress bar for plans that take more than a second (``dex run``), whatever the method.

:class:`PlanProgress` is a context manager around planning: it gives the ``on_step`` callback
that :func:`dexlang.runtime.plan_program` calls with the number of steps each chunk recorded.
Nothing is drawn unless the output is a terminal and the plan is still running :data:`DELAY`
seconds after it started (a quick plan stays silent; a pipe or a log file never gets a bar);
then a rich progress bar shows the method, the steps planned out of at most the program's
samples (a guarded move stops early), the elapsed and the remaining time.  rich redraws it from
a thread of its own, so that it keeps moving while a slow method (``planning``,
``hooke-jeeves``) computes a chunk.  The bar is erased when planning ends, before the table.
"""

from __future__ import annotations

import sys
import threading
from types import TracebackType
from typing import IO, TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Callable

    from rich.progress import Progress, TaskID

__all__ = ["DELAY", "PlanProgress"]

#: Seconds a plan runs before its progress bar appears.
DELAY = 1.0


class PlanProgress:
    """``with PlanProgress(total, method) as on_step: plan_program(program, method, on_step)``:
    ``total`` the program's samples (the most steps the plan can have), ``file`` where the bar
    goes (standard error), ``delay`` the seconds before it appears (0: at once)."""

    def __init__(self, total: int, method: str, file: IO[str] | None = None, delay: float = DELAY) -> None:
        self.total = total
        self.method = method
        self.file = file if file is not None else sys.stderr
        self.delay = delay
        self.done = 0
        self._lock = threading.Lock()
        self._closed = False
        self._progress: Progress | None = None
        self._task: TaskID | None = None
        self._timer: threading.Timer | None = None

    def __enter__(self) -> Callable[[int], None]:
        if not self.file.isatty():
            return self.advance
        if self.delay <= 0.0:  # at once
            self._start()
        else:
            self._timer = threading.Timer(self.delay, self._start)
            self._timer.daemon = True
            self._timer.start()
        return self.advance

    def advance(self, steps: int) -> None:
        """Count ``steps`` more planned steps."""
        with self._lock:
            self.done += steps
            if self._progress is not None and self._task is not None:
                self._progress.update(self._task, completed=min(self.done, self.total))

    def _start(self) -> None:
        """Show the bar (on the timer's thread), unless planning has ended meanwhile."""
        from rich.console import Console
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
            self._progress = Progress(
                SpinnerColumn(),
                TextColumn("planning ({task.fields[method]})"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("steps"),
                TimeElapsedColumn(),
                TextColumn("remaining"),
                TimeRemainingColumn(),
                console=Console(file=self.file, force_terminal=True),
                transient=True,
            )
            self._task = self._progress.add_task(
                "plan", total=self.total, completed=self.done, method=self.method
            )
            self._progress.start()

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        if self._timer is not None:
            self._timer.cancel()
        with self._lock:
            self._closed = True
            if self._progress is not None:
                self._progress.stop()

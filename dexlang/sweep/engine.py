"""The sweep engine on Dask distributed: an embedded ``LocalCluster`` or an existing cluster.

:class:`Engine` starts, by default, a ``LocalCluster`` of ``workers`` processes with one
thread each (the planner holds the GIL in numpy and Pinocchio, so processes, not threads),
its scheduler and its dashboard bound to 127.0.0.1; with ``scheduler`` it connects to an
existing one (``tcp://HOST:PORT``, started with ``dask scheduler`` and ``dask worker``).

:meth:`Engine.run` sends the points out in chunks, each chunk one Dask task
(:func:`dexlang.sweep.point.evaluate_chunk`) that carries the program bundle.  Chunk sizes
follow guided self-scheduling: the first chunks hold one point each, then as many points as
take about :data:`CHUNK_SECONDS` at the mean time per point measured so far (longer on a
cluster so large that the scheduler would otherwise be busy: :data:`SCHEDULER_SHARE`), but
never more than the remaining points spread over twice the cluster's threads (so the last
chunks are small and the workers finish together).  At most two chunks per worker thread are
submitted at a time (one running, one queued), so neither the driver nor the scheduler holds
more than that however many points a sweep has, and a new worker is used as soon as it joins.

A worker that dies (killed, out of memory) loses its running chunk; the scheduler gives it to
another worker.  A chunk whose workers keep dying (``KilledWorker``, Dask's
``distributed.scheduler.allowed-failures``) is split into single points, and a single point
that kills its workers becomes a row with status ``error`` saying so: the sweep goes on.
"""

from __future__ import annotations

import itertools
import logging
import math
import os
import socket
import uuid
from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np

from dexlang.errors import UsageError
from dexlang.sweep.point import RESULT_COLUMNS, PointResult, SweepJob, evaluate_chunk

__all__ = [
    "Engine",
    "ChunkSizer",
    "CHUNK_SECONDS",
    "TASK_COST",
    "SCHEDULER_SHARE",
    "MAX_CHUNK",
    "CONNECT_TIMEOUT",
]

#: A point as sent to a worker: its number and its swept values (SI).
Point = tuple[int, tuple[float, ...]]

#: The planning time a chunk aims at (s) on a small cluster: Dask's cost per task (about
#: 1 ms, measured by benchmarks/sweep) stays below 1 %.
CHUNK_SECONDS = 1.0
#: The scheduler's time per task (s, Dask's documented order of magnitude) and the share of
#: one scheduler core the sweep may take: on a large cluster chunks grow to keep the
#: scheduler's load at that share (1,000 worker threads: 5 s chunks, 200 tasks a second).
TASK_COST = 1e-3
SCHEDULER_SHARE = 0.2
#: The most points in one chunk.
MAX_CHUNK = 1000
#: How long to try to reach an existing scheduler (s).
CONNECT_TIMEOUT = 10.0


class ChunkSizer:
    """Chunk sizes from the measured time per point (see the module's doc)."""

    def __init__(self, seconds: float = CHUNK_SECONDS) -> None:
        self.seconds = seconds
        self.mean: float | None = None  # exponentially weighted mean time per point, s
        self._weight = 0.0

    def observe(self, results: list[PointResult]) -> None:
        """Learn from finished points (their ``wall_time``)."""
        for result in results:
            t = float(result.row["wall_time"] or 0.0)
            self._weight = min(self._weight + 1.0, 50.0)
            self.mean = t if self.mean is None else self.mean + (t - self.mean) / self._weight

    def size(self, remaining: int, threads: int) -> int:
        """How many of ``remaining`` points the next chunk takes on ``threads`` threads."""
        seconds = max(self.seconds, threads * TASK_COST / SCHEDULER_SHARE)
        want = 1 if self.mean is None else math.ceil(seconds / max(self.mean, 1e-6))
        guided = math.ceil(remaining / (2 * max(threads, 1)))
        return max(1, min(want, guided, MAX_CHUNK))


def _probe(address: str) -> None:
    """Fail at once, with the reason, when a ``tcp://HOST:PORT`` scheduler cannot be reached
    (Dask itself retries until its timeout); other protocols are left to Dask."""
    scheme, sep, rest = address.partition("://")
    if sep and scheme != "tcp":
        return
    host, _, port = (rest if sep else address).rpartition(":")
    if not host or not port.isdigit():
        raise UsageError(f"--scheduler {address}: expected tcp://HOST:PORT, e.g. tcp://127.0.0.1:8786")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT).close()
    except OSError as exc:
        raise UsageError(
            f"--scheduler {address}: cannot reach the scheduler ({exc.strerror or exc})"
        ) from None


_DIED = "the worker process died while planning this point, each time it was tried ({})"


def _lost_row(job: SweepJob, index: int, point: tuple[float, ...], message: str) -> PointResult:
    """The row of a point whose chunk came back with no result: status ``error``."""
    row: dict[str, Any] = {"point": index, **job.parameter_columns(point), **dict.fromkeys(RESULT_COLUMNS)}
    row.update(status="error", wall_time=0.0, error=message)
    return PointResult(row)


class Engine:
    """A Dask client on an embedded LocalCluster or on an existing scheduler (a context
    manager: the cluster it started is closed on leaving)."""

    def __init__(
        self,
        *,
        scheduler: str | None = None,
        workers: int | None = None,
        dashboard: str = "127.0.0.1:8787",
    ) -> None:
        self.scheduler = scheduler
        self.workers = workers or os.cpu_count() or 1
        self.dashboard = dashboard
        self.cluster: Any = None
        self.client: Any = None

    def __enter__(self) -> Engine:
        try:
            self._start()
        except BaseException:  # Ctrl-C while the cluster starts: stop what did start
            self.__exit__()
            raise
        return self

    def _start(self) -> None:
        from distributed import Client, LocalCluster

        if self.scheduler is None:
            self.cluster = LocalCluster(
                n_workers=self.workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                scheduler_port=0,
                dashboard_address=self.dashboard,
                silence_logs=logging.ERROR,
            )
            self.client = Client(self.cluster)
            return
        _probe(self.scheduler)
        try:
            self.client = Client(self.scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, ValueError, TypeError) as exc:
            raise UsageError(f"--scheduler {self.scheduler}: cannot reach the scheduler ({exc})") from None

    def __exit__(self, *exc: object) -> None:
        if self.client is not None:
            self.client.close()
            self.client = None
        if self.cluster is not None:
            self.cluster.close()
            self.cluster = None

    @property
    def dashboard_link(self) -> str | None:
        """The dashboard's address, if the scheduler serves one."""
        try:
            return str(self.client.dashboard_link)
        except (AttributeError, KeyError):
            return None

    def threads(self) -> int:
        """The worker threads the cluster has now."""
        return int(sum(self.client.nthreads().values()))

    def run(
        self,
        job: SweepJob,
        points: np.ndarray,
        indices: np.ndarray,
        on_results: Callable[[list[PointResult]], None],
        sizer: ChunkSizer | None = None,
    ) -> None:
        """Plan ``points`` (n x k, SI; ``indices`` their point numbers), calling
        ``on_results`` with each finished chunk's results, in the order they finish."""
        from distributed import KilledWorker, as_completed

        sizer = sizer or ChunkSizer()
        cursor = 0  # points[cursor:] are still to be sent; only chunks in flight are tuples
        alone: deque[Point] = deque()  # points of chunks whose workers died: one per task
        running: dict[Any, list[Point]] = {}
        finished = as_completed()
        tag = uuid.uuid4().hex[:8]
        serial = itertools.count()

        def submit() -> None:
            nonlocal cursor
            threads = max(self.threads(), 1)
            while (cursor < len(points) or alone) and len(running) < 2 * threads:
                if alone:
                    chunk = [alone.popleft()]
                else:
                    end = cursor + sizer.size(len(points) - cursor, threads)
                    chunk = [
                        (int(i), tuple(map(float, p)))
                        for i, p in zip(indices[cursor:end], points[cursor:end])
                    ]
                    cursor = min(end, len(points))
                key = f"dex-sweep-{tag}-{next(serial)}"
                future = self.client.submit(evaluate_chunk, job, chunk, key=key, pure=False)
                running[future] = chunk
                finished.add(future)

        submit()
        try:
            for future in finished:
                chunk = running.pop(future)
                try:
                    results = future.result()
                except KilledWorker as exc:  # the workers running it kept dying
                    if len(chunk) > 1:
                        alone.extend(chunk)
                        submit()
                        continue
                    results = [_lost_row(job, *chunk[0], _DIED.format(exc))]
                except Exception as exc:  # a chunk that could not be sent or returned: a bug
                    results = [_lost_row(job, *p, f"{type(exc).__name__}: {exc}") for p in chunk]
                sizer.observe(results)
                on_results(results)
                submit()
        finally:
            if running:
                self.client.cancel(list(running))

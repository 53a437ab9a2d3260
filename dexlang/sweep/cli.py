"""``dex sweep FILE``: plan a program at many points of a parameter space, on Dask.

:func:`add_parser` registers the subcommand and imports nothing heavy (``dex check`` starts
without Dask or numpy-heavy stages).  :func:`run_sweep`, its handler:

1. reads the options (:mod:`dexlang.sweep.space`) and checks them against the program: every
   name, unit, dimension and range, and the program checked with the values at every corner
   of the space (up to :data:`MAX_CORNERS` corners; beyond, the two extreme corners), so a bad
   sweep is a usage error (exit 2) before any cluster starts;
2. opens the results file (:mod:`dexlang.sweep.results`), with ``--resume`` leaving out the
   points already in it;
3. plans the rest on the engine (:mod:`dexlang.sweep.engine`), appending each finished chunk's
   rows (and with ``--keep-plans DIR`` writing each point's plan as ``DIR/point-NNNNNN.json``);
   a progress bar with ETA on standard error when it is a terminal;
4. prints a summary (:mod:`dexlang.sweep.summary`) and with ``--plot DIR`` draws the figures
   (:mod:`dexlang.sweep.plots`).

Ctrl-C (or SIGTERM) stops the sweep: the rows so far are in the file (the Parquet file
written from its journal), ``--resume`` completes it, and the exit status is 130.  Exit status
0 when every point was planned, whatever its plan's status; 1 for errors in the program; 2
for usage errors.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from pathlib import Path
from typing import Any

from dexlang.errors import UsageError
from dexlang.runtime.cli import METHODS
from dexlang.runtime.progress import DelayedBar

__all__ = ["add_parser", "run_sweep", "MAX_CORNERS"]

#: The most corners of the space checked before a sweep starts.
MAX_CORNERS = 64


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``dex sweep`` (its handler is :func:`run_sweep`)."""
    parser = subparsers.add_parser(
        "sweep",
        help="plan a program over a grid or sample of parameter values, on Dask",
        description="Plan FILE once per point of a parameter space and write one row per point "
        "(status, least margin and where it binds, insertion outcome, torque ratio, wall time) "
        "to RESULTS (.parquet or .jsonl). NAME is a const of the program or a parameter of the "
        "task that 'run' calls; values have the language's units. Runs on an embedded Dask "
        "LocalCluster, or on an existing cluster with --scheduler.",
    )
    parser.add_argument("file", metavar="FILE", help="the .dex program")
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=LO..HI:N",
        help="sweep NAME over N evenly spaced values from LO to HI, e.g. err_x=-5mm..5mm:21; "
        "several make a grid",
    )
    parser.add_argument(
        "--samples",
        type=int,
        metavar="N",
        help="draw N points of a scrambled Sobol' sequence over the --param ranges instead of "
        "the grid (:N may be left out; N a power of two is best balanced)",
    )
    parser.add_argument("--seed", type=int, metavar="S", help="the seed of --samples (default 0)")
    parser.add_argument(
        "--set", action="append", default=[], metavar="NAME=VALUE", help="fix NAME to VALUE, e.g. mu=0.5"
    )
    parser.add_argument(
        "--out", required=True, metavar="RESULTS", help="the results file: NAME.parquet or NAME.jsonl"
    )
    parser.add_argument(
        "--resume", action="store_true", help="skip the points already in RESULTS and add the rest"
    )
    parser.add_argument("--method", choices=METHODS, default="lp", help="internal-force method (default lp)")
    parser.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the embedded cluster (default: the cores)",
    )
    parser.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="use an existing Dask cluster instead of an embedded one",
    )
    parser.add_argument(
        "--dashboard",
        default="127.0.0.1:8787",
        metavar="HOST:PORT",
        help="where the embedded cluster serves its dashboard (default 127.0.0.1:8787; another "
        "port when taken, :0 for any)",
    )
    parser.add_argument(
        "--plot", metavar="DIR", help="draw the margin and outcome over one or two parameters"
    )
    parser.add_argument(
        "--keep-plans", metavar="DIR", help="write each point's plan (dexlang.plan/1) into DIR"
    )
    parser.set_defaults(handler=run_sweep)
    return parser


# ---------------------------------------------------------------------- checking the options


def _check_options(args: argparse.Namespace) -> None:
    if not args.param:
        raise UsageError("dex sweep: give at least one --param NAME=LO..HI:N")
    if args.samples is not None and args.samples < 1:
        raise UsageError("--samples: N must be at least 1")
    if args.seed is not None and args.samples is None:
        raise UsageError("--seed draws the points of --samples; give --samples N too")
    if args.workers is not None and args.workers < 1:
        raise UsageError("--workers: N must be at least 1")
    if args.workers is not None and args.scheduler:
        raise UsageError("--workers sizes the embedded cluster; an existing one (--scheduler) has its own")
    if args.plot and len(args.param) > 2:
        raise UsageError(
            f"--plot draws the margin over one or two parameters; this sweep has {len(args.param)}"
            "\nhint: read the results file into your own plots"
        )


def _check_names(ranges: list[Any], fixed: list[Any]) -> None:
    from dexlang.sweep.point import RESULT_COLUMNS

    seen: set[str] = set()
    for item in [*ranges, *fixed]:
        if item.name in seen:
            raise UsageError(f"'{item.name}' is given twice (--param and --set name one value each)")
        if item.name in (*RESULT_COLUMNS, "point"):
            raise UsageError(f"'{item.name}' is a column of the results; a swept name cannot be one")
        seen.add(item.name)


def _corners(ranges: list[Any]) -> list[tuple[float, ...]]:
    """The corners of the swept box (:func:`dexlang.boxes.box_corners`' order), or its two
    extreme corners where it has more than :data:`MAX_CORNERS`."""
    from dexlang.boxes import box_corners

    lo, hi = [r.lo for r in ranges], [r.hi for r in ranges]
    if 2 ** len(ranges) <= MAX_CORNERS:
        return [tuple(c) for c in box_corners(lo, hi).tolist()]
    return [tuple(lo), tuple(hi)]


def _check_corners(program: Any, job: Any, ranges: list[Any]) -> None:
    """Check (and compile) the program at every corner of the space."""
    from dexlang.errors import SourceErrors

    for corner in _corners(ranges):
        try:
            program.compile(job.values(corner))
        except SourceErrors as exc:
            where = ", ".join(f"{r.name} = {r.shown(v)}" for r, v in zip(ranges, corner, strict=True))
            options = ", ".join(f"--param {r.text}" for r in ranges)
            raise UsageError(
                f"{options}: the program does not check at {where}:\n{exc.render()}"
                "\nhint: narrow the range to values the program accepts"
            ) from None


# ---------------------------------------------------------------------- the sweep


def _space(args: argparse.Namespace, ranges: list[Any]) -> Any:
    import numpy as np

    from dexlang.sweep.space import grid, sobol

    if args.samples is None:
        return np.array(grid(ranges), dtype=float)
    return np.array(sobol(ranges, args.samples, args.seed or 0), dtype=float)


class _Sink:
    """Where finished chunks go: the results file, kept plans, the progress bar."""

    def __init__(self, results: Any, keep_plans: Path | None, total: int) -> None:
        self.results = results
        self.keep_plans = keep_plans
        self.done = 0
        self.bar = DelayedBar(total, "sweeping", "points", sys.stderr, delay=0.0)
        self.advance = self.bar.advance

    def start(self) -> None:
        """Show the progress bar (on a terminal), once the sweep is under way."""
        self.bar.start()

    def __call__(self, chunk: list[Any]) -> None:
        self.results.append([r.row for r in chunk])
        if self.keep_plans is not None:
            for r in chunk:
                if r.plan is not None:
                    target = self.keep_plans / f"point-{r.row['point']:06d}.json"
                    target.write_text(json.dumps(r.plan, separators=(",", ":")) + "\n", encoding="utf-8")
        self.done += len(chunk)
        self.advance(len(chunk))

    def close(self) -> None:
        self.bar.close()


def _folder(option: str, name: str | None) -> Path | None:
    """The folder ``name`` of ``option``, made now (before any cluster starts)."""
    if not name:
        return None
    path = Path(name)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{option} {name}: cannot make the folder ({exc.strerror})") from None
    return path


def _interrupt(signum: int, frame: Any) -> None:
    """SIGTERM: stop as Ctrl-C does."""
    raise KeyboardInterrupt


def run_sweep(args: argparse.Namespace) -> int:
    """Handler of ``dex sweep``; returns the exit status."""
    import numpy as np

    from dexlang.semantics.units import Quantity
    from dexlang.sweep.bundle import Prepared, make_bundle
    from dexlang.sweep.overrides import check_override
    from dexlang.sweep.point import SweepJob
    from dexlang.sweep.results import ResultFile, done_mask, schema
    from dexlang.sweep.space import parse_fixed, parse_range

    _check_options(args)
    path = Path(args.file)
    if not path.is_file():
        raise UsageError(f"no such file: {args.file}")
    ranges = [parse_range(text, need_count=args.samples is None) for text in args.param]
    fixed = [parse_fixed(text) for text in args.set]
    _check_names(ranges, fixed)
    program = Prepared(path)
    for r in ranges:
        check_override(program.table, r.name, Quantity(r.lo, r.dim), f"--param {r.text}", scalar=True)
    for f in fixed:
        check_override(program.table, f.name, f.value, f"--set {f.text}", scalar=False)
    job = SweepJob(
        make_bundle(path, program),
        args.method,
        tuple(r.name for r in ranges),
        tuple(r.dim for r in ranges),
        tuple((f.name, f.value) for f in fixed),
        keep_plans=bool(args.keep_plans),
    )
    _check_corners(program, job, ranges)
    points = _space(args, ranges)
    fixed_columns = job.parameter_columns(tuple(points[0]))
    parameters = [(name, isinstance(fixed_columns[name], list)) for name in fixed_columns]
    results = ResultFile(Path(args.out), schema(parameters))
    existing = results.open(resume=args.resume)
    fixed_values = {f.name: fixed_columns[f.name] for f in fixed}
    todo = ~done_mask(points, existing, list(job.names), fixed_values)
    keep = _folder("--keep-plans", args.keep_plans)
    _folder("--plot", args.plot)
    return _sweep(args, job, ranges, points, np.flatnonzero(todo), results, keep, fixed_values)


def _sweep(
    args: argparse.Namespace,
    job: Any,
    ranges: list[Any],
    points: Any,
    todo: Any,
    results: Any,
    keep: Path | None,
    fixed: dict[str, Any],
) -> int:
    from dexlang.sweep.engine import Engine
    from dexlang.sweep.results import select
    from dexlang.sweep.summary import summary

    total = len(points)
    out = sys.stdout
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _interrupt)
    sink = _Sink(results, keep, len(todo))
    complete = False
    try:
        if len(todo):
            with Engine(scheduler=args.scheduler, workers=args.workers, dashboard=args.dashboard) as engine:
                link = engine.dashboard_link
                print(
                    f"dex sweep: {len(todo)} of {total} points of {args.file} on {engine.threads()} "
                    f"worker thread(s)" + (f", dashboard {link}" if link else ""),
                    file=out,
                    flush=True,
                )
                sink.start()
                engine.run(job, points[todo], todo, sink)
        else:
            print(f"dex sweep: all {total} points are in {args.out} already", file=out)
        complete = True
    except KeyboardInterrupt:
        print(
            f"interrupted: {sink.done} of {len(todo)} points planned; {args.out} holds every finished "
            f"point, --resume completes it",
            file=sys.stderr,
        )
    finally:
        sink.close()
        results.close(complete=complete)
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    if not complete:
        return 130
    table = select(results.read(), points, list(job.names), fixed)
    print(summary(table, ranges, args.out), file=out)
    if args.plot:
        from dexlang.sweep.plots import write_plots

        for figure in write_plots(table, ranges, Path(args.plot)):
            print(f"wrote {figure}", file=out)
    return 0

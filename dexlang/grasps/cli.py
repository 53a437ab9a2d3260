"""``dex grasps FILE``: choose a program's grasp - candidates over its ranges, ranked by the task.

``dex grasps FILE [--candidates N] [--seed S] [--top K] [--json OUT] [--plot DIR] [--method M]
[--workers N | --scheduler tcp://HOST:PORT]`` samples ``N`` candidates over the program's
contact ranges and ``grasp best of`` choices, screens them, refines the best and plans the top
``K`` in full (:mod:`dexlang.grasps.search`); prints the ranking
(:func:`dexlang.grasps.report.ranking_table`), writes every candidate as JSON
(``dexlang.grasps/1``) and a figure comparing the top ``K`` over time.  The candidates are
evaluated in this process, or with ``--workers`` / ``--scheduler`` on ``dex sweep``'s Dask
engine (:mod:`dexlang.grasps.distribute`).  Exit status 0 when the best grasp carries the task
(its plan is ``ok``), 1 when none does or the program has errors, 2 for usage errors.

The registrar imports nothing heavy.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from dexlang.forces.methods import method_names, method_summary

__all__ = ["add_parser", "run_grasps", "positive_int"]


def positive_int(text: str) -> int:
    """An argparse type: a whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got '{text}'") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1, got {value}")
    return value


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``dex grasps`` (its handler is :func:`run_grasps`)."""
    from dexlang.grasps.defaults import DEFAULT_CANDIDATES, DEFAULT_TOP

    parser = subparsers.add_parser(
        "grasps",
        help="choose the grasp: candidates over the contact ranges, ranked by the task margin",
        description="Sample candidate grasps over FILE's contact ranges and 'grasp best of' choices, "
        "screen them, refine the best, plan the top K in full and rank them by the task-wide least "
        "margin (every move, step and force-area vertex).",
    )
    parser.add_argument("file", metavar="FILE", help="the .dex program")
    parser.add_argument(
        "--candidates",
        type=positive_int,
        default=DEFAULT_CANDIDATES,
        metavar="N",
        help=f"candidates sampled (default {DEFAULT_CANDIDATES})",
    )
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="the sample's seed (default 0)")
    parser.add_argument(
        "--top",
        type=positive_int,
        default=DEFAULT_TOP,
        metavar="K",
        help=f"candidates planned in full and ranked (default {DEFAULT_TOP})",
    )
    parser.add_argument(
        "--json", metavar="OUT", help="write every candidate as JSON ('-' for standard output)"
    )
    parser.add_argument("--plot", metavar="DIR", help="write the top K's margins over time into DIR")
    parser.add_argument(
        "--method",
        choices=method_names(),
        default="lp",
        help="internal-force method: " + "; ".join(f"{m}: {method_summary(m)}" for m in method_names()),
    )
    parser.add_argument(
        "--workers",
        type=positive_int,
        default=1,
        metavar="N",
        help="worker processes: 1 (default) evaluates the candidates in this process, more start an "
        "embedded Dask cluster (dex sweep's engine)",
    )
    parser.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="evaluate the candidates on an existing Dask cluster"
    )
    parser.add_argument(
        "--dashboard",
        default="127.0.0.1:8787",
        metavar="HOST:PORT",
        help="where an embedded cluster serves its dashboard (default 127.0.0.1:8787; :0 for any port)",
    )
    parser.set_defaults(handler=run_grasps)
    return parser


def _check_outputs(args: argparse.Namespace) -> None:
    """The output paths, checked before anything is planned (as ``dex run`` checks them)."""
    from dexlang.paths import output_file, output_folder

    if args.json is not None:
        output_file(args.json, "--json")
    if args.plot is not None:
        output_folder(args.plot, "--plot")


def _on_cluster(
    args: argparse.Namespace, path: Path, program: Any, settings: dict[str, Any], out: Any
) -> Any:
    """The search with its stages on a Dask cluster (``--workers`` > 1 or ``--scheduler``)."""
    from dexlang.grasps.distribute import Runner
    from dexlang.grasps.search import search
    from dexlang.sweep.bundle import Prepared, make_bundle
    from dexlang.sweep.engine import Engine

    bundle = make_bundle(path, Prepared(path))
    with Engine(scheduler=args.scheduler, workers=args.workers, dashboard=args.dashboard) as engine:
        link = engine.dashboard_link
        print(
            f"dex grasps: candidates of {path} on {engine.threads()} worker thread(s)"
            + (f", dashboard {link}" if link else ""),
            file=out,
            flush=True,
        )
        return search(program, runner=Runner(engine), bundle=bundle, **settings)


def run_grasps(args: argparse.Namespace) -> int:
    """Handler of ``dex grasps``."""
    from dexlang.compiler import compile_file
    from dexlang.grasps.report import ranking_table, search_to_json
    from dexlang.grasps.search import search
    from dexlang.paths import input_file

    path = input_file(args.file)
    _check_outputs(args)
    program = compile_file(path)
    text_out = sys.stderr if args.json == "-" else sys.stdout
    progress = (lambda text: print(f"... {text}", file=sys.stderr)) if sys.stderr.isatty() else None
    settings = {
        "candidates": args.candidates,
        "seed": args.seed,
        "top": args.top,
        "method": args.method,
        "progress": progress,
    }
    if args.workers > 1 or args.scheduler:
        result = _on_cluster(args, path, program, settings, text_out)
    else:
        result = search(program, **settings)
    if not program.grasp_open:
        print(
            f"{path}: nothing to choose (no contact range, no 'grasp best of'): the program's own grasp",
            file=text_out,
        )
    print(ranking_table(result, args.top), file=text_out)
    if args.json:
        from dexlang.output import write_json

        write_json(search_to_json(result), args.json, text_out)
    if args.plot:
        from dexlang.grasps.plots import write_plot

        figure = write_plot(result, args.top, Path(args.plot))
        if figure is not None:
            print(f"wrote {figure}", file=text_out)
    best = result.best
    if best is None or best.status != "ok":
        print(f"{path}: no candidate carries the task within every limit", file=sys.stderr)
        return 1
    return 0

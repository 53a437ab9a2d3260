"""``dex run FILE``: plan a program and report it.

Prints the per-move table (kind, duration, steps, least margin, largest |tau|, largest contact
gap, events, closest joint limit), writes the plan (``--json OUT``, format ``dexlang.plan/1``)
and figures (``--plot DIR``).  A progress bar is shown on long runs when standard error is a
terminal.  Exit status 0 when the plan is complete, 1 when a physics error stopped it (the
plan up to that point is still written) or the program has errors, 2 for usage errors (output
paths are checked before anything is planned, so a plan is never computed in vain).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from dexlang.errors import UsageError
from dexlang.output import write_json

__all__ = ["add_parser", "run_run"]

PROGRESS_MIN_STEPS = 1000

#: The internal-force methods of ``dexlang.forces.ALL_METHODS`` (the exact LP, the report's
#: Hooke-Jeeves search and grasp force planning, the true-cone SOCP), named here so that
#: building a parser imports no numerics (a test keeps the two equal).  ``dex repl`` and
#: ``dex preview`` take the same list.
METHODS = ("lp", "hooke-jeeves", "planning", "socp")


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``dex run`` (its handler is :func:`run_run`)."""
    parser = subparsers.add_parser(
        "run",
        help="plan a program: kinematics, forces, insertion",
        description="Plan FILE: execute its moves against the simulated world and print a "
        "table per move; --json writes the plan (dexlang.plan/1, SI units).",
    )
    parser.add_argument("file", metavar="FILE", help="the .dex program")
    parser.add_argument("--json", metavar="OUT", help="write the plan as JSON ('-' for standard output)")
    parser.add_argument(
        "--method",
        choices=METHODS,
        default="lp",
        help="internal-force method: the exact LP (default), the report's "
        "Hooke-Jeeves search (sec. 6.3) or its grasp force planning (sec. 5), "
        "or the true friction cones as a second-order cone programme",
    )
    parser.add_argument("--plot", metavar="DIR", help="write PNG figures into DIR")
    parser.set_defaults(handler=run_run)
    return parser


def _progress(total: int):
    if total < PROGRESS_MIN_STEPS or not sys.stderr.isatty():
        return None, None
    from tqdm import tqdm

    bar = tqdm(total=total, unit="step", file=sys.stderr, leave=False)
    return bar, bar.update


def run_run(args: argparse.Namespace) -> int:
    """Handler of ``dex run``: the outputs are checked before anything is planned."""
    from dexlang.compiled import compile_file
    from dexlang.paths import input_file, output_file, output_folder
    from dexlang.runtime import plan_program

    path = input_file(args.file)
    if args.json is not None:
        output_file(args.json, "--json")
    if args.plot is not None:
        output_folder(args.plot, "--plot")
    program = compile_file(path)
    bar, on_step = _progress(sum(len(m.trajectory.times) for m in program.moves))
    try:
        plan = plan_program(program, args.method, on_step)
    finally:
        if bar is not None:
            bar.close()
    text_out = sys.stderr if args.json == "-" else sys.stdout
    print(
        f"{program.file}: {len(plan.steps)} steps, {len(plan.moves)} of {len(program.moves)} moves, "
        f"method {plan.method}, lambda basis {plan.lambda_basis or '-'}",
        file=text_out,
    )
    print(plan.summary_table(), file=text_out)
    if plan.error is not None:  # before the outputs: a failure to write them cannot hide it
        print(plan.error.render(), file=sys.stderr)
    _write_outputs(plan, args, text_out)
    return 1 if plan.error is not None else 0


def _write_outputs(plan: Any, args: argparse.Namespace, text_out: Any) -> None:
    """Write ``--json`` and ``--plot`` (checked before planning; a failure now is a usage error)."""
    if args.json is None and args.plot is None:
        return
    data = plan.to_json()
    if args.json is not None:
        write_json(data, args.json, text_out, indent=None)
    if args.plot is not None:
        from dexlang.runtime.plots import write_plots

        try:
            figures = write_plots(data, Path(args.plot))
        except OSError as exc:
            raise UsageError(f"cannot write the figures into {args.plot}: {exc.strerror or exc}") from None
        for figure in figures:
            print(f"wrote {figure}", file=text_out)

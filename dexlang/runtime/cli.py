"""``dex run FILE``: plan a program and report it.

Prints the per-move table (:mod:`dexlang.runtime.report`: kind, duration, steps, least margin,
largest |tau|, largest contact gap, result, and under each move its events and closest joint
limit, with a legend), writes the plan (``--json OUT``, format ``dexlang.plan/1``), figures
(``--plot DIR``) and an MCAP file for Foxglove (``--mcap OUT``).  A progress bar
(:mod:`dexlang.runtime.progress`) is shown on standard error when it is a terminal and the plan
takes more than a second, whatever the method.  Exit status 0 when the plan is complete,
1 when a physics error stopped it (the plan up to that point is still written), the plan is infeasible or the program
has errors, 2 for usage errors (output paths are checked before anything is planned).

A program with contact ranges or ``grasp best of`` is planned with the grasp the grasp planner
chooses (:mod:`dexlang.grasps`: ``--candidates``, ``--seed``); the plan records the choice.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from dexlang.errors import UsageError
from dexlang.forces.methods import method_names, method_summary

__all__ = ["add_parser", "run_run"]

#: The internal-force methods (:mod:`dexlang.forces.methods`, listed without importing them);
#: ``dex repl`` and ``dex preview`` take the same list.
METHODS = method_names()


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
        help="internal-force method: " + "; ".join(f"{m}: {method_summary(m)}" for m in METHODS),
    )
    parser.add_argument("--plot", metavar="DIR", help="write PNG figures into DIR")
    parser.add_argument(
        "--mcap",
        metavar="OUT",
        help="write the plan as MCAP for Foxglove (joint states, link frames, fingertip and object "
        "poses, contact forces over time)",
    )
    from dexlang.grasps.cli import positive_int
    from dexlang.grasps.defaults import DEFAULT_CANDIDATES

    parser.add_argument(
        "--candidates",
        type=positive_int,
        default=DEFAULT_CANDIDATES,
        metavar="N",
        help="a program with contact ranges or 'grasp best of' is planned with the best of N candidate "
        f"grasps (dex grasps; default {DEFAULT_CANDIDATES})",
    )
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="the candidates' seed (default 0)")
    parser.set_defaults(handler=run_run)
    return parser


def write_plan_file(plan, target: str, log) -> None:
    """Write the plan as JSON to ``target`` (``-``: standard output), saying so on ``log``."""
    from dexlang.plan import write_plan

    if target == "-":
        write_plan(plan, sys.stdout)
        return
    try:
        with open(target, "w", encoding="utf-8") as out:
            write_plan(plan, out)
    except OSError as exc:
        raise UsageError(f"cannot write {target}: {exc.strerror}") from None
    print(f"wrote {target}", file=log)


def run_run(args: argparse.Namespace) -> int:
    """Handler of ``dex run``: the outputs are checked before anything is planned, and the
    verdict is printed before they are written (a failure to write them cannot hide it)."""
    from dexlang.cli import work_begins
    from dexlang.compiler import compile_file
    from dexlang.kinematics import HandModel
    from dexlang.paths import input_file, output_file, output_folder
    from dexlang.runtime import plan_program
    from dexlang.runtime.progress import PlanProgress
    from dexlang.runtime.report import headline, print_summary, verdict_text

    path = input_file(args.file)
    if args.json is not None:
        output_file(args.json, "--json")
    if args.plot is not None:
        output_folder(args.plot, "--plot")
    if args.mcap is not None:
        output_file(args.mcap, "--mcap", stdout=False)
    program = compile_file(path)
    hand = HandModel.from_def(program.hand, Path(program.file).parent)
    work_begins()
    text_out = sys.stderr if args.json == "-" else sys.stdout
    if program.grasp_open:  # contact ranges or `grasp best of`: plan with the best grasp
        from dexlang.grasps.choose import choose_grasp

        chosen = choose_grasp(
            program, args.method, candidates=args.candidates, seed=args.seed, hand_model=hand
        )
        plan, program = chosen.plan, chosen.program
        print(chosen.text, file=text_out)
    else:
        with PlanProgress(sum(len(m.trajectory.times) for m in program.moves), args.method) as on_step:
            plan = plan_program(program, args.method, on_step, hand_model=hand)
    print(headline(plan, program), file=text_out)
    print_summary(plan, text_out)
    verdict = verdict_text(plan, program)
    if verdict is not None:
        print(verdict, file=sys.stderr)
    _write_outputs(plan, args, hand, text_out)
    return 0 if verdict is None else 1


def _write_outputs(plan: Any, args: argparse.Namespace, hand: Any, text_out: Any) -> None:
    """Write ``--json``, ``--plot`` and ``--mcap`` (checked before planning; a failure now is a
    usage error)."""
    if args.json is not None:
        write_plan_file(plan, args.json, text_out)
    if args.plot is not None:
        from dexlang.runtime.plots import write_plots

        try:
            figures = write_plots(plan, Path(args.plot))
        except OSError as exc:
            raise UsageError(f"cannot write the figures into {args.plot}: {exc.strerror or exc}") from None
        for figure in figures:
            print(f"wrote {figure}", file=text_out)
    if args.mcap is not None:
        from dexlang.runtime.mcap_export import write_mcap

        try:
            written = write_mcap(plan, Path(args.mcap), hand)
        except OSError as exc:
            raise UsageError(f"cannot write {args.mcap}: {exc.strerror or exc}") from None
        print(f"wrote {written}", file=text_out)

"""``dex preview FILE``: plan a program, or read a plan, and show it in the browser (Viser).

:func:`add_parser` registers the subcommand on the ``dex`` argument parser; it imports
nothing heavy, so ``dex`` starts without Viser.  The handler :func:`run_preview` compiles and
plans the program (a program with contact ranges or ``grasp best of`` with the grasp planner's
top grasps, switchable in the preview) or, for a ``.json`` FILE, reads the plan
(``dexlang.plan/1``: ``dex run --json``, ``dex sweep --keep-plans``) and loads the hand of the
program it records (:func:`plan_file_for_preview`), starts the preview server on ``--host`` (127.0.0.1
unless told otherwise) and ``--port`` (8080; the next free port when taken, which it says),
prints the URL it listens on (a warning on standard error when that is beyond this machine) and
serves until
interrupted.  With ``--record OUT.viser`` it writes a recording that Viser's client replays
offline and exits.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path
from typing import Any

__all__ = [
    "add_parser",
    "run_preview",
    "plan_for_preview",
    "plan_file_for_preview",
    "preview_plans",
    "grasp_options",
    "METHODS",
]

from dexlang.runtime.cli import METHODS


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``preview`` subcommand to ``subparsers`` (from ``ArgumentParser.add_subparsers``).

    The parser's ``handler`` default is :func:`run_preview` (``args.handler(args) -> int``).
    """
    parser = subparsers.add_parser(
        "preview",
        help="plan a program and show it in the browser",
        description="Plan FILE and serve an interactive 3-D preview of the plan (Viser).",
    )
    parser.add_argument(
        "file",
        metavar="FILE",
        help="the .dex program, or a plan file (.json, dexlang.plan/1) to show as it is",
    )
    parser.add_argument(
        "--program",
        metavar="PROGRAM",
        help="for a plan file: the .dex program it was made from, if it is no longer where the plan says",
    )
    parser.add_argument(
        "--port", type=int, default=8080, help="port to serve on (default 8080; the next free one if taken)"
    )
    parser.add_argument(
        "--host", default="127.0.0.1", help="interface to bind (default 127.0.0.1, loopback only)"
    )
    parser.add_argument(
        "--record", metavar="OUT.viser", help="write a .viser recording of the whole plan and exit"
    )
    parser.add_argument("--method", choices=METHODS, default="lp", help="internal-force method (default lp)")
    from dexlang.grasps.cli import positive_int
    from dexlang.grasps.defaults import DEFAULT_CANDIDATES, DEFAULT_TOP

    parser.add_argument(
        "--candidates",
        type=positive_int,
        default=DEFAULT_CANDIDATES,
        metavar="N",
        help="a program with contact ranges or 'grasp best of': candidate grasps sampled "
        f"(default {DEFAULT_CANDIDATES}); the top ones are switchable in the preview",
    )
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="the candidates' seed (default 0)")
    parser.add_argument(
        "--top",
        type=positive_int,
        default=DEFAULT_TOP,
        metavar="K",
        help=f"grasps to switch between (default {DEFAULT_TOP})",
    )
    parser.set_defaults(handler=run_preview)
    return parser


def plan_for_preview(path: str | Path, method: str) -> tuple[Any, Any, Any]:
    """Compile and plan ``path``: ``(Plan, Program, HandModel)`` (see :func:`preview_plans`)."""
    plan, program, hand_model, _ = preview_plans(path, method)
    return plan, program, hand_model


def preview_plans(
    path: str | Path, method: str, *, candidates: int | None = None, seed: int = 0, top: int | None = None
) -> tuple[Any, Any, Any, list[Any]]:
    """Compile and plan ``path``: ``(Plan, Program, HandModel, grasps)``; for a program with
    an open grasp, the best grasp's plan and the top ones as
    :class:`~dexlang.preview.server.GraspOption` s (else ``grasps`` is empty)."""
    from dexlang.compiler import compile_file
    from dexlang.kinematics import HandModel
    from dexlang.runtime import plan_program

    program = compile_file(str(path))
    hand_model = HandModel.from_def(program.hand, Path(program.file).parent)
    if not program.grasp_open:
        plan = plan_program(program, method, hand_model=hand_model)
        return plan, program, hand_model, []
    from dexlang.grasps.defaults import DEFAULT_CANDIDATES, DEFAULT_TOP
    from dexlang.grasps.search import search

    k = top or DEFAULT_TOP
    result = search(
        program,
        candidates=candidates or DEFAULT_CANDIDATES,
        seed=seed,
        top=k,
        method=method,
        hand_model=hand_model,
    )
    options = grasp_options(result, k)
    return options[0].plan, options[0].program, hand_model, options


def grasp_options(result: Any, k: int) -> list[Any]:
    """The top ``k`` of a grasp search (:class:`dexlang.grasps.search.SearchResult`) as the
    preview's :class:`~dexlang.preview.server.GraspOption` s, best first, each plan recording
    its choice (``grasp_choice``)."""
    from dexlang.grasps.choose import choice_record
    from dexlang.preview.server import GraspOption

    options = []
    for rank, r in enumerate(result.top(k), start=1):
        r.planned.plan.grasp_choice = choice_record(result, r)
        margin = f"{r.planned.margin:.4g} N" if r.planned.margin is not None else r.status
        options.append(
            GraspOption(
                f"{rank}. {margin} ({r.planned.status})",
                f"{r.text or 'as written'}: task margin {margin}",
                r.planned.plan,
                result.job.space.resolve(r.candidate),
            )
        )
    return options


def plan_file_for_preview(path: str | Path, program_path: str | None = None) -> tuple[Any, Any, Any]:
    """Read the plan file ``path``: ``(Plan, Program, HandModel)``, the hand loaded from the
    program the plan records (``plan.program``, a path as ``dex run`` was given it: relative to
    the folder it ran in, else to the plan file's) or from ``program_path``.

    The plan is shown as it is, never re-planned; the program only provides the hand's model
    (and a URDF hand's meshes), so it must define the hand the plan was made for: the same
    fingers, joints and limits, else a :class:`~dexlang.errors.DexError` says what differs."""
    from dexlang.compiler import compile_file
    from dexlang.errors import DexError
    from dexlang.kinematics import HandModel
    from dexlang.plan import read_plan
    from dexlang.runtime.executor import hand_info

    plan = read_plan(path)
    if program_path is None:
        recorded = Path(plan.program)
        found = [p for p in (recorded, Path(path).parent / recorded) if p.is_file()]
        if not plan.program or not found:
            raise DexError(
                f"{path}: the plan's program '{plan.program}' is not found; give the program it was "
                "made from with --program FILE"
            )
        program_path = str(found[0])
    program = compile_file(program_path)
    hand_model = HandModel.from_def(program.hand, Path(program.file).parent)
    _check_same_hand(plan.hand, hand_info(hand_model), path, program_path)
    return plan, program, hand_model


def _check_same_hand(planned: Any, loaded: Any, path: str | Path, program_path: str) -> None:
    """Refuse a program whose hand is not the one the plan ``path`` was made for."""
    import numpy as np

    from dexlang.errors import DexError

    def fingers(hand: Any) -> list[tuple[str, tuple[str, ...]]]:
        return [(f.name, f.joints) for f in hand.fingers]

    same = fingers(planned) == fingers(loaded) and all(
        np.allclose(a.joint_limits, b.joint_limits) and np.allclose(a.tip_radius, b.tip_radius)
        for a, b in zip(planned.fingers, loaded.fingers, strict=True)
    )
    if not same:
        raise DexError(
            f"{path}: the plan was made for hand '{planned.name}' (fingers "
            f"{', '.join(f.name for f in planned.fingers)}), but {program_path} defines hand "
            f"'{loaded.name}' (fingers {', '.join(f.name for f in loaded.fingers)}) with other "
            "fingers, joints or limits; give the program the plan was made from with --program FILE"
        )


def _interrupt(signum: int, frame: Any) -> None:
    """SIGTERM handler: stop serving as Ctrl-C would."""
    raise KeyboardInterrupt


def run_preview(args: argparse.Namespace) -> int:
    """Handler of ``dex preview``; returns the exit status.  The input, ``--record`` and the
    address to listen on are checked before anything is planned."""
    from dexlang.errors import UsageError
    from dexlang.paths import input_file, output_file
    from dexlang.preview.server import check_listen, start_preview

    input_file(args.file)
    if args.program is not None:
        input_file(args.program)
    if args.record is not None:
        output_file(args.record, "--record", create_folders=True, stdout=False)
    check_listen(args.host, args.port)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _interrupt)
    if args.program is not None and Path(args.file).suffix != ".json":
        raise UsageError("--program is for a plan file (.json): a .dex FILE is its own program")
    if Path(args.file).suffix == ".json":
        plan, program, hand_model = plan_file_for_preview(args.file, args.program)
        grasps: list[Any] = []
    else:
        plan, program, hand_model, grasps = preview_plans(
            args.file, args.method, candidates=args.candidates, seed=args.seed, top=args.top
        )
    if grasps:
        print(f"grasp chosen: {grasps[0].summary} ({len(grasps)} to switch between)", flush=True)
    error = plan.error_info()
    if error is not None:
        print(f"warning: the plan stopped early: {error.get('message', '')}", file=sys.stderr)
    preview = start_preview(plan, program, hand_model, host=args.host, port=args.port, grasps=grasps)
    try:
        if args.record is not None:
            out = preview.record(args.record)
            print(f"wrote {out} ({preview.step_count} steps)", flush=True)
            return 0
        for notice in preview.notices():
            print(notice, file=sys.stderr, flush=True)
        print(f"dexlang preview of {args.file}: {preview.url}", flush=True)
        print("press Ctrl-C to stop", flush=True)
        threading.Event().wait()
    except KeyboardInterrupt:
        print("stopped", flush=True)
    finally:
        preview.stop()
    return 0

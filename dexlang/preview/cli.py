"""``dex preview FILE``: plan a program and show it in the browser (Viser).

:func:`add_parser` registers the subcommand on the ``dex`` argument parser; it imports
nothing heavy, so ``dex`` starts without Viser.  The handler :func:`run_preview` compiles and
plans the program, starts the preview server on ``--host`` (127.0.0.1 unless told otherwise)
and ``--port`` (8080; the next free port when taken, which it says), prints the URL it listens
on (a warning on standard error when that is beyond this machine) and serves until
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

__all__ = ["add_parser", "run_preview", "plan_for_preview", "METHODS"]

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
    parser.add_argument("file", metavar="FILE", help="the .dex program")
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
    parser.set_defaults(handler=run_preview)
    return parser


def plan_for_preview(path: str | Path, method: str) -> tuple[Any, Any, Any]:
    """Compile and plan ``path``: ``(Plan, Program, HandModel)``."""
    from dexlang.compiler import compile_file
    from dexlang.kinematics import HandModel
    from dexlang.runtime import plan_program

    program = compile_file(str(path))
    hand_model = HandModel.from_def(program.hand, Path(program.file).parent)
    plan = plan_program(program, method, hand_model=hand_model)
    return plan, program, hand_model


def _interrupt(signum: int, frame: Any) -> None:
    """SIGTERM handler: stop serving as Ctrl-C would."""
    raise KeyboardInterrupt


def run_preview(args: argparse.Namespace) -> int:
    """Handler of ``dex preview``; returns the exit status.  The input, ``--record`` and the
    address to listen on are checked before anything is planned."""
    from dexlang.paths import input_file, output_file
    from dexlang.preview.server import check_listen, start_preview

    input_file(args.file)
    if args.record is not None:
        output_file(args.record, "--record", create_folders=True, stdout=False)
    check_listen(args.host, args.port)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _interrupt)
    plan, program, hand_model = plan_for_preview(args.file, args.method)
    error = plan.error_info()
    if error is not None:
        print(f"warning: the plan stopped early: {error.get('message', '')}", file=sys.stderr)
    preview = start_preview(plan, program, hand_model, host=args.host, port=args.port)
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

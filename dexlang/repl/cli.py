"""``dex repl``: the interactive dexlang session.

:func:`add_parser` registers the subcommand on the ``dex`` argument parser and imports
nothing heavy (no prompt_toolkit, no Viser) so that ``dex`` starts fast; the handler
:func:`run_repl` builds a :class:`~dexlang.repl.core.ReplCore` and runs the terminal front end
(prompt_toolkit on a terminal, a plain line loop on pipes).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["add_parser", "run_repl", "METHODS"]

from dexlang.runtime.cli import METHODS


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``repl`` subcommand to ``subparsers`` (from ``ArgumentParser.add_subparsers``).

    The parser's ``handler`` default is :func:`run_repl` (``args.handler(args) -> int``).
    """
    parser = subparsers.add_parser(
        "repl",
        help="interactive session: define, move and plan line by line",
        description="Start an interactive dexlang session (:help lists its commands).",
    )
    parser.add_argument("files", metavar="FILE", nargs="*", help=".dex files to :load first")
    parser.add_argument("--method", choices=METHODS, default="lp", help="internal-force method (default lp)")
    parser.set_defaults(handler=run_repl)
    return parser


def run_repl(args: argparse.Namespace) -> int:
    """Handler of ``dex repl``; returns the exit status."""
    from dexlang.repl.core import ReplCore
    from dexlang.repl.frontend import run

    core = ReplCore(Path.cwd(), method=args.method)
    for path in args.files:  # not lines of the session: typed lines count from 1
        print(core.command(f":load {path}"), flush=True)
    return run(core)

"""``dex lsp``: start the language server on standard input and output.

:func:`add_parser` registers the subcommand and imports nothing heavy (no pygls, no checker)
so that ``dex`` starts fast; the handler :func:`run_lsp` starts the server, which serves
until the client sends ``exit`` or closes the pipe.  Editors start it as ``dex lsp``
(``--stdio``, which some clients add, is accepted: stdio is the only transport).  The server
logs to standard error (``--log-level``); standard output carries only the protocol.
"""

from __future__ import annotations

import argparse
import logging
import sys
from typing import Any

__all__ = ["add_parser", "run_lsp"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``lsp`` subcommand to ``subparsers`` (from ``ArgumentParser.add_subparsers``)."""
    parser = subparsers.add_parser(
        "lsp",
        help="language server for editors (LSP over stdio)",
        description="Serve the Language Server Protocol on standard input and output "
        "(diagnostics, hover, completion, definitions, references, symbols).",
    )
    parser.add_argument("--stdio", action="store_true", help="use stdio (the default and only transport)")
    parser.add_argument(
        "--log-level",
        choices=("debug", "info", "warning", "error"),
        default="warning",
        help="what the server logs to standard error (default warning)",
    )
    parser.set_defaults(handler=run_lsp)
    return parser


def run_lsp(args: argparse.Namespace) -> int:
    """Handler of ``dex lsp``; returns the exit status when the client has gone."""
    from dexlang.lsp.server import create_server

    logging.basicConfig(
        stream=sys.stderr, level=args.log_level.upper(), format="dex lsp: %(levelname)s %(message)s"
    )
    create_server().start_io()
    return 0

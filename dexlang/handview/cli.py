"""``dex show hand NAME|FILE [--plot DIR] [--samples N]``: look at a hand before using it.

Prints, per hand, where each finger's base is and which way the finger points at the zero
pose, its length and tip radius, and per joint its axis, range (deg) and torque limits (N·m)
(:mod:`dexlang.handview.table`); ``--plot DIR`` also writes ``DIR/hand_<name>.png``, the hand at
the zero pose with the fingertip-centre workspace sampled over the joint ranges
(:mod:`dexlang.handview.figure`).  ``NAME`` is a stdlib hand (``karlsruhe``,
``urdf.four_finger``); ``FILE`` a ``.dex`` file, whose hands (defined or imported) are all shown.

Building the parser imports nothing heavy; numpy, Pinocchio and matplotlib load when the
command runs.  Exit status 0, 1 for errors in the file, 2 for usage errors.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from dexlang.errors import UsageError
from dexlang.handview import DEFAULT_SAMPLES

__all__ = ["add_parser", "run_show_hand"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``dex show`` and its ``hand`` subcommand (handler :func:`run_show_hand`)."""
    parser = subparsers.add_parser(
        "show",
        help="show a hand: finger layout, joint ranges, torque limits, workspace",
        description="Show a part of dexlang's world. 'dex show hand NAME|FILE' prints a hand's layout.",
    )
    what = parser.add_subparsers(dest="what", metavar="WHAT", required=True)
    hand = what.add_parser(
        "hand",
        help="a hand's finger layout, joints and workspace",
        description="Print each finger's base position and pointing direction at the zero pose, "
        "its joints with their ranges and torque limits, and its tip radius. NAME is a stdlib hand "
        "(karlsruhe, urdf.four_finger); FILE a .dex file: every hand it defines or imports is shown.",
    )
    hand.add_argument("target", metavar="NAME|FILE", help="a stdlib hand name or a .dex file")
    hand.add_argument(
        "--plot", metavar="DIR", help="write DIR/hand_<name>.png: the zero pose and the reachable workspace"
    )
    hand.add_argument(
        "--samples",
        metavar="N",
        type=int,
        default=DEFAULT_SAMPLES,
        help=f"about N joint configurations per finger for the workspace (default {DEFAULT_SAMPLES})",
    )
    hand.set_defaults(handler=run_show_hand)
    return parser


def _plot_dir(name: str | None) -> Path | None:
    """The ``--plot`` folder, made now so that a bad one fails before any work."""
    if name is None:
        return None
    path = Path(name)
    if path.exists() and not path.is_dir():
        raise UsageError(f"--plot {name}: not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--plot {name}: cannot create the folder ({exc.strerror})") from None
    return path


def run_show_hand(args: argparse.Namespace) -> int:
    """Handler of ``dex show hand``."""
    if args.samples < 2:
        raise UsageError(f"--samples {args.samples}: give at least 2 configurations per finger")
    out_dir = _plot_dir(args.plot)
    from dexlang.handview.load import load_hands

    path, hands = load_hands(args.target)
    from dexlang.handview.layout import hand_layout
    from dexlang.handview.table import print_layout
    from dexlang.kinematics import HandModel

    for k, hand in enumerate(hands):
        model = HandModel.from_def(hand, path.parent)
        layout = hand_layout(model)
        source = hand.span.file if hand.span is not None else str(path)
        if k:
            print()
        print_layout(layout, source, sys.stdout)
        if out_dir is not None:
            from dexlang.handview.figure import draw_hand
            from dexlang.handview.workspace import hand_workspace

            print(f"wrote {draw_hand(layout, hand_workspace(model, args.samples), source, out_dir)}")
    return 0

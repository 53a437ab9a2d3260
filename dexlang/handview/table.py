"""The tables ``dex show hand`` prints (rich): the finger layout, the joints and, for a URDF
hand, which values the program sets rather than the URDF.

Numbers and units are apart: units stand in the column headers, spelled as in the language
(``N*m``, ASCII, so that any terminal prints them).  Lengths are printed in mm and angles in
deg because hands are written and read in those units (the program's own units); directions
are unit vectors in the hand frame ``C_h``, torques in N*m.  Everything is at the
zero pose (every joint angle 0, see :mod:`dexlang.handview.layout`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TextIO

import numpy as np
from rich import box
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from dexlang.handview.layout import HandLayout
from dexlang.semantics.modules import display_name

__all__ = ["finger_table", "joint_table", "sources_table", "notes", "print_layout"]

#: The width of a table written to a file or a pipe (a terminal's own width is used there).
PIPE_WIDTH = 160


def _num(value: float, digits: int) -> str:
    return f"{round(float(value), digits) + 0.0:.{digits}f}"  # + 0.0: no "-0.0"


def _new(title: str, headers: list[tuple[str, str]]) -> Table:
    table = Table(title=title, title_justify="left", box=box.SIMPLE_HEAD, pad_edge=False)
    for header, justify in headers:
        table.add_column(escape(header), justify=justify)  # type: ignore[arg-type]
    return table


def finger_table(layout: HandLayout) -> Table:
    """Per finger: base position (mm), pointing direction (unit), length and tip radius (mm)."""
    table = _new(
        "fingers (zero pose, hand frame C_h)",
        [("finger", "left")]
        + [(f"base {c} [mm]", "right") for c in "xyz"]
        + [(f"points {c}", "right") for c in "xyz"]
        + [("length [mm]", "right"), ("tip radius [mm]", "right")],
    )
    for f in layout.fingers:
        table.add_row(
            f.name,
            *(_num(v * 1e3, 1) for v in f.base),
            *(_num(v, 3) for v in f.direction),
            _num(f.length * 1e3, 1),
            _num(f.tip_radius * 1e3, 1),
        )
    return table


def joint_table(layout: HandLayout) -> Table:
    """Per joint, base first: axis in ``C_h`` (unit), range (deg) and torque limits (N·m)."""
    table = _new(
        "joints (base first; axes at the zero pose, hand frame C_h)",
        [("finger", "left"), ("joint", "left")]
        + [(f"axis {c}", "right") for c in "xyz"]
        + [("min [deg]", "right"), ("max [deg]", "right"), ("min torque [N*m]", "right")]
        + [("max torque [N*m]", "right")],
    )
    for f in layout.fingers:
        for k, j in enumerate(f.joints):
            table.add_row(
                f.name if k == 0 else "",
                j.name,
                *(_num(v, 3) for v in j.axis),
                *(_num(np.rad2deg(v), 1) for v in j.limits),
                *(_num(v, 3) for v in j.torque_limits),
            )
    return table


def sources_table(layout: HandLayout) -> Table | None:
    """For a URDF hand: the values the program sets or that take a default (keys as in the
    plan's ``hand.sources``; the tip radii, always the program's, left out); the rest is the
    URDF file's, named in the title.  None for other hands."""
    urdf = layout.sources.get("urdf")
    if urdf is None:
        return None
    table = _new(
        f"sources (all other values from the URDF file {display_name(Path(urdf))})",
        [("value", "left"), ("from", "left")],
    )
    for key, source in layout.sources.items():
        if key != "urdf" and not key.endswith(".tip_radius") and not source.startswith("urdf"):
            table.add_row(escape(key), escape(source))
    return table


def notes(layout: HandLayout) -> list[str]:
    """Remarks a reader needs: joints whose range leaves out the zero pose."""
    return [
        f"note: finger {f.name}: 0 deg is outside the range of joint(s) {', '.join(f.zero_outside)}; "
        "the zero pose is the definition's reference pose, not a reachable one"
        for f in layout.fingers
        if f.zero_outside
    ]


def print_layout(layout: HandLayout, source: str, file: TextIO) -> None:
    """Print the heading, both tables and the notes of ``layout`` (defined in ``source``)."""
    console = Console(file=file, width=None if file.isatty() else PIPE_WIDTH, highlight=False)
    console.print(
        f"hand {layout.name} ({source}): {len(layout.fingers)} fingers, {layout.joint_count} joints",
        markup=False,
    )
    console.print(finger_table(layout))
    console.print(joint_table(layout))
    sources = sources_table(layout)
    if sources is not None:
        console.print(sources)
    for line in notes(layout):
        console.print(line, markup=False)

"""What a plan says to a person: the per-move table and the verdict (``dex run``, the REPL).

The table (drawn with rich) has a row per executed move: its index, kind and source line, then
numbers in columns whose unit is in the header (SI: s, N, N·m, m, rad) - duration, steps, least
margin, largest joint torque, largest contact gap, the room left to the closest joint limit -
its result (``ok``, ``infeasible``, ``failed``) and its events, each timed from the move's start
(``+1.306 s guard ... fired``) and wrapped under its move.  A move that failed before its first
step has no numbers (``-``) and says ``failed``.  A legend under the table says what the margin
is and how to read the plan's lambda basis.  On a terminal the table fits its width and colours
the result; elsewhere it is plain text, 100 columns unless ``COLUMNS`` says otherwise.

The verdict of an infeasible plan is one line naming how many steps break a limit, the first
and the worst of them with their moves, then the worst move's source line with a caret and the
verified advice; a failed plan shows its located error.  Both front ends print the same text.
"""

from __future__ import annotations

import io
import os
import textwrap
from typing import IO, TYPE_CHECKING, Literal

from dexlang.compiled.ir import Program
from dexlang.errors import caret_width, render_caret
from dexlang.plan import MoveRecord, Plan

if TYPE_CHECKING:  # rich is imported when a table is drawn
    from rich.table import Table

__all__ = ["summary_table", "print_summary", "legend", "verdict_text", "headline", "PLAIN_WIDTH"]

#: The width of the table when it is not written to a terminal (and ``COLUMNS`` is not set).
PLAIN_WIDTH = 100

_MARGIN = (
    "least margin = the grip forces' least distance (N) to a force limit - friction cone, f_max, "
    "joint torque - over the move's whole force area (report sec. 6.3); below 0 the grasp cannot hold it"
)
_BASES = {
    "pairwise-squeeze": "lambda basis pairwise-squeeze = the internal forces as squeezes between "
    "pairs of contacts (N; positive: the pair pushes towards each other)",
    "orthonormal": "lambda basis orthonormal = the internal forces as coordinates (N) in an "
    "orthonormal basis of the grasp's null space",
    "per-move": "lambda basis per-move = the moves' grasps read their internal forces differently "
    "(the plan's moves[].lambda_basis)",
}
_RESULT_STYLE = {"ok": "green", "infeasible": "bold yellow", "failed": "bold red"}


def headline(plan: Plan, program: Program) -> str:
    """``FILE: N steps, M of K moves, method, lambda basis, status``."""
    return (
        f"{program.file}: {plan.step_count} steps, {len(plan.moves)} of {len(program.moves)} moves, "
        f"method {plan.method}, lambda basis {plan.lambda_basis or '-'}: {plan.status}"
    )


def _result(move: MoveRecord) -> str:
    if any(e.kind == "error" for e in move.events):
        return "failed"
    return "infeasible" if move.infeasible_steps else "ok"


#: The table's columns: header (the unit on its last line) and whether it is right-aligned.
_COLUMNS = (
    ("#", True),
    ("move", False),
    ("line", True),
    ("duration\ns", True),
    ("steps", True),
    ("least\nmargin\nN", True),
    ("max\n|tau|\nN·m", True),
    ("max\ngap\nm", True),
    ("result", False),
)


def _cells(move: MoveRecord) -> list[str]:
    """The move's row; ``-`` for the numbers of a move without steps (it failed at its first)."""
    head = [str(move.index), move.kind, "-" if move.line is None else str(move.line)]
    if move.steps == 0:
        numbers = ["-"] * 5
    else:
        numbers = [
            f"{move.t_end - move.t_start:.3f}",
            f"{move.steps}",
            f"{move.least_margin:.4f}",
            f"{move.max_abs_torque:.4f}",
            f"{move.max_gap:.1e}",
        ]
    return [*head, *numbers, _result(move)]


def _notes(move: MoveRecord) -> list[tuple[str, str]]:
    """What goes under the move's row: ``(lead, text)`` - its events timed from the move's
    start, then the closest joint limit."""
    notes = [(f"+{e.t - move.t_start:.3f} s", e.message) for e in move.events]
    if move.closest_joint_limit is not None:
        finger, joint, room = move.closest_joint_limit
        notes.append(("", f"closest joint limit: {finger} joint {joint + 1}, {room:.4f} rad away"))
    return notes


def legend(plan: Plan) -> str:
    """The legend line: what the margin is, and how to read the plan's lambda basis."""
    parts = [_MARGIN]
    if plan.lambda_basis in _BASES:
        parts.append(_BASES[plan.lambda_basis])
    return "legend: " + "; ".join(parts) + "."


def _render(plan: Plan, file: IO[str], width: int | None, terminal: bool) -> None:
    """The table: the header and a row per move with its notes wrapped under it, then the
    legend, ``width`` columns wide (None: the terminal's), never so narrow that a number would
    be cut.  rich tables have no cells spanning columns, so each move is a table of its own, all
    with the same column widths; the notes wrap to the width, indented under the move."""
    from rich.console import Console
    from rich.text import Text

    rows = [_cells(m) for m in plan.moves]
    widths = [
        max([len(line) for line in header.split("\n")] + [len(r[c]) for r in rows])
        for c, (header, _) in enumerate(_COLUMNS)
    ]
    natural = sum(widths) + 3 * (len(widths) - 1)

    def console_of(columns: int | None) -> Console:
        colours: Literal["auto"] | None = "auto" if terminal else None
        return Console(file=file, width=columns, color_system=colours, highlight=False, soft_wrap=False)

    console = console_of(width)
    if console.width < natural:
        console = console_of(natural)
    if rows:
        console.print(_columns(widths, header=True, terminal=terminal))
    indent = " " * (widths[0] + 3)  # under the move's kind
    for move, row in zip(plan.moves, rows, strict=True):
        table = _columns(widths, header=False, terminal=terminal)
        table.add_row(*row[:-1], Text(row[-1], style=_RESULT_STYLE[row[-1]]))
        console.print(table)
        for lead, text in _notes(move):
            first = indent + (f"{lead}  " if lead else "")
            wrapped = textwrap.fill(
                text, console.width, initial_indent=first, subsequent_indent=" " * len(first)
            )
            console.print(wrapped, markup=False, style=None if lead else "dim")
    console.print(textwrap.fill(legend(plan), console.width, subsequent_indent="  "), markup=False)


def _columns(widths: list[int], *, header: bool, terminal: bool) -> Table:
    """An empty table with the summary's columns at ``widths`` (its header and rule or none);
    the rule is drawn in ASCII off a terminal (logs, files, pipes)."""
    from rich import box
    from rich.table import Table

    rule = (
        box.SIMPLE_HEAD
        if terminal
        else box.Box("    \n    \n -- \n    \n    \n    \n    \n    \n", ascii=True)
    )
    table = Table(box=rule, show_edge=False, pad_edge=False, show_header=header)
    for (title, right), width in zip(_COLUMNS, widths, strict=True):
        table.add_column(title, justify="right" if right else "left", width=width, no_wrap=True)
    return table


def print_summary(plan: Plan, file: IO[str]) -> None:
    """Print the table and its legend to ``file``: fitted to a terminal and coloured there,
    plain text :data:`PLAIN_WIDTH` columns wide (or ``COLUMNS``) elsewhere."""
    if file.isatty():
        _render(plan, file, None, terminal=True)
    else:
        file.write(summary_table(plan, int(os.environ.get("COLUMNS") or PLAIN_WIDTH)) + "\n")


def summary_table(plan: Plan, width: int = PLAIN_WIDTH) -> str:
    """The table and its legend as plain text ``width`` columns wide (the REPL, tests)."""
    out = io.StringIO()
    _render(plan, out, width, terminal=False)
    return "\n".join(line.rstrip() for line in out.getvalue().rstrip("\n").splitlines())


def verdict_text(plan: Plan, program: Program) -> str | None:
    """The verdict for a person, or None for an ``ok`` plan."""
    if plan.status == "failed":
        return plan.error.render()
    verdict = plan.verdict
    if verdict is None:
        return None
    worst = plan.moves[verdict.worst_move]
    first = plan.moves[verdict.first_move]
    first_step = plan.step(verdict.first_step)
    worst_step = plan.step(verdict.worst_step)
    binding = worst_step.binding
    where = f"{worst.span}: " if worst.span else ""
    lines = [
        f"{where}error: infeasible plan: {verdict.infeasible_steps} of {verdict.total_steps} steps break a "
        f"limit; first at step {verdict.first_step} (t = {first_step.t:.4g} s, move {first.index} "
        f"{first.kind}, line {first.line}), worst at step {verdict.worst_step} (move {worst.index} {worst.kind}, "
        f"line {worst.line}: margin {verdict.worst_margin:.4g} N, finger '{binding['finger']}' "
        f"'{binding['row_name']}' at force-area vertex {binding['vertex']})"
    ]
    if worst.span is not None:
        text = program.source_line(worst.span.file, worst.span.line)
        if text is not None:
            lines.append(render_caret(text, worst.span.column, caret_width(worst.span, text)))
    if worst.advice:
        lines.append(f"hint: would fix move {worst.index}: " + "; ".join(worst.advice))
    return "\n".join(lines)

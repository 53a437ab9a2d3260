"""What a plan says to a person: the per-move table and the verdict (``dex run``, the REPL).

The verdict of an infeasible plan is one line naming how many steps break a limit, the first
and the worst of them with their moves, then the worst move's source line with a caret and the
verified advice; a failed plan shows its located error.  Both front ends print the same text.
"""

from __future__ import annotations

import numpy as np

from dexlang.compiled.ir import Program
from dexlang.errors import caret_width, render_caret
from dexlang.plan import Plan

__all__ = ["summary_table", "verdict_text", "headline"]


def headline(plan: Plan, program: Program) -> str:
    """``FILE: N steps, M of K moves, method, lambda basis, status``."""
    return (
        f"{program.file}: {plan.step_count} steps, {len(plan.moves)} of {len(program.moves)} moves, "
        f"method {plan.method}, lambda basis {plan.lambda_basis or '-'}: {plan.status}"
    )


def summary_table(plan: Plan) -> str:
    """The per-move table."""
    head = (
        f"{'#':>2} {'kind':<14} {'line':>4} {'duration':>9} {'steps':>5} {'least margin':>12} "
        f"{'max |tau|':>10} {'max gap':>9}  events"
    )
    rows = [head, "-" * len(head)]
    for m in plan.moves:
        events = "; ".join(e.message for e in m.events) or "-"
        margin = f"{m.least_margin:>10.4f} N" if np.isfinite(m.least_margin) else f"{'-':>12}"
        rows.append(
            f"{m.index:>2} {m.kind:<14} {m.line or 0:>4} {m.t_end - m.t_start:>8.3f}s "
            f"{m.steps:>5} {margin} {m.max_abs_torque:>8.4f}Nm "
            f"{m.max_gap:>8.1e}m  {events}"
        )
        if m.closest_joint_limit is not None:
            finger, joint, margin_q = m.closest_joint_limit
            rows.append(
                f"{'':>22}closest joint limit: {finger} joint {joint + 1}, {np.rad2deg(margin_q):.2f} deg away"
            )
    return "\n".join(rows)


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

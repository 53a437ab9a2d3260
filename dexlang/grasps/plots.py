"""The picture of a grasp search (``dex grasps --plot DIR``): the top K compared over the task.

``grasps_margin.png``: the margin of each of the top K full plans (report sec. 6.3: the
distance to the nearest force limit over the whole force area, N; negative = infeasible)
against time, one line each, labelled with its rank, task margin and contacts; the moves of the
best plan marked and named (index, kind, source line); the least margin of each plan marked
where it occurs - the report's Fig. 9 comparison of grasp configurations by their robustness,
over the whole task instead of one wrench.

matplotlib is imported here only, through :class:`matplotlib.figure.Figure` (Agg, no pyplot).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from dexlang.grasps.search import SearchResult
from dexlang.runtime.plots import move_label

__all__ = ["write_plot", "FIGURE"]

FIGURE = "grasps_margin.png"
_DPI = 110


def write_plot(result: SearchResult, top: int, folder: Path) -> Path | None:
    """Write :data:`FIGURE` into ``folder`` (made if missing); None when nothing was planned."""
    from matplotlib.figure import Figure
    from matplotlib.transforms import offset_copy

    ranked = [r for r in result.top(top) if r.planned is not None and r.planned.plan.step_count]
    if not ranked:
        return None
    fig = Figure(figsize=(11, 6.5), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    best = ranked[0].planned.plan  # type: ignore[union-attr]
    for move in best.moves:
        ax.axvline(move.t_start, color="0.6", lw=0.8, zorder=0)
        ax.text(
            move.t_start,
            0.98,
            move_label(move),
            transform=offset_copy(ax.get_xaxis_transform(), fig=fig, x=4, units="dots"),
            rotation=90,
            ha="left",
            va="top",
            fontsize=8,
            color="0.25",
        )
    for rank, r in enumerate(ranked, start=1):
        plan = r.planned.plan  # type: ignore[union-attr]
        t, margin = plan.times(), plan.margins()
        k = int(np.argmin(margin))
        label = "\n".join(
            textwrap.wrap(f"{rank}. {margin[k]:.3g} N ({r.planned.status}): {r.text or 'as written'}", 70)  # type: ignore[union-attr]
        )
        (line,) = ax.plot(t, margin, lw=1.6 if rank == 1 else 1.0, label=label)
        ax.plot([t[k]], [margin[k]], "o", color=line.get_color(), ms=5)
    ax.axhline(0.0, color="black", lw=0.8, ls="--")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("grasp margin d (N)")
    ax.set_title(
        f"{Path(result.job.program.file).name}: the top {len(ranked)} grasps over the task "
        f"(least margin marked; {len(result.candidates)} candidates evaluated)",
        fontsize=10,
    )
    ax.legend(fontsize=7, loc="lower left")
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / FIGURE
    fig.savefig(path, dpi=_DPI)
    return path

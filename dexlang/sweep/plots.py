"""The figures of a sweep (``dex sweep --plot DIR``), drawn from its rows.

* One swept parameter: ``margin.png``, the least margin (N) over the parameter as a line,
  each point coloured by its outcome (ok, jam, infeasible, failed); a failed point is a red
  cross at the bottom of the axes (its margin, if any, covers only the steps before the
  failure, so it is not drawn as a margin of the task).
* Two: ``margin_map.png``, two panels over the same axes -- the least margin as a heat map
  (a diverging scale centred on 0 N, the 0 N contour drawn; failed points are grey) and the
  outcome regions, coloured and labelled with their counts.  A grid is drawn as cells; a
  Sobol' sample as dots.

Axes are labelled in the units the user wrote the ranges in.  matplotlib is imported here
only, with the non-interactive Agg backend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from msgspec import Struct

from dexlang.sweep.point import OUTCOMES
from dexlang.sweep.space import ParamRange
from dexlang.sweep.summary import outcomes

__all__ = ["write_plots", "OUTCOME_COLOURS", "SweepGrid", "sweep_grid"]

#: The colour of each outcome.
OUTCOME_COLOURS = {"ok": "tab:green", "jam": "tab:orange", "infeasible": "tab:purple", "failed": "tab:red"}


class SweepGrid(Struct, frozen=True):
    """Rows on a grid of two parameters: ``x`` and ``y`` in display units, ``margin[j, i]``
    (N; NaN where none) and ``outcome[j, i]`` (index into ``OUTCOMES``) at ``(x[i], y[j])``."""

    x: np.ndarray
    y: np.ndarray
    margin: np.ndarray
    outcome: np.ndarray


def _axis(table: Any, r: ParamRange) -> np.ndarray:
    return np.array(table.column(r.name).to_pylist(), dtype=float) / r.scale


def _margins(table: Any) -> np.ndarray:
    return np.array(table.column("least_margin").to_pylist(), dtype=float)


def _label(r: ParamRange) -> str:
    return f"{r.name} [{r.unit}]" if r.unit else r.name


def sweep_grid(table: Any, ranges: list[ParamRange]) -> SweepGrid | None:
    """The rows of a two-parameter sweep as a :class:`SweepGrid`, or None if they do not
    fill a grid (a sample)."""
    xs, ys = _axis(table, ranges[0]), _axis(table, ranges[1])
    ux, uy = np.unique(xs), np.unique(ys)
    if len(ux) * len(uy) != len(xs) or len(ux) < 2 or len(uy) < 2:
        return None
    i, j = np.searchsorted(ux, xs), np.searchsorted(uy, ys)
    margin = np.full((len(uy), len(ux)), np.nan)
    code = np.full((len(uy), len(ux)), -1)
    margin[j, i] = _margins(table)
    code[j, i] = [OUTCOMES.index(o) for o in outcomes(table)]
    if (code < 0).any():
        return None
    return SweepGrid(ux, uy, margin, code)


def _edges(values: np.ndarray) -> np.ndarray:
    mid = 0.5 * (values[1:] + values[:-1])
    return np.concatenate([[2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]])


def _norm(margin: np.ndarray) -> Any:
    from matplotlib.colors import TwoSlopeNorm

    known = margin[np.isfinite(margin)]
    low = min(float(known.min()) if len(known) else -1.0, -1e-6)
    high = max(float(known.max()) if len(known) else 1.0, 1e-6)
    return TwoSlopeNorm(vcenter=0.0, vmin=low, vmax=high)


def _legend(ax: Any, kinds: np.ndarray) -> None:
    from matplotlib.patches import Patch

    handles = [
        Patch(color=OUTCOME_COLOURS[k], label=f"{k} ({int((kinds == k).sum())})")
        for k in OUTCOMES
        if (kinds == k).any()
    ]
    ax.legend(handles=handles, loc="best", fontsize=8, framealpha=0.85)


def _one(table: Any, r: ParamRange, plt: Any, out: Path) -> Path:
    x = _axis(table, r)
    order = np.argsort(x)
    x = x[order]
    kinds = outcomes(table)[order]
    margin = np.where(kinds == "failed", np.nan, _margins(table)[order])
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(x, margin, color="0.3", lw=1.2, zorder=1)
    for kind in OUTCOMES:
        mine = (kinds == kind) & np.isfinite(margin)
        ax.scatter(x[mine], margin[mine], color=OUTCOME_COLOURS[kind], s=28, zorder=2)
        lost = (kinds == kind) & ~np.isfinite(margin)
        ax.scatter(
            x[lost],
            np.full(lost.sum(), 0.03),
            transform=ax.get_xaxis_transform(),
            marker="x",
            color=OUTCOME_COLOURS[kind],
            s=40,
            zorder=2,
        )
    ax.axhline(0.0, color="k", lw=0.8, ls="--")
    ax.set_xlabel(_label(r))
    ax.set_ylabel("least margin [N]")
    ax.set_title(f"least grasp margin over {r.name} ({len(x)} points)")
    ax.grid(True, alpha=0.3)
    _legend(ax, kinds)
    return _save(fig, plt, out / "margin.png")


def _two(table: Any, ranges: list[ParamRange], plt: Any, out: Path) -> Path:
    from matplotlib.colors import BoundaryNorm, ListedColormap

    grid = sweep_grid(table, ranges)
    kinds = outcomes(table)
    fig, (left, right) = plt.subplots(1, 2, figsize=(13, 5.2), sharex=True, sharey=True)
    cmap = plt.get_cmap("RdYlGn").with_extremes(bad="0.75")
    colours = ListedColormap([OUTCOME_COLOURS[k] for k in OUTCOMES])
    steps = BoundaryNorm(np.arange(len(OUTCOMES) + 1) - 0.5, len(OUTCOMES))
    failed = OUTCOMES.index("failed")
    if grid is not None:
        xe, ye = _edges(grid.x), _edges(grid.y)
        margin = np.where(grid.outcome == failed, np.nan, grid.margin)
        mesh = left.pcolormesh(xe, ye, np.ma.masked_invalid(margin), cmap=cmap, norm=_norm(margin))
        if np.nanmin(margin) < 0 < np.nanmax(margin):
            left.contour(grid.x, grid.y, margin, levels=[0.0], colors="k", linewidths=1.0)
        right.pcolormesh(xe, ye, grid.outcome, cmap=colours, norm=steps)
    else:
        x, y = _axis(table, ranges[0]), _axis(table, ranges[1])
        codes = np.array([OUTCOMES.index(k) for k in kinds])
        margin = np.where(codes == failed, np.nan, _margins(table))
        left.scatter(x[~np.isfinite(margin)], y[~np.isfinite(margin)], color="0.75", s=18)
        mesh = left.scatter(x, y, c=margin, cmap=cmap, norm=_norm(margin), s=18)
        right.scatter(x, y, c=codes, cmap=colours, norm=steps, s=18)
    fig.colorbar(mesh, ax=left, label="least margin [N]")
    left.set_title("least grasp margin (grey: the plan failed)")
    right.set_title("outcome")
    _legend(right, kinds)
    for ax in (left, right):
        ax.set_xlabel(_label(ranges[0]))
    left.set_ylabel(_label(ranges[1]))
    return _save(fig, plt, out / "margin_map.png")


def _save(fig: Any, plt: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_plots(table: Any, ranges: list[ParamRange], out_dir: Path) -> list[Path]:
    """Draw the figures of a sweep over ``ranges`` (one or two) whose rows are ``table``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    if table.num_rows == 0:
        return []
    if len(ranges) == 1:
        return [_one(table, ranges[0], plt, out_dir)]
    return [_two(table, ranges, plt, out_dir)]

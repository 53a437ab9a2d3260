"""PNG figures of a plan (``dex run --plot DIR``), drawn from its records only.

A plan is read as :class:`dexlang.plan.Plan` (the records the runtime builds and
:func:`dexlang.plan.read_plan` reads back), so a figure drawn from a plan file is the figure
drawn while planning.

Every figure is titled with the program's file and what it shows; every time axis marks the
move boundaries with the move's index, kind and source line; a finger has the same colour in
every figure and in the preview (:func:`dexlang.colors.finger_color`, by the finger's
index in the plan's hand); quantities are SI (N, N·m, m, s).  A figure that would be empty is
not written:

* ``contact_forces.png`` (a plan with steps): each finger's normal force against time (a gap
  where a grasp leaves the finger out) with its ``f_max`` (dashed), and below it the grasp
  margin ``d(lambda)`` (report sec. 6.3; the distance to the nearest force limit over the whole
  force area, negative = infeasible);
* ``friction_cones.png`` (a plan with steps): the report's Fig. 8 view at the step of least
  margin, drawn by :mod:`dexlang.runtime.fig8` (the drawing the preview shows): each contact's
  friction cone seen along its normal, the cone at ``f_max`` and at ``f_n`` (coloured by its
  friction margin, with a colour bar), the linearised pyramid and the tangential force;
* ``insertion_force.png`` (compliant moves into a hole; a compliant move against anything else
  draws none): per such move, the insertion depth and the reaction of the environment on the
  object - F_x, F_z and M_y in the object frame about its origin, the frame and point of the
  move's force area - against time, the force area's ``box`` bounds shaded (samples outside them
  marked red), Whitney's contact phases shaded on the depth panel and their changes dotted on
  the others (report sec. 7);
* ``guard.png`` (guarded moves): per guarded move and per comparison of its condition, the
  sensor's value against time since the move's start, the threshold, the instant the guard fired
  and the timeout.  Sensor values are recomputed from the plan by :mod:`dexlang.runtime.readings`,
  normal forces split by :func:`dexlang.contacts.split_force`.

matplotlib is imported here only, through :class:`matplotlib.figure.Figure` (Agg, no pyplot).
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dexlang.colors import finger_color, unit_rgb
from dexlang.compiled.ir import condition_text
from dexlang.contacts import split_force
from dexlang.plan import MoveRecord, Plan
from dexlang.runtime.fig8 import Fig8
from dexlang.runtime.readings import GuardSeries, environment_wrenches, guard_series
from dexlang.sensors import SENSOR_KINDS

if TYPE_CHECKING:
    from collections.abc import Sequence

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["move_label", "figures", "write_plots"]

_PHASE_COLOURS = {
    "chamfer": "tab:orange",
    "one_point": "tab:green",
    "two_point": "tab:red",
    "jammed": "black",
    "wedged": "black",
    "inserted": "tab:blue",
}
_DPI = 110
_FORCE_AREA_COLOUR = "tab:purple"
#: A reaction this far (N, N·m) beyond the force area's bounds is marked as outside it.
_OUTSIDE_TOL = 1e-9
#: Guard figure: colours that are no finger's (fingers: red, blue, green, purple, orange, brown).
_THRESHOLD_COLOUR = "0.35"
_FIRED_COLOUR = "#d01c8b"
_TITLE_WIDTH = 110


# ---------------------------------------------------------------------- shared pieces


def _figure(width: float, height: float) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def _rgb(plan: Plan, finger: str) -> tuple[float, float, float]:
    """The finger's colour (as in the preview), by its index in the plan's hand."""
    names = [f.name for f in plan.hand.fingers]
    return unit_rgb(finger_color(names.index(finger)))


def _program(plan: Plan) -> str:
    return Path(plan.program).name


def move_label(move: MoveRecord) -> str:
    """A move as figures name it: ``2 COMPLIANT_MOVE (line 71)``."""
    line = f" (line {move.line})" if move.line is not None else ""
    return f"{move.index} {move.kind}{line}"


def _mark_moves(axes: Sequence[Axes], plan: Plan, label_axis: Axes) -> None:
    """Move boundaries on every time axis; the moves' names on ``label_axis``."""
    from matplotlib.transforms import offset_copy

    for move in plan.moves:
        for ax in axes:
            ax.axvline(move.t_start, color="0.55", lw=0.8, ls="-", zorder=0)
        label_axis.text(
            move.t_start,
            0.98,
            move_label(move),
            transform=offset_copy(label_axis.get_xaxis_transform(), x=4, units="dots"),
            rotation=90,
            ha="left",
            va="top",
            fontsize=8,
            color="0.2",
            bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.75, "pad": 1.5},
        )


# ---------------------------------------------------------------------- contact forces


def _normal_forces(plan: Plan) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per finger with a contact (hand order): its normal force and its ``f_max`` per step, NaN
    where it has no contact (grasps may change fingers and limits)."""
    out = {}
    for finger in plan.contact_fingers():
        f_n, _ = split_force(plan.contact_column(finger, "force"), plan.contact_column(finger, "normal"))
        out[finger] = (f_n, plan.contact_parameter(finger, "fmax"))
    return out


def _contact_forces(plan: Plan) -> Figure:
    t = plan.times()
    fig = _figure(9, 7.5)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    forces = _normal_forces(plan)
    for finger, (f_n, _) in forces.items():
        ax1.plot(t, f_n, color=_rgb(plan, finger), lw=1.8, label=finger)
    limits = {float(v) for _, f_max in forces.values() for v in f_max[np.isfinite(f_max)]}
    if len(limits) == 1 and all(np.all(np.isfinite(f_max)) for _, f_max in forces.values()):
        (value,) = limits  # one limit for every finger all the time: one line
        ax1.axhline(value, color="0.2", ls="--", lw=1.2, label=f"f_max {value:g} N (every finger)")
    else:
        for finger, (_, f_max) in forces.items():
            ax1.plot(t, f_max, color=_rgb(plan, finger), ls="--", lw=1.2, label=f"{finger}: f_max")
    ax1.set_ylabel("normal force f_n [N]")
    ax1.set_ylim(bottom=0.0)
    ax1.grid(True, alpha=0.3)
    ax1.legend(loc="lower right", fontsize=8, ncol=2)
    ax2.plot(t, plan.margins(), color="black", lw=1.5, label="margin d(lambda)")
    ax2.axhline(0.0, color="tab:red", lw=1.0, label="0: below, the grasp cannot hold its force area")
    ax2.set_ylabel("grasp margin d(lambda) [N]")
    ax2.set_xlabel("t [s]")
    ax2.grid(True, alpha=0.3)
    ax2.legend(loc="lower right", fontsize=8)
    _mark_moves((ax1, ax2), plan, ax1)
    fig.suptitle(
        f"{_program(plan)}: contact normal forces and the grasp margin, method {plan.method}\n"
        "(margin: distance of the grasp forces to the nearest force limit over the whole force area)"
    )
    return fig


# ---------------------------------------------------------------------- friction cones


def _friction_cones(plan: Plan) -> Figure | None:
    margins = plan.margins()
    if not np.any(np.isfinite(margins)):
        return None
    k_step = int(np.nanargmin(margins))
    step = plan.step(k_step)
    view = Fig8(plan, dpi=_DPI, title_lines=2)
    view.show(k_step)
    view.set_title(
        f"{_program(plan)}: friction cones seen along each contact normal at the least margin "
        f"d = {margins[k_step]:.4g} N\n(step {k_step}, t = {step.t:.3f} s, move {move_label(plan.moves[step.move])})"
    )
    return view.figure


# ---------------------------------------------------------------------- insertion


def _phase_runs(phases: list[str]) -> list[tuple[int, int, str]]:
    """``(first, last, phase)`` of each run of equal phases."""
    runs, start = [], 0
    for k in range(1, len(phases) + 1):
        if k == len(phases) or phases[k] != phases[start]:
            runs.append((start, k - 1, phases[start]))
            start = k
    return runs


def _shade_phases(ax: Axes, t: np.ndarray, phases: list[str]) -> None:
    """Shade and name the time ranges of each contact phase (Whitney's phases)."""
    for first, last, phase in _phase_runs(phases):
        colour = _PHASE_COLOURS.get(phase)
        if colour is not None:
            ax.axvspan(t[first], t[last], color=colour, alpha=0.15, lw=0)
        ax.text(
            0.5 * (t[first] + t[last]),
            0.97,
            phase.replace("_", "-"),
            transform=ax.get_xaxis_transform(),
            ha="center",
            va="top",
            fontsize=8,
        )


def _phase_changes(ax: Axes, t: np.ndarray, phases: list[str]) -> None:
    """Thin lines where the contact phase changes."""
    for first, _, _ in _phase_runs(phases)[1:]:
        ax.axvline(t[first], color="0.5", ls=":", lw=1.0)


#: The insertion figure's panels: label, unit, component of the object-frame wrench.
_REACTION = (("F_x", "N", 0), ("F_z", "N", 2), ("M_y", "N·m", 4))


def _insertion_rows(plan: Plan, move: MoveRecord) -> tuple[np.ndarray, np.ndarray, list[str], np.ndarray]:
    """A move's steps with an insertion state: ``t`` (N,), the simulator's ``depth`` (N,) m, the
    contact phases and the environment's wrench on the object (N, 6)."""
    block, rows = plan.move_rows(move)
    inserting = block.has_insertion[rows]
    wrench = environment_wrenches(plan, block, rows)[inserting]
    return (
        block.t[rows][inserting],
        block.insertion[rows][inserting, 0],
        list(block.phase[rows][inserting]),
        wrench,
    )


def _inserts(plan: Plan, move: MoveRecord) -> bool:
    """Whether ``move`` is a compliant move with steps into a hole."""
    if move.kind != "COMPLIANT_MOVE" or not move.steps:
        return False
    block, rows = plan.move_rows(move)
    return bool(block.has_insertion[rows].any())


def _insertion(plan: Plan) -> Figure | None:
    moves = [m for m in plan.moves if _inserts(plan, m)]
    if not moves:
        return None
    fig = _figure(10 * len(moves), 10.5)
    grid = fig.subplots(4, len(moves), squeeze=False, sharex="col")
    for col, move in enumerate(moves):
        t, depth, phases, wrench = _insertion_rows(plan, move)
        area = move.force_area
        depth_ax = grid[0, col]
        depth_ax.plot(t, depth, color="black")
        depth_ax.set_ylabel("depth below the mouth [m]")
        outcome = "; ".join(e.message for e in move.events if e.kind in ("inserted", "jam", "wedge"))
        title = f"move {move_label(move)}" + (f": {outcome}" if outcome else "")
        depth_ax.set_title(textwrap.fill(title, _TITLE_WIDTH), fontsize=10)
        for row, (name, unit, component) in enumerate(_REACTION, start=1):
            ax = grid[row, col]
            ax.plot(t, wrench[:, component], color="black", lw=1.6, label=f"reaction {name}")
            if area is not None:
                lo, hi = area["lo"][component], area["hi"][component]
                ax.axhspan(lo, hi, color=_FORCE_AREA_COLOUR, alpha=0.15, lw=0)
                for bound in (lo, hi):
                    ax.axhline(bound, color=_FORCE_AREA_COLOUR, ls="--", lw=1.0)
                ax.plot(
                    [],
                    [],
                    color=_FORCE_AREA_COLOUR,
                    ls="--",
                    label=f"force area: {name} in [{lo:g}, {hi:g}] {unit} (the weight on top)",
                )
                values = wrench[:, component]
                outside = (values < lo - _OUTSIDE_TOL) | (values > hi + _OUTSIDE_TOL)
                if np.any(outside):
                    ax.plot(
                        t[outside],
                        values[outside],
                        "o",
                        color="tab:red",
                        ms=3,
                        label="outside the force area",
                    )
            ax.set_ylabel(f"{name} [{unit}]")
            ax.legend(loc="best", fontsize=8)
        grid[-1, col].set_xlabel("t [s]")
        _shade_phases(depth_ax, t, phases)
        for row in range(4):
            _phase_changes(grid[row, col], t, phases)
            grid[row, col].grid(True, alpha=0.3)
    fig.suptitle(
        f"{_program(plan)}: insertion - depth and Whitney's contact phases (top), and the hole's\n"
        "reaction on the object (object frame, about its origin) against the move's force area (shaded)"
    )
    return fig


# ---------------------------------------------------------------------- guards


def _guards(plan: Plan) -> list[tuple[MoveRecord, GuardSeries]]:
    found = []
    for move in plan.moves:
        series = guard_series(plan, move)
        if series is not None:
            found.append((move, series))
    return found


def _guard_panel(ax: Axes, plan: Plan, move: MoveRecord, series: GuardSeries, k: int) -> None:
    comparison = series.comparisons[k]
    sensor = comparison.sensor
    colour = _rgb(plan, sensor.finger) if sensor.finger is not None else (0.0, 0.0, 0.0)
    unit = SENSOR_KINDS[sensor.kind].fields[sensor.field].unit
    t = series.t - move.t_start
    name = comparison.text.split(comparison.op)[0].strip()
    held = "holds at the end of the move" if series.held[k, -1] else "does not hold at the end of the move"
    ax.plot(t, series.values[k], color=colour, lw=1.8, label=f"{name} [{unit}]: {held}")
    ax.axhline(
        comparison.threshold,
        color=_THRESHOLD_COLOUR,
        ls="--",
        lw=1.4,
        label=f"threshold: {comparison.op} {comparison.threshold:g} {unit} ({comparison.text})",
    )
    for event in move.events:
        if event.kind == "guard_fired":
            fired = event.t - move.t_start
            ax.axvline(fired, color=_FIRED_COLOUR, lw=1.4, label=f"guard fired at {fired:.4f} s")
    assert move.sensor is not None
    timeout = move.sensor.timeout
    if timeout is not None and timeout <= t[-1] + 1e-9:
        ax.axvline(timeout, color="0.3", ls=":", lw=1.2, label=f"timeout {timeout:g} s")
    ax.set_ylabel(f"{name} [{unit}]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)


def _guard(plan: Plan) -> Figure | None:
    guards = _guards(plan)
    if not guards:
        return None
    rows = sum(len(series.comparisons) for _, series in guards)
    fig = _figure(9, 2.8 * rows + 1.0)
    axes = list(fig.subplots(rows, 1, squeeze=False)[:, 0])
    for move, series in guards:
        timeout = move.sensor.timeout if move.sensor is not None else None
        title = f"move {move_label(move)}: until {condition_text(series.condition)}" + (
            f" timeout {timeout:g} s" if timeout is not None else ""
        )
        axes[0].set_title(textwrap.fill(title, _TITLE_WIDTH), fontsize=10)
        for k in range(len(series.comparisons)):
            _guard_panel(axes.pop(0), plan, move, series, k)
    for ax in fig.axes:
        ax.set_xlabel("t since the move's start [s]")
    fig.suptitle(f"{_program(plan)}: guarded moves - each sensor of the condition against its threshold")
    return fig


# ---------------------------------------------------------------------- all of them


#: Every figure, by file name, in the order they are written.
_DRAWERS = {
    "contact_forces.png": _contact_forces,
    "friction_cones.png": _friction_cones,
    "insertion_force.png": _insertion,
    "guard.png": _guard,
}


def figures(plan: Plan) -> dict[str, Figure]:
    """The figures of ``plan`` that are not empty, by file name, as
    :class:`matplotlib.figure.Figure` s (none for a plan without steps)."""
    if not plan.step_count:
        return {}
    drawn = {name: draw(plan) for name, draw in _DRAWERS.items()}
    return {name: fig for name, fig in drawn.items() if fig is not None}


def write_plots(plan: Plan, out_dir: Path) -> list[Path]:
    """Write the figures of ``plan`` into ``out_dir``; return their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, fig in figures(plan).items():
        fig.savefig(out_dir / name, dpi=_DPI)
        written.append(out_dir / name)
    return written

"""Time plots of a plan in the Viser panel (uPlot): normal forces, margin, lambda, joint
torques, and - where the plan has them - the insertion reaction and the guards.

Each chart has a *cursor* series on its own ``[0, 1]`` scale that is 1 at the current step and
0 elsewhere: uPlot draws it as a thin spike, the step cursor, and moving the cursor only means
sending that chart's data again (the server throttles this while the plan plays).  A chart
whose series carry two units (N and N·m, say) gets an axis for each, left and right, and each
axis its range from the finite values (a series is NaN where it does not apply: outside its
move, without a contact).  The
insertion and guard charts read the plan as the PNG figures do (:mod:`dexlang.runtime.readings`).
"""

from __future__ import annotations

import numpy as np
import viser
from msgspec import Struct
from viser import uplot

from dexlang.colors import finger_color
from dexlang.plan import Plan
from dexlang.preview.plan_view import PlanView
from dexlang.runtime.readings import guard_series, plan_environment_wrenches
from dexlang.sensors import SENSOR_KINDS

__all__ = ["PlotSpec", "plot_specs", "insertion_spec", "guard_spec", "PlanPlots"]

_CURSOR_SCALE = "cursor"
#: The insertion chart: label, unit, component of the object-frame wrench, colour.
_REACTION = (
    ("F_x", "N", 0, "rgb(214, 39, 40)"),
    ("F_z", "N", 2, "rgb(31, 119, 180)"),
    ("M_y", "N·m", 4, "rgb(0, 0, 0)"),
)
_THRESHOLD = "rgb(110, 110, 110)"
_DASH = (6.0, 4.0)


class PlotSpec(Struct, frozen=True):
    """One chart: its title and named series (each a per-step array with its SI unit, a CSS
    colour and whether it is drawn dashed: limits and thresholds)."""

    title: str
    labels: tuple[str, ...]
    values: tuple[np.ndarray, ...]
    colors: tuple[str, ...]
    units: tuple[str, ...]
    dashed: tuple[bool, ...] = ()

    @property
    def scales(self) -> tuple[str, ...]:
        """The chart's units, in order of first use (one y axis each)."""
        return tuple(dict.fromkeys(self.units))

    def is_dashed(self, k: int) -> bool:
        return bool(self.dashed) and self.dashed[k]

    def range_of(self, unit: str) -> tuple[float, float]:
        """The y range of the series in ``unit``: their finite values, 5 % to spare (uPlot
        cannot find it itself in series that are NaN where they do not apply)."""
        values = np.concatenate(
            [v[np.isfinite(v)] for v, u in zip(self.values, self.units, strict=True) if u == unit]
        )
        lo, hi = (float(values.min()), float(values.max())) if values.size else (0.0, 1.0)
        spare = 0.05 * (hi - lo) or 0.05 * max(abs(hi), 1e-9)
        return lo - spare, hi + spare


def _css(rgb: tuple[int, int, int]) -> str:
    """A CSS colour for an RGB triple."""
    return f"rgb({rgb[0]}, {rgb[1]}, {rgb[2]})"


def plot_specs(view: PlanView) -> list[PlotSpec]:
    """The charts of a plan: the four of every plan, then the insertion reaction and the guards
    when it has them (series with no finite value are left out, charts without any dropped)."""
    contacts = list(view.contacts.values())
    finger_index = {f: i for i, f in enumerate(view.finger_names)}
    normal = PlotSpec(
        "normal forces",
        tuple(c.finger for c in contacts),
        tuple(np.where(c.present, c.normal_force, np.nan) for c in contacts),
        tuple(_css(finger_color(finger_index.get(c.finger, k))) for k, c in enumerate(contacts)),
        ("N",) * len(contacts),
    )
    margin = PlotSpec("margin d(lambda)", ("margin",), (view.margins,), ("rgb(40, 160, 60)",), ("N",))
    width = view.lambdas.shape[1]
    lam = PlotSpec(
        "lambda",
        tuple(f"lambda{k + 1}" for k in range(width)),
        tuple(view.lambdas[:, k] for k in range(width)),
        tuple(_css(finger_color(k)) for k in range(width)),
        ("N" if view.plan.lambda_basis == "pairwise-squeeze" else "",) * width,
    )
    labels, values, colors = [], [], []
    for i, finger in enumerate(view.finger_names):
        for j in range(view.torques[i].shape[1]):
            labels.append(f"{finger} tau{j + 1}")
            values.append(view.torques[i][:, j])
            shade = finger_color(i)
            fade = 0.25 * j
            colors.append(_css(tuple(int(c + (255 - c) * fade) for c in shade)))  # type: ignore[arg-type]
    torques = PlotSpec("joint torques", tuple(labels), tuple(values), tuple(colors), ("N·m",) * len(labels))
    specs = [normal, margin, lam, torques, insertion_spec(view.plan), guard_spec(view.plan)]
    return [s for s in (_finite_only(spec) for spec in specs if spec is not None) if s.values]


def insertion_spec(plan: Plan) -> PlotSpec | None:
    """The insertion chart: the environment's reaction on the object during the compliant moves
    into a hole (F_x, F_z in N, M_y in N·m; object frame, about its origin - the components the
    force area of sec. 7 bounds), with each move's force-area bounds dashed; None without an
    insertion.  The same numbers as ``insertion_force.png``."""
    inserting = plan.column("has_insertion").astype(bool) if plan.step_count else np.zeros(0, bool)
    if not inserting.any():
        return None
    wrench = np.where(inserting[:, None], plan_environment_wrenches(plan), np.nan)
    labels, values, colors, units, dashed = [], [], [], [], []
    for name, unit, component, colour in _REACTION:
        labels.append(name)
        values.append(wrench[:, component])
        colors.append(colour)
        units.append(unit)
        dashed.append(False)
        for side, bound in (("lo", "min"), ("hi", "max")):
            line = np.full(plan.step_count, np.nan)
            for move in plan.moves:
                if move.force_area is not None and move.kind == "COMPLIANT_MOVE" and move.steps:
                    line[move.first_step : move.last_step + 1] = move.force_area[side][component]
            labels.append(f"{name} {bound} (force area)")
            values.append(np.where(inserting, line, np.nan))
            colors.append(colour)
            units.append(unit)
            dashed.append(True)
    return PlotSpec(
        "insertion reaction", tuple(labels), tuple(values), tuple(colors), tuple(units), tuple(dashed)
    )


def guard_spec(plan: Plan) -> PlotSpec | None:
    """The guard chart: each guarded move's sensors (as its condition reads them, SI) over its
    steps with their thresholds dashed, in the finger's colour for a finger's sensor; None
    without a guarded move.  The same numbers as ``guard.png``."""
    names = [f.name for f in plan.hand.fingers]
    labels, values, colors, units, dashed = [], [], [], [], []
    for move in plan.moves:
        series = guard_series(plan, move)
        if series is None:
            continue
        for k, comparison in enumerate(series.comparisons):
            sensor = comparison.sensor
            colour = _css(finger_color(names.index(sensor.finger))) if sensor.finger else "rgb(0, 0, 0)"
            unit = SENSOR_KINDS[sensor.kind].fields[sensor.field].unit
            name = comparison.text.split(comparison.op)[0].strip()
            for label, row, dash in (
                (f"{move.index}: {name}", series.values[k], False),
                (
                    f"{move.index}: {comparison.op} {comparison.threshold:g} {unit}",
                    comparison.threshold,
                    True,
                ),
            ):
                line = np.full(plan.step_count, np.nan)
                line[move.first_step : move.last_step + 1] = row
                labels.append(label)
                values.append(line)
                colors.append(_THRESHOLD if dash else colour)
                units.append(unit)
                dashed.append(dash)
    if not labels:
        return None
    return PlotSpec("guards", tuple(labels), tuple(values), tuple(colors), tuple(units), tuple(dashed))


def _finite_only(spec: PlotSpec) -> PlotSpec:
    """``spec`` without the series that have no finite value."""
    keep = [k for k, v in enumerate(spec.values) if np.any(np.isfinite(v))]
    return PlotSpec(
        spec.title,
        tuple(spec.labels[k] for k in keep),
        tuple(spec.values[k] for k in keep),
        tuple(spec.colors[k] for k in keep),
        tuple(spec.units[k] for k in keep),
        tuple(spec.is_dashed(k) for k in keep),
    )


class PlanPlots:
    """The charts in a GUI folder, with a movable step cursor."""

    def __init__(self, server: viser.ViserServer, view: PlanView) -> None:
        self.view = view
        self.specs = plot_specs(view)
        self.times = view.times.astype(float)
        self.handles: list[viser.GuiUplotHandle] = []
        self.step = 0
        with server.gui.add_folder("Plots", expand_by_default=False):
            for spec in self.specs:
                self.handles.append(self._add(server, spec))

    def _cursor(self, step: int) -> np.ndarray:
        """The cursor series: 1 at ``step``, 0 elsewhere."""
        cursor = np.zeros(len(self.times))
        cursor[step] = 1.0
        return cursor

    def _data(self, spec: PlotSpec, step: int) -> tuple[np.ndarray, ...]:
        """A chart's data arrays with the cursor at ``step``."""
        return (self.times, *[np.asarray(v, dtype=float) for v in spec.values], self._cursor(step))

    def _add(self, server: viser.ViserServer, spec: PlotSpec) -> viser.GuiUplotHandle:
        """Add one chart to the GUI: a y axis per unit (the first on the left)."""
        scales = spec.scales
        series: list[uplot.Series] = [uplot.Series(label="t (s)")]
        for k, (label, color, unit) in enumerate(zip(spec.labels, spec.colors, spec.units, strict=True)):
            line = uplot.Series(label=label, stroke=color, width=1.5, scale=unit or "y")
            if spec.is_dashed(k):
                line["dash"] = _DASH
            series.append(line)
        series.append(uplot.Series(label="step", stroke="rgba(0, 0, 0, 0.45)", width=1, scale=_CURSOR_SCALE))
        axes = [uplot.Axis()]
        axes += [uplot.Axis(scale=u or "y", side=3 if i == 0 else 1, label=u) for i, u in enumerate(scales)]
        axes.append(uplot.Axis(scale=_CURSOR_SCALE, show=False))
        single = f" [{scales[0]}]" if len(scales) == 1 and scales[0] else ""
        return server.gui.add_uplot(
            data=self._data(spec, self.step),
            series=tuple(series),
            title=spec.title + single,
            scales={
                "x": uplot.Scale(time=False),
                _CURSOR_SCALE: uplot.Scale(range=(0.0, 1.0)),
                **{u or "y": uplot.Scale(range=spec.range_of(u)) for u in scales},
            },
            axes=tuple(axes),
            legend=uplot.Legend(show=True),
            aspect=1.6,
        )

    def set_step(self, step: int) -> None:
        """Move every chart's cursor to ``step``."""
        self.step = step
        for spec, handle in zip(self.specs, self.handles, strict=True):
            handle.data = self._data(spec, step)

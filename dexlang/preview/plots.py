"""Time plots of a plan in the Viser panel (uPlot): normal forces, margin, lambda, joint torques.

Each chart has a *cursor* series on its own ``[0, 1]`` scale that is 1 at the current step and
0 elsewhere: uPlot draws it as a thin spike, the step cursor, and moving the cursor only means
sending that chart's data again (the server throttles this while the plan plays).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import viser
from viser import uplot

from dexlang.colors import finger_color
from dexlang.preview.plan_view import PlanView

__all__ = ["PlotSpec", "plot_specs", "PlanPlots"]

_CURSOR_SCALE = "cursor"


@dataclass(frozen=True)
class PlotSpec:
    """One chart: its title, y-axis unit and named series (each a per-step array, CSS colour)."""

    title: str
    unit: str
    labels: tuple[str, ...]
    values: tuple[np.ndarray, ...]
    colors: tuple[str, ...]


def _css(rgb: tuple[int, int, int]) -> str:
    """A CSS colour for an RGB triple."""
    return f"rgb({rgb[0]}, {rgb[1]}, {rgb[2]})"


def plot_specs(view: PlanView) -> list[PlotSpec]:
    """The four charts of a plan (series with no finite value are left out)."""
    contacts = list(view.contacts.values())
    finger_index = {f: i for i, f in enumerate(view.finger_names)}
    normal = PlotSpec(
        "normal forces",
        "N",
        tuple(c.finger for c in contacts),
        tuple(np.where(c.present, c.normal_force, np.nan) for c in contacts),
        tuple(_css(finger_color(finger_index.get(c.finger, k))) for k, c in enumerate(contacts)),
    )
    margin = PlotSpec("margin d(lambda)", "N", ("margin",), (view.margins,), ("rgb(40, 160, 60)",))
    width = view.lambdas.shape[1]
    lam = PlotSpec(
        "lambda",
        "N" if view.plan.get("lambda_basis") == "pairwise-squeeze" else "",
        tuple(f"lambda{k + 1}" for k in range(width)),
        tuple(view.lambdas[:, k] for k in range(width)),
        tuple(_css(finger_color(k)) for k in range(width)),
    )
    labels, values, colors = [], [], []
    for i, finger in enumerate(view.finger_names):
        for j in range(view.torques[i].shape[1]):
            labels.append(f"{finger} tau{j + 1}")
            values.append(view.torques[i][:, j])
            shade = finger_color(i)
            fade = 0.25 * j
            colors.append(_css(tuple(int(c + (255 - c) * fade) for c in shade)))  # type: ignore[arg-type]
    torques = PlotSpec("joint torques", "N·m", tuple(labels), tuple(values), tuple(colors))
    return [_finite_only(spec) for spec in (normal, margin, lam, torques)]


def _finite_only(spec: PlotSpec) -> PlotSpec:
    """``spec`` without the series that have no finite value."""
    keep = [k for k, v in enumerate(spec.values) if np.any(np.isfinite(v))]
    return PlotSpec(
        spec.title,
        spec.unit,
        tuple(spec.labels[k] for k in keep),
        tuple(spec.values[k] for k in keep),
        tuple(spec.colors[k] for k in keep),
    )


class PlanPlots:
    """The charts in a GUI folder, with a movable step cursor."""

    def __init__(self, server: viser.ViserServer, view: PlanView) -> None:
        self.view = view
        self.specs = [s for s in plot_specs(view) if s.values]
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
        """Add one chart to the GUI."""
        series: list[uplot.Series] = [uplot.Series(label="t (s)")]
        series += [
            uplot.Series(label=label, stroke=color, width=1.5)
            for label, color in zip(spec.labels, spec.colors, strict=True)
        ]
        series.append(uplot.Series(label="step", stroke="rgba(0, 0, 0, 0.45)", width=1, scale=_CURSOR_SCALE))
        return server.gui.add_uplot(
            data=self._data(spec, self.step),
            series=tuple(series),
            title=f"{spec.title} [{spec.unit}]" if spec.unit else spec.title,
            scales={"x": uplot.Scale(time=False), _CURSOR_SCALE: uplot.Scale(range=(0.0, 1.0))},
            axes=(uplot.Axis(), uplot.Axis(), uplot.Axis(scale=_CURSOR_SCALE, show=False)),
            legend=uplot.Legend(show=True),
            aspect=1.6,
        )

    def set_step(self, step: int) -> None:
        """Move every chart's cursor to ``step``."""
        self.step = step
        for spec, handle in zip(self.specs, self.handles, strict=True):
            handle.data = self._data(spec, step)

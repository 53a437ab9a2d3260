"""The report's Fig. 8 view of a plan: each contact's friction cone seen along its normal.

The one drawing of it: ``dex run --plot`` writes it as ``friction_cones.png`` (at the step of
least margin) and the preview shows it in its panel at the current step.  For each finger that
touches the object somewhere in the plan, one cell in its contact frame's x-y plane (the axes
of the pyramid rows, report sec. 6.1), in newtons:

* the cone at the finger's largest normal force, a grey circle of radius ``mu f_max``: the
  most tangential force the contact could ever carry;
* the cone at the current normal force, a circle of radius ``mu f_n``, coloured by the
  contact's *friction margin* ``1 - |f_t| / (mu f_n)`` - green at 1 (a pure push), yellow at
  0.5, red at 0 and below (on the cone: slipping); the colour bar says which colour is which
  margin (:func:`dexlang.colors.margin_color`, the ramp the preview's cones use);
* the linearised pyramid at ``f_n`` (dashed): the section the contact model's pyramid rows
  admit (:meth:`dexlang.contacts.ContactModel.pyramid_section`; PF's square of half-side
  ``mu / sqrt(2) f_n``), what the LP planner holds the force in;
* the tangential force ``f_t`` (:func:`dexlang.contacts.split_force`), an arrow from the centre
  in the finger's colour (the colour it has in every figure and in the preview), which also
  frames the cell.

The force does not slip exactly when the arrow stays inside the coloured circle.  A contact
without a cone (``P``) carries a normal force only, and a finger without a contact at the step
has none: their cells say so.  Each cell's scale is fixed over the whole plan (its largest rim
radius or tangential force), so that steps compare.  Drawn with matplotlib (Agg, no pyplot);
the figure and its artists are built once and moved to a step, about 30 ms per image.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from typing import TYPE_CHECKING

import numpy as np
from msgspec import Struct

from dexlang.colors import finger_color, margin_color, unit_rgb
from dexlang.contacts import ContactSpec, contact_model, split_force

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import FancyArrowPatch
    from matplotlib.text import Text

    from dexlang.plan import Plan

__all__ = ["ConeTrack", "cone_tracks", "friction_margin", "Fig8"]

_RIM = "0.55"
_PYRAMID = "0.25"
_CIRCLE = np.linspace(0.0, 2.0 * np.pi, 181)
#: Headroom around a cell's largest circle or arrow.
_HEADROOM = 1.15


def friction_margin(
    normal_force: np.ndarray | float, tangential: np.ndarray, mu: np.ndarray | float
) -> np.ndarray:
    """``1 - |f_t| / (mu f_n)``: 1 for a pure push, 0 on the cone, negative when slipping (a
    push without friction capacity, ``mu f_n = 0``, counts as on the cone)."""
    capacity = mu * np.maximum(normal_force, 0.0)
    size = np.linalg.norm(tangential, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(capacity > 0.0, 1.0 - size / np.where(capacity > 0.0, capacity, 1.0), 0.0)


class ConeTrack(Struct, frozen=True):
    """One finger's contact over the whole plan, as Fig. 8 shows it (NaN / False where the
    finger has no contact): ``normal_force`` (S,) N, ``tangential`` (S, 2) N in the contact
    frame's x and y, ``mu``, ``fmax`` (S,) and ``limit``, the cell's half-width (N)."""

    finger: str
    index: int  # in the plan's hand, for the colour
    present: np.ndarray
    normal_force: np.ndarray
    tangential: np.ndarray
    mu: np.ndarray
    fmax: np.ndarray
    limit: float

    @property
    def colour(self) -> tuple[float, float, float]:
        return unit_rgb(finger_color(self.index))

    def margin(self, step: int) -> float:
        """The friction margin at ``step`` (see :func:`friction_margin`)."""
        return float(friction_margin(self.normal_force[step], self.tangential[step], self.mu[step]))


def cone_tracks(plan: Plan) -> list[ConeTrack]:
    """The Fig. 8 data of every finger that touches the object in ``plan`` (hand order)."""
    names = [f.name for f in plan.hand.fingers]
    tracks = []
    for finger in plan.contact_fingers():
        force = plan.contact_column(finger, "force")
        frame = plan.contact_column(finger, "frame")  # columns x, y, z; z the outward normal
        f_n, f_t = split_force(force, frame[:, :, 2])
        xy = np.einsum("sa,sab->sb", f_t, frame[:, :, :2])
        mu, fmax = plan.contact_parameter(finger, "mu"), plan.contact_parameter(finger, "fmax")
        biggest = float(np.nanmax(np.concatenate([mu * fmax, np.linalg.norm(xy, axis=1)])))
        tracks.append(
            ConeTrack(
                finger,
                names.index(finger),
                np.isfinite(f_n),
                f_n,
                xy,
                mu,
                fmax,
                _HEADROOM * biggest if biggest > 0.0 else 1.0,
            )
        )
    return tracks


class _Cell(Struct):
    """The artists of one finger's cell, moved to a step by :meth:`Fig8.show`."""

    track: ConeTrack
    axes: Axes
    rim: Line2D
    cone: Line2D
    pyramid: Line2D
    arrow: FancyArrowPatch
    dot: Line2D
    title: Text
    note: Text


class Fig8:
    """The Fig. 8 figure of a plan, moved to any step with :meth:`show`.

    ``columns`` cells per row (default: all in one row; the preview's narrow panel uses 2),
    ``cell`` the side of a cell in inches, ``font`` the text size in points, ``title_lines`` the
    lines of the titles :meth:`set_title` will set (room is made for them); the legend sits in
    a spare cell or under the cells, the colour bar of the friction margin under the cells.
    :meth:`image` gives the figure at a step as an RGB array (cached per step)."""

    def __init__(
        self,
        plan: Plan,
        *,
        columns: int | None = None,
        cell: float = 3.6,
        font: float = 10.0,
        dpi: int = 110,
        title_lines: int = 0,
        cache_size: int = 256,
    ) -> None:
        from matplotlib.figure import Figure

        self.plan = plan
        self.tracks = cone_tracks(plan)
        self.dpi = dpi
        self.font = font
        count = max(len(self.tracks), 1)
        self.columns = min(columns or count, count)
        rows = math.ceil(count / self.columns)
        legend_height = 0.9 if count % self.columns else 1.5  # in a spare cell, else below
        self.figure: Figure = Figure(
            figsize=(
                cell * self.columns,
                (cell + 0.3) * rows + (legend_height + 0.3 * title_lines) * font / 10.0,
            ),
            dpi=dpi,
            layout="constrained",
        )
        grid = self.figure.subplots(rows, self.columns, squeeze=False)
        axes = list(grid.ravel())
        for spare in axes[len(self.tracks) :]:
            spare.set_axis_off()
        self.cells = [self._cell(track, ax) for track, ax in zip(self.tracks, axes, strict=False)]
        if not self.tracks:
            axes[0].text(0.5, 0.5, "no contacts in the plan", ha="center", va="center", fontsize=font)
        spare = axes[len(self.tracks)] if len(axes) > len(self.tracks) else None
        self._legend(list(grid.ravel()[: len(self.tracks)]) or axes, spare)
        # as many lines as the titles :meth:`set_title` will get, for the layout
        self.title = self.figure.suptitle("\n".join(["Xg"] * title_lines), fontsize=font + 1)
        self.step: int | None = None
        self._cache: OrderedDict[int, np.ndarray] = OrderedDict()
        self._cache_size = cache_size
        self._fix_layout()

    def _fix_layout(self) -> None:
        """Lay the figure out once (the texts of every step have the same number of lines) and
        keep that layout; draw everything that does not change with the step once, as the
        background that :meth:`image` draws each step's artists on (blitting)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        self.canvas = FigureCanvasAgg(self.figure)
        if self.tracks:
            self.show(0)
        self.canvas.draw()
        self.figure.set_layout_engine("none")
        moving = self._moving()
        shown = [(a, a.get_visible()) for a in moving]
        titles = [(c.title, c.title.get_position()) for c in self.cells]  # placed by the full draw
        for artist in moving:
            artist.set_visible(False)
        self.canvas.draw()
        self._background = self.canvas.copy_from_bbox(self.figure.bbox)
        for artist, visible in shown:
            artist.set_visible(visible)
        for title, position in titles:
            title.set_position(position)

    def _moving(self) -> list[Artist]:
        """The artists that change from step to step."""
        per_cell = [(c.rim, c.cone, c.pyramid, c.arrow, c.dot, c.title, c.note) for c in self.cells]
        return [self.title, *(a for artists in per_cell for a in artists)]

    # ------------------------------------------------------------------ building
    def _cell(self, track: ConeTrack, ax: Axes) -> _Cell:
        from matplotlib.patches import FancyArrowPatch
        from matplotlib.ticker import MaxNLocator

        colour, lim, small = track.colour, track.limit, self.font - 1
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.axhline(0.0, color="0.88", lw=0.8, zorder=0)
        ax.axvline(0.0, color="0.88", lw=0.8, zorder=0)
        ax.tick_params(labelsize=small - 1)
        ax.xaxis.set_major_locator(MaxNLocator(3, symmetric=True))
        ax.yaxis.set_major_locator(MaxNLocator(3, symmetric=True))
        for spine in ax.spines.values():
            spine.set_edgecolor(colour)
            spine.set_linewidth(2.5)
        (rim,) = ax.plot([], [], color=_RIM, lw=1.4)
        (cone,) = ax.plot([], [], lw=3.0)
        (pyramid,) = ax.plot([], [], color=_PYRAMID, lw=1.2, ls="--")
        arrow = FancyArrowPatch((0, 0), (0, 0), arrowstyle="-|>", mutation_scale=18, color=colour, lw=2.5)
        ax.add_patch(arrow)
        (dot,) = ax.plot([0.0], [0.0], "o", color=colour, ms=4)
        title = ax.set_title(track.finger, color=colour, fontsize=self.font + 1, fontweight="bold")
        note = ax.set_xlabel(" \n ", fontsize=small)
        return _Cell(track, ax, rim, cone, pyramid, arrow, dot, title, note)

    def _legend(self, axes: list[Axes], spare: Axes | None) -> None:
        """The legend (in the first spare cell, else under the cells) and the colour bar of
        the friction margin under the cells."""
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import ListedColormap, Normalize
        from matplotlib.lines import Line2D

        ramp = ListedColormap([unit_rgb(margin_color(x)) for x in np.linspace(0, 1, 64)])
        handles = [
            Line2D([], [], color=_RIM, lw=1.4, label="cone at f_max"),
            Line2D([], [], color=unit_rgb(margin_color(1.0)), lw=3.0, label="cone at f_n"),
            Line2D([], [], color=_PYRAMID, lw=1.2, ls="--", label="pyramid at f_n"),
            Line2D([], [], color="0.2", lw=2.5, marker=">", label="tangential force"),
        ]
        title = "contact frame x, y [N]"
        if spare is not None:
            spare.legend(
                handles=handles,
                loc="center",
                fontsize=self.font - 1,
                title=title,
                title_fontsize=self.font - 1,
                frameon=False,
            )
        else:
            self.figure.legend(
                handles=handles,
                loc="outside lower center",
                ncols=4,
                fontsize=self.font - 1,
                title=title,
                title_fontsize=self.font - 1,
            )
        bar = self.figure.colorbar(
            ScalarMappable(Normalize(0.0, 1.0), ramp),
            ax=axes,
            orientation="horizontal",
            location="bottom",
            fraction=0.05,
            aspect=40,
            ticks=[0.0, 0.5, 1.0],
        )
        bar.ax.set_xticklabels(["0: slips", "0.5", "1: pure push"], fontsize=self.font - 1)
        bar.set_label("cone colour: friction margin 1 - |f_t|/(mu f_n)", fontsize=self.font - 1)

    # ------------------------------------------------------------------ a step
    def show(self, step: int) -> None:
        """Move every cell to plan step ``step``."""
        for cell in self.cells:
            self._show_cell(cell, step)
        self.step = step

    def _show_cell(self, cell: _Cell, step: int) -> None:
        track = cell.track
        present = bool(track.present[step])
        info = self.plan.contact_info(track.finger, step) if present else None
        has_cone = info is not None and contact_model(info.model).draws_cone
        for artist in (cell.rim, cell.cone, cell.pyramid, cell.arrow, cell.dot):
            artist.set_visible(has_cone)
        if info is None:
            cell.title.set_text(f"{track.finger}: no contact")
            cell.note.set_text(" \n ")
            return
        f_n = max(float(track.normal_force[step]), 0.0)
        if not has_cone:
            cell.title.set_text(f"{track.finger} ({info.model})")
            cell.note.set_text(f"f_n {f_n:.3g} N\nno friction cone: a normal force only")
            return
        rim, radius = info.mu * info.fmax, info.mu * f_n
        cell.rim.set_data(rim * np.cos(_CIRCLE), rim * np.sin(_CIRCLE))
        cell.cone.set_data(radius * np.cos(_CIRCLE), radius * np.sin(_CIRCLE))
        margin = track.margin(step)
        cell.cone.set_color(unit_rgb(margin_color(margin)))
        spec = ContactSpec(info.model, info.mu, info.mu_n, info.fmax, info.finger)
        section = spec.kind.pyramid_section(spec, f_n)
        closed = np.vstack([section, section[:1]])
        cell.pyramid.set_data(closed[:, 0], closed[:, 1])
        x, y = (float(v) for v in track.tangential[step])
        length = math.hypot(x, y) / track.limit  # of the cell's half-width
        cell.arrow.set_positions((0.0, 0.0), (x, y))
        cell.arrow.set_mutation_scale(float(np.clip(60.0 * length, 5.0, 18.0)))
        cell.arrow.set_visible(length > 1e-3)
        cell.title.set_text(f"{track.finger} ({info.model}, mu {info.mu:g})")
        cell.note.set_text(f"f_n {f_n:.3g} N, |f_t| {math.hypot(x, y):.3g} N\nfriction margin {margin:.2f}")

    def set_title(self, text: str) -> None:
        """The figure's title (above the cells)."""
        self.title.set_text(text)

    def image(self, step: int) -> np.ndarray:
        """The figure at ``step`` as an (H, W, 3) uint8 RGB array (the last ``cache_size``
        steps drawn are cached)."""
        if step in self._cache:
            self._cache.move_to_end(step)
            return self._cache[step]
        self.show(step)
        self.canvas.restore_region(self._background)
        for artist in self._moving():
            self.figure.draw_artist(artist)
        pixels = np.asarray(self.canvas.buffer_rgba())[..., :3].copy()
        self._cache[step] = pixels
        if len(self._cache) > self._cache_size:
            self._cache.popitem(last=False)
        return pixels

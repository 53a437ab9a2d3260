"""The picture of ``dex show hand --plot DIR``: the hand at the zero pose and its workspace.

``hand_<name>.png`` has two panels, the projections on the hand frame's x-y plane (seen from
``+z``, above the palm) and x-z plane (seen from ``-y``), in metres, equal scales.  Per finger,
in its colour (:func:`dexlang.colors.finger_color`, the preview's and the plan
figures' colours): the sampled fingertip-centre workspace as a light point cloud
(:mod:`dexlang.handview.workspace`), and on top, opaque, the finger at the zero pose - its
joint origins joined by straight segments, the base marked by a square, the fingertip sphere as
a circle of the tip radius around the tip centre.

matplotlib is used through :class:`matplotlib.figure.Figure` (the Agg canvas, no pyplot state).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from dexlang.colors import finger_color, unit_rgb
from dexlang.handview.layout import HandLayout
from dexlang.handview.workspace import FingerWorkspace

__all__ = ["figure_name", "draw_hand"]

#: The projections drawn: panel title and the two hand-frame axes (0 = x, 1 = y, 2 = z).
_VIEWS = (("top view: x-y plane, seen from +z", (0, 1)), ("front view: x-z plane, seen from -y", (0, 2)))
_AXIS = "xyz"
_CLOUD_ALPHA = 0.3


def figure_name(layout: HandLayout) -> str:
    """The file name of a hand's picture."""
    return f"hand_{layout.name}.png"


def draw_hand(layout: HandLayout, workspaces: Sequence[FingerWorkspace], source: str, out_dir: Path) -> Path:
    """Write the picture of ``layout`` and its ``workspaces`` into ``out_dir``; its path."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    fig = Figure(figsize=(13, 6.5), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, (title, (a, b)) in zip(axes, _VIEWS, strict=True):
        for i, (finger, cloud) in enumerate(zip(layout.fingers, workspaces, strict=True)):
            colour = unit_rgb(finger_color(i))
            ax.scatter(
                cloud.points[:, a],
                cloud.points[:, b],
                s=6,
                color=colour,
                alpha=_CLOUD_ALPHA,
                linewidths=0,
                rasterized=True,
            )
            chain = finger.chain
            ax.plot(chain[:, a], chain[:, b], "-o", color=colour, lw=2.5, ms=4, label=finger.name)
            ax.plot(chain[0, a], chain[0, b], "s", color=colour, mec="black", ms=8)
            ax.add_patch(
                Circle((finger.tip[a], finger.tip[b]), finger.tip_radius, fill=False, color=colour, lw=2)
            )
        ax.plot([0.0], [0.0], "+", color="black", ms=12, mew=1.5)  # the origin of C_h
        ax.set_title(title)
        ax.set_xlabel(f"{_AXIS[a]} [m]")
        ax.set_ylabel(f"{_AXIS[b]} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    axes[0].legend(title="finger (zero pose)", loc="best", fontsize=9)
    per_finger = ", ".join(f"{w.finger} {len(w.points)}" for w in workspaces)
    fig.suptitle(
        f"hand {layout.name} ({source}): fingers at the zero pose (lines; square = base, + = origin of C_h)\n"
        f"and the fingertip centres reachable within the joint ranges (point clouds: {per_finger} configurations)"
    )
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / figure_name(layout)
    fig.savefig(path, dpi=100)
    return path

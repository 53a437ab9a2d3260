"""PNG figures of a plan (``dex run --plot DIR``), drawn from its ``dexlang.plan/1`` JSON.

* ``insertion_force.png``: for each compliant move, the insertion simulator's F_x, F_z and
  M_y against depth, phases shaded;
* ``contact_forces.png``: each contact's normal force and the grasp margin against time;
* ``friction_cones.png``: the report's Fig. 8 view at the step of least margin - each contact's
  friction cone seen along its normal, in its contact frame's x-y axes: the outer circle is the
  cone at the finger's maximal normal force (``mu f_max``), the inner circle the cone at the
  current normal force (``mu f_n``), the dashed square the linearised pyramid of sec. 6.1
  (``mu / sqrt(2) f_n``) the optimiser keeps the force in, and the arrow the tangential force.

matplotlib is imported here only, with the non-interactive Agg backend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["write_plots"]


def _normal_and_tangential(contact: dict[str, Any]) -> tuple[float, np.ndarray]:
    force = np.asarray(contact["force"])
    normal = np.asarray(contact["normal"])
    f_n = float(-force @ normal)  # pushing into the object is positive
    tangential = force + f_n * normal
    return f_n, tangential


def _save(fig, plt, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


_PHASE_COLOURS = {
    "chamfer": "tab:orange",
    "one_point": "tab:green",
    "two_point": "tab:red",
    "jammed": "black",
    "wedged": "black",
    "inserted": "tab:blue",
}


def _shade_phases(ax, depth: np.ndarray, phases: list[str]) -> None:
    """Shade the depth ranges of each contact phase (Whitney's phases) behind the curves."""
    start = 0
    for k in range(1, len(phases) + 1):
        if k == len(phases) or phases[k] != phases[start]:
            colour = _PHASE_COLOURS.get(phases[start])
            if colour is not None:
                ax.axvspan(depth[start], depth[k - 1], color=colour, alpha=0.12, lw=0)
                ax.text(
                    0.5 * (depth[start] + depth[k - 1]),
                    0.98,
                    phases[start].replace("_", "-"),
                    transform=ax.get_xaxis_transform(),
                    ha="center",
                    va="top",
                    fontsize=8,
                )
            start = k


def _plot_insertion(plan: dict[str, Any], plt, out: Path) -> Path | None:
    steps = plan["steps"]
    moves = [m for m in plan["moves"] if m["kind"] == "COMPLIANT_MOVE"]
    if not moves:
        return None
    fig, axes = plt.subplots(len(moves), 1, figsize=(8, 4 * len(moves)), squeeze=False)
    for ax, move in zip(axes[:, 0], moves):
        rows = [s["insertion"] for s in steps[move["first_step"] : move["last_step"] + 1] if s["insertion"]]
        if not rows:
            continue
        depth = np.array([r["depth"] for r in rows]) * 1e3
        phases = [s["phase"] for s in steps[move["first_step"] : move["last_step"] + 1] if s["insertion"]]
        _shade_phases(ax, depth, phases)
        ax.plot(depth, [r["fx"] for r in rows], label="F_x [N]")
        ax.plot(depth, [r["fz"] for r in rows], label="F_z [N]")
        ax.plot(depth, np.array([r["my"] for r in rows]) * 10.0, label="M_y [N·m] x 10")
        ax.set_xlabel("insertion depth [mm]")
        ax.set_title(f"move {move['index']} (line {move['line']}): insertion reaction on the peg")
        ax.grid(True, alpha=0.3)
        ax.legend()
    return _save(fig, plt, out / "insertion_force.png")


def _plot_contact_forces(plan: dict[str, Any], plt, out: Path) -> Path:
    steps = plan["steps"]
    t = np.array([s["t"] for s in steps])
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    n = len(steps[0]["contacts"]) if steps else 0
    for k in range(n):
        f_n = [_normal_and_tangential(s["contacts"][k])[0] for s in steps]
        ax1.plot(t, f_n, label=f"{steps[0]['contacts'][k]['finger']} normal force")
    ax1.set_ylabel("normal force [N]")
    ax1.grid(True, alpha=0.3)
    ax1.legend()
    ax2.plot(t, [s["margin"] for s in steps], color="k")
    ax2.axhline(0.0, color="r", lw=0.8)
    ax2.set_ylabel("margin d(lambda) [N]")
    ax2.set_xlabel("t [s]")
    ax2.grid(True, alpha=0.3)
    for move in plan["moves"]:
        for ax in (ax1, ax2):
            ax.axvline(move["t_start"], color="0.7", lw=0.6)
    return _save(fig, plt, out / "contact_forces.png")


def _plot_friction_cones(plan: dict[str, Any], plt, out: Path) -> Path:
    steps = plan["steps"]
    k_step = int(np.argmin([s["margin"] for s in steps]))
    contacts = steps[k_step]["contacts"]
    fig, axes = plt.subplots(1, len(contacts), figsize=(4 * len(contacts), 4), squeeze=False)
    circle = np.linspace(0, 2 * np.pi, 200)
    for ax, c in zip(axes[0], contacts):
        f_n, tangential = _normal_and_tangential(c)
        frame = np.asarray(c["frame"])  # the contact frame: the pyramid's axes are its x and y
        e1, e2 = frame[:, 0], frame[:, 1]
        outer, inner = c["mu"] * c["fmax"], c["mu"] * max(f_n, 0.0)
        half = inner / np.sqrt(2.0)  # the linearised cone of sec. 6.1, mu' = mu / sqrt(2)
        ax.plot(outer * np.cos(circle), outer * np.sin(circle), color="0.3", label="cone at f_max")
        ax.plot(inner * np.cos(circle), inner * np.sin(circle), color="tab:blue", label="cone at f_n")
        ax.plot(
            [-half, half, half, -half, -half],
            [-half, -half, half, half, -half],
            color="tab:blue",
            ls="--",
            lw=0.8,
            label="pyramid at f_n",
        )
        ax.annotate(
            "",
            xy=(tangential @ e1, tangential @ e2),
            xytext=(0, 0),
            arrowprops={"arrowstyle": "->", "color": "tab:red", "lw": 2},
        )
        ax.set_aspect("equal")
        ax.set_title(f"{c['finger']}: f_n = {f_n:.3f} N")
        ax.set_xlabel("tangential [N]")
        ax.grid(True, alpha=0.3)
    axes[0][0].legend(loc="lower left", fontsize=8)
    fig.suptitle(f"friction cones at step {k_step} (t = {steps[k_step]['t']:.3f} s, least margin)")
    return _save(fig, plt, out / "friction_cones.png")


def write_plots(plan: dict[str, Any], out_dir: Path) -> list[Path]:
    """Write the figures of ``plan`` (its JSON form) into ``out_dir``; return their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    if not plan["steps"]:
        return []
    written = [_plot_contact_forces(plan, plt, out_dir), _plot_friction_cones(plan, plt, out_dir)]
    insertion = _plot_insertion(plan, plt, out_dir)
    if insertion is not None:
        written.insert(0, insertion)
    return written

"""Benchmark: the Fig. 8 view (dexlang.runtime.fig8) per step, as the preview follows the timeline.

Run ``python benchmarks/preview/bench_fig8.py [STEPS]``.  Plans programs/peg_in_hole.dex once,
then draws the preview's panel (2 columns, 14 pt, 140 dpi) at STEPS distinct steps (default 60)
two ways: the blitted image the preview uses (the background drawn once, each step's artists on
it) and the full drawing of the figure from scratch at each step; prints the median per step
and the ratio.  The preview refreshes the panel at most 4 times a second while playing
(``_PANEL_PERIOD``), so the image must take well under 250 ms.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

from dexlang.compiler import compile_file
from dexlang.runtime import plan_program
from dexlang.runtime.fig8 import Fig8

__all__ = ["measure", "main"]

PEG = Path(__file__).resolve().parents[2] / "programs" / "peg_in_hole.dex"


def measure(steps: int) -> dict[str, float]:
    """Median seconds per step: ``blitted`` (Fig8.image) and ``full`` (a complete redraw)."""
    plan = plan_program(compile_file(PEG))
    start = time.perf_counter()
    view = Fig8(plan, columns=2, cell=2.6, font=14, dpi=140, cache_size=0)
    build = time.perf_counter() - start
    picks = np.linspace(0, plan.step_count - 1, steps).astype(int)
    blitted, full = [], []
    for step in picks:
        t = time.perf_counter()
        view.image(int(step))
        blitted.append(time.perf_counter() - t)
        t = time.perf_counter()
        view.show(int(step))
        view.canvas.draw()
        full.append(time.perf_counter() - t)
    return {"build": build, "blitted": statistics.median(blitted), "full": statistics.median(full)}


def main() -> None:
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 60
    result = measure(steps)
    print(f"Fig. 8 panel of peg_in_hole.dex, {steps} steps:")
    print(f"  built once (layout, background): {1e3 * result['build']:.0f} ms")
    print(f"  per step, blitted (the preview):  {1e3 * result['blitted']:.1f} ms")
    print(f"  per step, full redraw:            {1e3 * result['full']:.1f} ms")
    print(f"  full / blitted:                   {result['full'] / result['blitted']:.1f}x")


if __name__ == "__main__":
    main()

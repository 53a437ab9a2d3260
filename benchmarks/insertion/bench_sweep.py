"""Benchmark: the report's sec. 7 tolerance sweep, 100 runs x 120 depths (goal: < 10 s).

Run: ``.venv/bin/python benchmarks/insertion/bench_sweep.py [runs] [depths]``
"""

from __future__ import annotations

import sys
import time

import numpy as np

from dexlang.insertion import (
    SEC7_BOX,
    SEC7_H_MOMENT,
    SEC7_REPORT_BOX,
    sec7_compliance,
    sec7_depths,
    sec7_geometry,
    sec7_sweep,
    tolerance_sweep,
)


def main(argv: list[str]) -> int:
    runs = int(argv[1]) if len(argv) > 1 else 100
    n_depths = int(argv[2]) if len(argv) > 2 else 120
    sec7_sweep(runs=8, n_depths=20)  # warm-up (imports, caches)
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        res = sec7_sweep(runs=runs, n_depths=n_depths)
        times.append(time.perf_counter() - t0)
    best = min(times)
    lo, hi = res.box_lo, res.box_hi
    rlo, rhi = SEC7_REPORT_BOX
    print(f"sec. 7 sweep: {runs} runs x {n_depths} depths = {runs * n_depths} samples")
    print(f"time: best {best:.3f} s, median {float(np.median(times)):.3f} s (goal < 10 s)")
    print(f"jammed/wedged runs: {len(res.jammed_runs)}; phases: {res.phase_counts()}")
    for name, j, scale, unit in (("fx", 0, 1e3, "mN"), ("fz", 2, 1e3, "mN"), ("my", 4, 1e6, "mN mm")):
        print(
            f"{name}: [{lo[j] * scale:9.1f}, {hi[j] * scale:9.1f}] {unit}"
            f"   report: [{rlo[j] * scale:9.1f}, {rhi[j] * scale:9.1f}]"
        )
    print(f"force area: {res.vertices().shape[0]} vertices")
    # the report's one-sided area is the half of the box with the tip on the -x side
    g = sec7_geometry()
    half = dict(SEC7_BOX, lateral=(SEC7_BOX["lateral"][0], 0.0))
    t0 = time.perf_counter()
    hres = tolerance_sweep(g, sec7_compliance(), half, runs, sec7_depths(n_depths, g), SEC7_H_MOMENT)
    th = time.perf_counter() - t0
    hlo, hhi = hres.box_lo, hres.box_hi
    print(f"half box x in [-5, 0] mm ({th:.3f} s):")
    for name, j, scale, unit in (("fx", 0, 1e3, "mN"), ("fz", 2, 1e3, "mN"), ("my", 4, 1e6, "mN mm")):
        print(
            f"{name}: [{hlo[j] * scale:9.1f}, {hhi[j] * scale:9.1f}] {unit}"
            f"   report: [{rlo[j] * scale:9.1f}, {rhi[j] * scale:9.1f}]"
        )
    return 0 if best < 10.0 else 1


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))

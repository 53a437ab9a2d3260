"""Time the whole report sec. 7 task: approach, guarded contact, compliant insertion.

Plans ``programs/peg_in_hole.dex`` as written (8-vertex force area) and a variant whose
compliant move has a full 6-D force area (2^6 = 64 vertices: the sec. 7 box plus small ranges
on fy, mx, mz), compile included, and prints the median of several runs.  Goal (issue 5):
under 3 s here.

    .venv/bin/python benchmarks/runtime/bench_peg_task.py
"""

from __future__ import annotations

import re
import statistics
import tempfile
import time
from pathlib import Path

from dexlang.compiler import compile_file
from dexlang.runtime import plan_program

ROOT = Path(__file__).resolve().parents[2]
BOX_64 = (
    "box { fx [0, 550] mN  fy [-50, 50] mN  fz [0, 320] mN  "
    "mx [-1000, 1000] mN*mm  my [-33000, 0] mN*mm  mz [-1000, 1000] mN*mm }"
)


def variant_64(tmp: Path) -> Path:
    text = (ROOT / "programs" / "peg_in_hole.dex").read_text()
    text = re.sub(r"box \{[^}]*\}", BOX_64, text, count=1)
    path = tmp / "peg_in_hole_64.dex"
    path.write_text(text)
    return path


def time_plan(path: Path, repeats: int = 5) -> tuple[float, int]:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        plan = plan_program(compile_file(path))
        times.append(time.perf_counter() - t0)
        if not plan.ok:
            raise SystemExit(plan.error.render())
    return statistics.median(times), len(plan.steps)


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for label, path in (
            ("8-vertex force area", ROOT / "programs" / "peg_in_hole.dex"),
            ("64-vertex force area", variant_64(Path(tmp))),
        ):
            compiled = compile_file(path)
            area = compiled.moves[-1].force.area
            median, steps = time_plan(path)
            print(
                f"sec. 7 task, {label} ({len(area.vertices)} vertices + the step's own wrench): "
                f"{steps} steps planned in {median:.3f} s (median of 5; goal < 3 s)"
            )


if __name__ == "__main__":
    main()

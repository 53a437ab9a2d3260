"""The grasp search on the report's sec. 7 task against a plain loop over the single-plan API.

The task is ``programs/peg_grasp_choice.dex`` with its tripod's three contacts as wide ranges
(each anywhere in a half turn around its finger's plane, 20 mm either side of the peg's centre:
six continuous parameters; the two-finger alternative left out, so that every candidate is a
distinct grasp).  Both sides take the same ``--candidates`` (default 1,000) Sobol' candidates (seed 0):

* the **search** (:func:`dexlang.grasps.search.search`, one process: reach, screen, rolling
  screen, refinement, the top 5 planned in full);
* the **loop**: for each candidate, resolve the program and plan it in full with
  :func:`dexlang.runtime.plan_program` (one hand model reused), keeping the best task margin -
  what a user would write without the grasp planner.

Reported: candidates per second per core (CPU time of this process, which runs everything; the
goal is at least 20), the loop's time and the ratio (goal at least 5x), the candidates each
stage rejected, and both sides' best task margin.  The loop plans every candidate in full
(about 2-3 s each here), so on all 1,000 it runs for most of an hour; ``--loop N`` plans a
seeded random subset of N of the same candidates and extrapolates its CPU time to all of them
(the report says which).

    .venv/bin/python benchmarks/grasps/bench_grasps.py [--candidates 1000] [--loop N]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from dexlang.compiler import compile_file
from dexlang.grasps.evaluate import planned_result
from dexlang.grasps.search import STAGES, search
from dexlang.grasps.space import GraspSpace
from dexlang.kinematics import HandModel
from dexlang.runtime import plan_program

ROOT = Path(__file__).resolve().parents[2]


#: Each contact anywhere in a half turn around its finger's plane, 20 mm either side of the
#: peg's centre: wide enough that some candidates cannot be reached or break a limit.
WIDE = {
    "side([70, 130] deg, [-2, 12] mm)": "side([0, 180] deg, [-20, 20] mm)",
    "side([190, 250] deg, [-2, 12] mm)": "side([120, 300] deg, [-20, 20] mm)",
    "side([310, 370] deg, [-2, 12] mm)": "side([240, 420] deg, [-20, 20] mm)",
}


def task(tmp: Path) -> Path:
    """The sec. 7 task with the tripod's contacts as wide ranges and no alternative grasp."""
    text = (ROOT / "programs" / "peg_grasp_choice.dex").read_text()
    for old, new in WIDE.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp / "peg_tripod_ranges.dex"
    path.write_text(text.replace("grasp best of tripod, pinch", "grasp tripod"))
    return path


def loop(path: Path, candidates: int, subset: int | None) -> tuple[float, float, int, float | None]:
    """The plain loop: (CPU s, wall s, candidates planned, best task margin among them)."""
    program = compile_file(path)
    hand = HandModel.from_def(program.hand, path.parent)
    space = GraspSpace(program)
    chosen = space.sample(candidates, 0)
    if subset is not None and subset < len(chosen):
        pick = np.random.default_rng(1).choice(len(chosen), size=subset, replace=False)
        chosen = [chosen[k] for k in sorted(pick)]
    best = None
    cpu, wall = time.process_time(), time.perf_counter()
    for candidate in chosen:
        plan = plan_program(space.resolve(candidate), hand_model=hand)
        result = planned_result(plan)
        if result.status == "ok" and result.margin is not None and (best is None or result.margin > best):
            best = result.margin
    return time.process_time() - cpu, time.perf_counter() - wall, len(chosen), best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--candidates", type=int, default=1000)
    parser.add_argument("--loop", type=int, default=None, metavar="N", help="plan only N of them in the loop")
    args = parser.parse_args()
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} (2 shared cores)")
    with tempfile.TemporaryDirectory() as tmp:
        path = task(Path(tmp))
        program = compile_file(path)
        cpu, wall = time.process_time(), time.perf_counter()
        result = search(program, candidates=args.candidates, seed=0, top=5)
        cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
        sampled = args.candidates
        evaluated = len(result.candidates)
        best = result.best
        print(
            f"search: {sampled} candidates ({evaluated} evaluated with the refinement's) in {cpu:.1f} s CPU, "
            f"{wall:.1f} s wall: {sampled / cpu:.1f} candidates/s/core (goal >= 20)"
        )
        for stage, (w, c) in result.timings.items():
            print(f"  {stage:<10} {c:7.2f} s CPU {w:7.2f} s wall")
        print("  rejected: " + ", ".join(f"{s} {result.rejections[s]}" for s in STAGES))
        print(f"  rolling screen: {sum(r.rolling is not None for r in result.candidates)} candidates")
        if best is not None:
            print(f"  best: {best.planned.margin:.4g} N ({best.status}) {best.text}")  # type: ignore[union-attr]
        loop_cpu, loop_wall, planned, loop_best = loop(path, args.candidates, args.loop)
        scale = sampled / planned
        label = f"estimated from {planned} of them" if planned < sampled else "all of them"
        print(
            f"loop: {planned} full plans in {loop_cpu:.1f} s CPU, {loop_wall:.1f} s wall "
            f"({loop_cpu / planned:.2f} s CPU each); for {sampled} candidates {loop_cpu * scale:.0f} s CPU "
            f"({label})"
        )
        print(f"  ratio: {loop_cpu * scale / cpu:.1f}x the search's CPU time (goal >= 5x)")
        if loop_best is not None:
            print(f"  the loop's best task margin: {loop_best:.4g} N ({label})")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()

"""Two dexlang trees planning the same program, interleaved: the steadier A/B of a change.

    .venv/bin/python benchmarks/runtime/bench_trees.py --baseline DIR [--factor 10] [--rounds 3]

``DIR`` is another checkout of dexlang (e.g. ``git worktree add --detach DIR REV`` or ``git
archive REV | tar -x -C DIR``).  Each round plans ``programs/peg_in_hole.dex`` with its steps
divided by ``--factor`` (as ``bench_plan_scaling.py``) once in each tree, in fresh processes
one after the other, so that both see the same drift of a shared machine's speed.  Printed per
tree: the least and the median CPU time of the plan (in the process, the second of two plans:
the first imports what planning imports lazily; without compile and hand model) and of
writing its JSON, then the ratio of the least plan times (this tree over
the baseline).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

__all__ = ["main"]

#: The child: plans the variant with the dexlang it imports (PYTHONPATH) and prints its figures.
CHILD = r"""
import json, sys, time
from pathlib import Path
import dexlang, dexlang.compiler, dexlang.kinematics.hand_model, dexlang.plan.writer, dexlang.runtime.executor
program_file, out_file = Path(sys.argv[1]), Path(sys.argv[2])
program = dexlang.compiler.compile_file(program_file)
hand = dexlang.kinematics.hand_model.HandModel.from_def(program.hand, program_file.parent)
dexlang.runtime.executor.plan_program(program, hand_model=hand)  # imports what planning imports lazily
t0 = time.process_time()
plan = dexlang.runtime.executor.plan_program(program, hand_model=hand)
t1 = time.process_time()
with out_file.open("w", encoding="utf-8") as out:
    dexlang.plan.writer.write_plan(plan, out)
t2 = time.process_time()
print(json.dumps({"plan": t1 - t0, "write": t2 - t1, "steps": plan.step_count, "file": dexlang.__file__}))
"""


def run_once(tree: Path, program: Path, out: Path) -> dict:
    """One plan in a fresh process importing dexlang from ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    done = subprocess.run(
        [sys.executable, "-c", CHILD, str(program), str(out)],
        cwd=out.parent,  # not a checkout: the tree on PYTHONPATH is the one imported
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        raise SystemExit(f"planning with {tree} failed:\n{done.stderr}")
    result = json.loads(done.stdout.strip().splitlines()[-1])
    if not Path(result["file"]).resolve().is_relative_to(tree.resolve()):
        raise SystemExit(f"{tree}: the child imported dexlang from {result['file']}")
    return result


def main() -> None:
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_plan_scaling import variant_text

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", type=Path, required=True, help="the other dexlang checkout")
    ap.add_argument("--factor", type=float, default=10.0, help="step sizes divided by this")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    trees = {"baseline": args.baseline, "this tree": ROOT}
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        program = tmp / f"peg_x{args.factor:g}.dex"
        program.write_text(variant_text(args.factor))
        runs: dict[str, list[dict]] = {name: [] for name in trees}
        for _ in range(args.rounds):
            for name, tree in trees.items():
                runs[name].append(run_once(tree, program, tmp / "plan.json"))
    steps = runs["this tree"][0]["steps"]
    print(f"sec. 7 task with steps / {args.factor:g}: {steps} steps, {args.rounds} rounds, CPU s")
    for name, rs in runs.items():
        plan = [r["plan"] for r in rs]
        write = [r["write"] for r in rs]
        print(
            f"  {name:<10} plan least {min(plan):.3f} median {statistics.median(plan):.3f}   "
            f"JSON least {min(write):.3f} median {statistics.median(write):.3f}"
        )
    ratio = min(r["plan"] for r in runs["this tree"]) / min(r["plan"] for r in runs["baseline"])
    print(f"  plan time, this tree / baseline (least of each): {ratio:.3f}")


if __name__ == "__main__":
    main()

"""The whole plan against its kernels: the report's sec. 7 task from 500 to 100,000 steps (issue 15).

    .venv/bin/python benchmarks/runtime/bench_plan_scaling.py [--factors 1 10 100 200] [--repeat 2] [--no-dex-run]

``programs/peg_in_hole.dex`` with every move's step divided by a factor (approach 20 ms,
touch 5 ms, insert 20 ms at factor 1: 513 steps; factor 10: about 5,000; 100: about 50,000;
200: about 100,000).  Each size is planned in a fresh process (so that its peak memory is its
own): compile, hand model, plan, JSON written to a file; ``--repeat`` times, the sizes
interleaved, keeping per size the run of least CPU time (and for ``dex run`` the least wall
time).  Printed per size, in wall time and
in the process's CPU time (on a machine shared with other work the CPU time is the steadier
measure of what the plan costs): steps, the whole-plan time (compile to written JSON, in the
process), the breakdown by stage
(:mod:`stages`: exclusive wall time of compile, hand model, path, kinematics, world, insertion
simulator, forces, record, serialise, and the executor's own work), the process's peak resident
memory and the JSON's size per step; then the marginal cost per step between consecutive sizes
(goals: <= 0.3 ms, and flat within 20 % from the smallest to the largest size).

Beside them, in the same run, the kernels' own per-step figures on this task's grasp
(``benchmarks/kinematics``: one batched RK4 step with pre-sampled poses; ``benchmarks/forces``:
``solve_steps`` per step over a 1,000-step batch, with this task's force-area vertex count and
with 64), timed before the sizes are planned and after, and the ratio of the largest marginal
cost to their sum against each (goal <= 1.3x).  Last, the
whole-process time of ``dex run FILE --json OUT`` on the issue's variants (factors 1, 4 and 20:
steps of 20 / 5 ms, 5 / 1.25 ms, 1 / 0.25 ms) and on the variant with about the issue's
largest step count (factor 16.25: 8,309 steps; goal: under 3 s), see :data:`DEX_RUN_VARIANTS`.
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import json
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[2]
PROGRAM = ROOT / "programs" / "peg_in_hole.dex"
#: The program's step sizes (ms) at factor 1, by the text that sets them.
STEPS_MS = {"over 2 s quintic step 20 ms": 20.0, "linear step 5 ms": 5.0, "over 3 s linear step 20 ms": 20.0}
STAGE_ORDER = (
    "compile", "hand model", "path", "kinematics", "world", "simulator", "forces", "record", "serialise",
)  # fmt: skip

__all__ = ["variant_text", "main"]


def variant_text(factor: float) -> str:
    """``peg_in_hole.dex`` with every step size divided by ``factor``."""
    text = PROGRAM.read_text()
    for phrase, ms in STEPS_MS.items():
        if phrase not in text:
            raise SystemExit(f"{PROGRAM} no longer says '{phrase}': update STEPS_MS")
        text = text.replace(phrase, re.sub(r"step [0-9.]+ ms", f"step {ms / factor:g} ms", phrase))
    return text


def _load(path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(path.stem, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(path.parent))
    spec.loader.exec_module(module)
    return module


# ----------------------------------------------------------------------------- one size (child)
def child(program_file: Path, out_file: Path) -> None:
    """Plan one variant in this process and print its figures as one JSON line."""
    sys.path.insert(0, str(Path(__file__).parent))
    from stages import StageClock

    import dexlang.compiler
    import dexlang.kinematics.hand_model
    import dexlang.plan.writer
    import dexlang.runtime.executor

    clock = StageClock()
    with clock.installed():
        t0, c0 = time.perf_counter(), time.process_time()
        program = dexlang.compiler.compile_file(program_file)
        hand = dexlang.kinematics.hand_model.HandModel.from_def(program.hand, program_file.parent)
        plan = dexlang.runtime.executor.plan_program(program, hand_model=hand)
        with out_file.open("w", encoding="utf-8") as out:
            dexlang.plan.writer.write_plan(plan, out)
        whole, whole_cpu = time.perf_counter() - t0, time.process_time() - c0
    steps = plan.step_count
    vertices = 0
    if plan.blocks:
        # the compliant move's force area: its box corners plus the step's own wrench
        from dexlang.runtime.evaluation import area_corners

        move = plan.moves[-1]
        if move.force_area is not None:
            import numpy as np

            lo, hi = (np.array(move.force_area[k])[None] for k in ("lo", "hi"))
            vertices = area_corners(lo, hi).shape[1]
    print(
        json.dumps(
            {
                "steps": steps,
                "status": plan.status,
                "whole": whole,
                "whole_cpu": whole_cpu,
                "stages": clock.seconds,
                "stages_cpu": clock.cpu_seconds,
                "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                "json_bytes": out_file.stat().st_size,
                "vertices": vertices,
            }
        )
    )


def run_size(factor: float, tmp: Path) -> dict:
    program = tmp / f"peg_x{factor:g}.dex"
    program.write_text(variant_text(factor))
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, __file__, "--child", str(program), str(tmp / f"plan_x{factor:g}.json")],
        capture_output=True,
        text=True,
        check=False,
    )
    process = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"factor {factor:g} failed:\n{done.stderr}")
    result = json.loads(done.stdout.strip().splitlines()[-1])
    result["process"] = process
    result["factor"] = factor
    (tmp / f"plan_x{factor:g}.json").unlink()
    return result


# ----------------------------------------------------------------------------- kernels
def kernels() -> dict[str, dict[str, float]]:
    """The kernels' per-step figures (ms, per clock) on this task's grasp, from their own
    benchmarks: medians of repeated runs; the robust LP with 8 and with 64 vertices."""
    kin = _load(ROOT / "benchmarks" / "kinematics" / "bench_kinematics.py")
    lp = _load(ROOT / "benchmarks" / "forces" / "bench_robust_lp.py")
    out = {}
    for clock, timer in (("wall", time.perf_counter), ("cpu", time.process_time)):
        out[clock] = {
            "rk4": kin.batched_step_us(PROGRAM, repeat=7, timer=timer) * 1e-3,
            "lp_8": lp.solve_steps_ms_per_step(1000, 8, repeats=5, timer=timer),
            "lp_64": lp.solve_steps_ms_per_step(1000, 64, repeats=5, timer=timer),
        }
    return out


def dex_run_seconds(factor: float, tmp: Path) -> tuple[int, float]:
    """Whole-process wall time of ``dex run`` (``python -m dexlang run FILE --json OUT``)."""
    program = tmp / f"peg_run_x{factor:g}.dex"
    program.write_text(variant_text(factor))
    out = tmp / "run.json"
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "dexlang", "run", str(program), "--json", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    seconds = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"dex run failed on factor {factor:g}:\n{done.stderr}")
    steps = len(json.loads(out.read_text())["steps"])
    return steps, seconds


#: The ``dex run`` variants: the issue's three step sizes (20 / 5, 5 / 1.25 and 1 / 0.25 ms),
#: and the factor that gives the issue's largest variant's step count (8,327 steps when the
#: issue was written; the same step sizes give 10,225 with today's program and code, as they
#: did at 0bf9f75, before this benchmark).
DEX_RUN_VARIANTS = (
    (1, ""),
    (4, ""),
    (16.25, "(about the issue's 8,327 steps: goal < 3 s)"),
    (20, "(the issue's step sizes 1 / 0.25 ms)"),
)


# ----------------------------------------------------------------------------- report
#: The two clocks: wall time (what a user waits) and the process's CPU time (what the work
#: costs, robust against the other processes of a shared machine).
CLOCKS = {"wall": ("whole", "stages"), "cpu": ("whole_cpu", "stages_cpu")}


def print_sizes(results: list[dict], clock: str) -> None:
    whole_key, stages_key = CLOCKS[clock]
    head = f"{'steps':>8} {'whole':>8} " + " ".join(f"{s[:9]:>9}" for s in STAGE_ORDER) + f" {'executor':>9}"
    if clock == "wall":
        head += f" {'process':>8} {'peak MB':>8} {'JSON B/step':>11}"
    print(f"\n{clock} time (s): compile to written JSON, in the process, by stage")
    print(head)
    for r in results:
        st = r[stages_key]
        rest = r[whole_key] - sum(st.get(s, 0.0) for s in STAGE_ORDER)
        line = (
            f"{r['steps']:>8} {r[whole_key]:>8.2f} "
            + " ".join(f"{st.get(s, 0.0):>9.3f}" for s in STAGE_ORDER)
            + f" {rest:>9.3f}"
        )
        if clock == "wall":
            line += f" {r['process']:>8.2f} {r['peak_rss_mb']:>8.0f} {r['json_bytes'] / r['steps']:>11.0f}"
        print(line)


def print_marginals(results: list[dict], clock: str) -> list[float]:
    whole_key, stages_key = CLOCKS[clock]
    print(f"\nmarginal cost per step between consecutive sizes ({clock} ms; whole plan, then by stage)")
    print(f"{'steps':>17} {'whole':>7} " + " ".join(f"{s[:9]:>9}" for s in STAGE_ORDER) + f" {'executor':>9}")
    marginals = []
    for a, b in itertools.pairwise(results):
        dn = b["steps"] - a["steps"]
        whole = (b[whole_key] - a[whole_key]) / dn * 1e3
        marginals.append(whole)
        per = [(b[stages_key].get(s, 0.0) - a[stages_key].get(s, 0.0)) / dn * 1e3 for s in STAGE_ORDER]
        print(
            f"{a['steps']:>7} -> {b['steps']:>6} {whole:>7.3f} "
            + " ".join(f"{p:>9.4f}" for p in per)
            + f" {whole - sum(per):>9.4f}"
        )
    return marginals


def print_verdict(
    results: list[dict], marginals: dict[str, list[float]], timed: dict[str, dict[str, dict[str, float]]]
) -> None:
    """The marginal costs against the kernels, timed before the sizes were planned and after
    (``timed``: moment -> clock -> kernel -> ms): the VM's speed drifts over the minutes the
    sizes take, and the two ratios show by how much."""
    print()
    vertices = results[-1]["vertices"]
    lp = "lp_8" if vertices <= 8 else "lp_64"
    for clock, values in marginals.items():
        sums = {moment: kernel[clock]["rk4"] + kernel[clock][lp] for moment, kernel in timed.items()}
        for moment, kernel in timed.items():
            k = kernel[clock]
            print(
                f"kernels per step ({clock}, {moment}): RK4 step {k['rk4']:.3f} ms + robust LP "
                f"solve_steps {k[lp]:.3f} ms ({vertices} vertices + the actual wrench; "
                f"{k['lp_64']:.3f} ms with 64) = {sums[moment]:.3f} ms"
            )
        if not values:
            continue
        ratios = [f"{max(values) / kern:.2f}x {moment}" for moment, kern in sums.items()]
        spread = max(values) / min(values) - 1.0 if min(values) > 0 else float("nan")
        print(
            f"  marginal per step: {min(values):.3f} .. {max(values):.3f} ms (goal <= 0.3 ms), "
            f"spread {100 * spread:.0f} % (goal <= 20 %), whole/kernels {', '.join(ratios)} (goal <= 1.3x)"
        )


def machine_speed() -> float:
    """Seconds of CPU time for ten million additions in a pure-Python loop: this machine's speed
    at the moment, printed before and after the benchmark so that a run in a slow phase shows
    as one (on the project's 2-core VM it took 0.29 to 0.47 s within one minute)."""
    start = time.process_time()
    total = 0
    for i in range(10_000_000):
        total += i
    return time.process_time() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--factors", type=float, nargs="+", default=[1, 10, 100, 200])
    ap.add_argument("--repeat", type=int, default=2, help="plans per size (the least CPU time is kept)")
    ap.add_argument("--no-dex-run", action="store_true", help="skip the dex run whole-process timings")
    ap.add_argument("--child", nargs=2, metavar=("PROGRAM", "OUT"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(Path(args.child[0]), Path(args.child[1]))
        return
    print(f"machine speed before: {machine_speed():.2f} s for 10 million Python additions")
    timed = {"before the sizes": kernels()}
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        # each size planned --repeat times, the sizes interleaved; per size the run of least CPU
        # time (the VM's speed drifts over minutes: interleaving spreads the drift over all sizes)
        rounds = [[run_size(f, tmp) for f in args.factors] for _ in range(args.repeat)]
        results = [min(runs, key=lambda r: r["whole_cpu"]) for runs in zip(*rounds, strict=True)]
        print("sec. 7 task (programs/peg_in_hole.dex) with its steps refined, one process per size")
        marginals = {}
        for clock in CLOCKS:
            print_sizes(results, clock)
            marginals[clock] = print_marginals(results, clock)
        timed["after"] = kernels()
        print_verdict(results, marginals, timed)
        if not args.no_dex_run:
            print("\nwhole process: python -m dexlang run FILE --json OUT")
            for factor, note in DEX_RUN_VARIANTS:
                runs = [dex_run_seconds(factor, tmp) for _ in range(args.repeat)]
                steps, seconds = runs[0][0], min(r[1] for r in runs)
                print(f"  steps / {factor:<5g} {steps:>7} steps {seconds:>7.2f} s  {note}".rstrip())
    print(f"machine speed after: {machine_speed():.2f} s for 10 million Python additions")


if __name__ == "__main__":
    main()

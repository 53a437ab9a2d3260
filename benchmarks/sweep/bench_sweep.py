"""Benchmark ``dex sweep`` (issue 12): the engine on 1 and 2 workers against a plain loop.

1. 200 points of ``programs/peg_in_hole.dex`` over (err_x, err_phi), a 20 x 10 grid of
   -5..5 mm x -7..7 deg, planned (a) in a plain in-process loop over the planning API
   (compile with the point's values, ``plan_program`` with one prebuilt hand model,
   ``to_json``), (b) by the engine on an embedded LocalCluster of 1 worker, (c) of 2 workers,
   rows written to a JSON Lines journal.  Prints the speed-up from 1 to 2 workers (goal >=
   1.7x on 2 cores) and the engine's overhead against the loop (goal <= 10 %), both on the
   sweep's time and with the cluster's start included.
2. The reuse of each worker's prepared program: a point with the cached parsed modules and
   hand model against one that parses, checks and builds the hand model anew.
3. Chunking: a fast program (tests/sweep/programs/quick_insert.dex, ~25 ms a point) on 2
   workers with one point per Dask task against the engine's chunks, and Dask's own cost per
   task (a task that does nothing).

    .venv/bin/python benchmarks/sweep/bench_sweep.py [--points-x 20] [--points-phi 10]
"""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from dexlang.dimensions import ANGLE, LENGTH
from dexlang.kinematics import HandModel
from dexlang.plan import plan_to_json
from dexlang.runtime import plan_program
from dexlang.sweep.bundle import Prepared, make_bundle
from dexlang.sweep.engine import ChunkSizer, Engine
from dexlang.sweep.point import PointResult, SweepJob
from dexlang.sweep.results import ResultFile, schema
from dexlang.sweep.space import grid, parse_range

ROOT = Path(__file__).resolve().parents[2]
PEG = ROOT / "programs" / "peg_in_hole.dex"
QUICK = ROOT / "tests" / "sweep" / "programs" / "quick_insert.dex"


def make_job(path: Path, names: tuple[str, ...], dims: tuple[Any, ...]) -> tuple[Prepared, SweepJob]:
    program = Prepared(path)
    return program, SweepJob(make_bundle(path, program), "lp", names, dims)


def plain_loop(program: Prepared, job: SweepJob, points: np.ndarray) -> float:
    """The loop a user would write: compile with the values, plan with one hand model."""
    hand = None
    start = time.perf_counter()
    for point in points:
        compiled = program.compile(job.values(tuple(point)))
        hand = hand or HandModel.from_def(compiled.hand, Path(compiled.file).parent)
        plan_to_json(plan_program(compiled, "lp", hand_model=hand))
    return time.perf_counter() - start


def engine_sweep(
    job: SweepJob, points: np.ndarray, workers: int, out: Path, sizer: ChunkSizer | None = None
) -> tuple[float, float]:
    """(time of the sweep, time including the cluster's start) on an embedded LocalCluster."""
    results = ResultFile(out, schema([(n, False) for n in job.names]))
    results.open(resume=False)
    done: list[int] = []
    planning = [0.0]

    def sink(chunk: list[PointResult]) -> None:
        results.append([r.row for r in chunk])
        done.extend(r.row["point"] for r in chunk)
        planning[0] += sum(r.row["wall_time"] for r in chunk)

    t0 = time.perf_counter()
    with Engine(workers=workers, dashboard="127.0.0.1:0") as engine:
        t1 = time.perf_counter()
        engine.run(job, points, np.arange(len(points)), sink, sizer)
        t2 = time.perf_counter()
    results.close(complete=True)
    assert sorted(done) == list(range(len(points))), "every point exactly once"
    print(f"  ({workers} worker(s): the points' own planning took {planning[0]:.1f} s of worker time)")
    return t2 - t1, time.perf_counter() - t0


def reuse(
    program_path: Path, job: SweepJob, point: tuple[float, ...], repeats: int = 5
) -> tuple[float, float]:
    """(ms per point with the prepared program reused, ms to prepare it anew)."""
    warm = Prepared(program_path)
    compiled = warm.compile(job.values(point))
    warm.hand_model(compiled)
    t0 = time.perf_counter()
    for _ in range(repeats):
        warm.hand_model(warm.compile(job.values(point)))
    t1 = time.perf_counter()
    for _ in range(repeats):
        cold = Prepared(program_path)
        cold.hand_model(cold.compile(job.values(point)))
    t2 = time.perf_counter()
    return 1e3 * (t1 - t0) / repeats, 1e3 * (t2 - t1) / repeats


def dask_task_cost(n: int = 400) -> float:
    """ms per task of Dask for a task that does nothing (submit to result), 2 workers."""
    from distributed import Client, LocalCluster, wait

    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            host="127.0.0.1",
            dashboard_address=":0",
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as client,
    ):
        client.gather(client.map(abs, range(-20, 0)))
        t0 = time.perf_counter()
        futures = client.map(abs, range(n), pure=False)
        wait(futures)
        client.gather(futures)
        return 1e3 * (time.perf_counter() - t0) / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points-x", type=int, default=20)
    parser.add_argument("--points-phi", type=int, default=10)
    args = parser.parse_args()
    ranges = [
        parse_range(f"err_x=-5mm..5mm:{args.points_x}"),
        parse_range(f"err_phi=-7deg..7deg:{args.points_phi}"),
    ]
    points = np.array(grid(ranges))
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        path = PEG
        program, job = make_job(path, ("err_x", "err_phi"), (LENGTH, ANGLE))
        print(
            f"{len(points)} points of {path.name}; bundle {job.bundle.size} bytes, hash {job.bundle.digest[:12]}"
        )
        load = os.getloadavg()[0]
        print(f"load average at the start: {load:.2f} on {os.cpu_count()} cores (others' work skews timings)")
        loop = plain_loop(program, job, points)
        print(f"plain in-process loop     : {loop:7.1f} s ({1e3 * loop / len(points):.0f} ms a point)")
        one, one_all = engine_sweep(job, points, 1, tmp / "one.jsonl")
        print(f"engine, 1 worker          : {one:7.1f} s ({one_all:.1f} s with the cluster's start)")
        two, two_all = engine_sweep(job, points, 2, tmp / "two.jsonl")
        print(f"engine, 2 workers         : {two:7.1f} s ({two_all:.1f} s with the cluster's start)")
        print(
            f"speed-up 1 -> 2 workers   : {one / two:.2f}x ({one_all / two_all:.2f}x with starts; goal >= 1.7x)\n"
            f"engine overhead (1 worker): {100 * (one / loop - 1):+.1f} % "
            f"({100 * (one_all / loop - 1):+.1f} % with the start; goal <= 10 %)"
        )
        warm, cold = reuse(path, job, tuple(points[0]))
        print(
            f"prepared program reused   : {warm:.1f} ms a point to set values and compile, against {cold:.1f} ms"
        )
        print(
            f"                            to parse, check and build the hand anew ({cold - warm:.1f} ms saved)"
        )
        _, quick_job = make_job(QUICK, ("err_x", "err_phi"), (LENGTH, ANGLE))
        quick = np.array(grid([parse_range("err_x=-5mm..5mm:20"), parse_range("err_phi=-3deg..3deg:20")]))
        single, _ = engine_sweep(quick_job, quick, 2, tmp / "q1.jsonl", ChunkSizer(seconds=0.0))
        chunked, _ = engine_sweep(quick_job, quick, 2, tmp / "q2.jsonl")
        per_task = dask_task_cost()
        print(
            f"{len(quick)} fast points ({QUICK.name}), 2 workers: {single:.2f} s one point a task, "
            f"{chunked:.2f} s in chunks ({100 * (single / chunked - 1):+.0f} %); "
            f"Dask's own cost {per_task:.2f} ms a task"
        )
        print(f"load average at the end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()

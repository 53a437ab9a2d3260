"""``dex sweep`` on real Dask clusters (loopback only): an embedded LocalCluster, a scheduler
and workers started as separate processes, a worker killed mid-sweep, Ctrl-C and --resume.

Every row is checked against the same point planned in this process through the public
planning API (``compile_source`` + ``plan_program``), reduced here from the plan JSON."""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest
from sweep_testlib import QUICK, dex, dex_popen, expected_plan, journal_rows, wait_for_rows

pytestmark = pytest.mark.slow


def _expected_row(plan: dict[str, Any]) -> dict[str, Any]:
    """The row of a plan, read from its JSON here (independently of dexlang.sweep.point)."""
    steps = plan["steps"]
    out: dict[str, Any] = {"status": plan["status"], "error": (plan["error"] or {}).get("message")}
    if steps:
        k = int(np.argmin([s["margin"] for s in steps]))
        out.update(
            least_margin=steps[k]["margin"],
            binding_step=k,
            binding_move=plan["moves"][steps[k]["move"]]["index"],
            binding_finger=steps[k]["binding"]["finger"],
            binding_constraint=steps[k]["binding"]["row_name"],
        )
        limits = np.array(plan["hand"]["torque_limits"])  # finger, joint, (lo, hi)
        taus = np.array(
            [[t if t is not None else [0.0] * limits.shape[1] for t in s["joint_torques"]] for s in steps]
        )
        bound = np.where(taus >= 0, limits[None, :, :, 1], -limits[None, :, :, 0])
        out["torque_ratio"] = float(np.max(np.abs(taus) / bound))
    else:
        out.update(
            dict.fromkeys(
                [
                    "least_margin",
                    "binding_step",
                    "binding_move",
                    "binding_finger",
                    "binding_constraint",
                    "torque_ratio",
                ]
            )
        )
    events = [e for m in plan["moves"] for e in m["events"] if e["kind"] in ("jam", "wedge", "inserted")]
    stuck = [e for e in events if e["kind"] != "inserted"]
    event = stuck[0] if stuck else events[-1] if events else {}
    out.update(
        insertion=event.get("kind"), insertion_phase=event.get("phase"), insertion_depth=event.get("depth")
    )
    return out


def _check_rows(rows: list[dict[str, Any]], **consts: str) -> None:
    for row in rows:
        want = _expected_row(expected_plan(row["err_x"], row["err_phi"], **consts))
        got = {k: row[k] for k in want}
        assert got == want, (row["err_x"], row["err_phi"])
        assert row["wall_time"] > 0


def _grid(n_x: int, n_phi: int) -> set[tuple[float, float]]:
    xs = np.linspace(-0.005, 0.005, n_x)
    phis = np.linspace(-np.deg2rad(7), np.deg2rad(7), n_phi)
    return {(round(x, 12), round(p, 12)) for x in xs for p in phis}


def _points(rows: list[dict[str, Any]]) -> set[tuple[float, float]]:
    return {(round(r["err_x"], 12), round(r["err_phi"], 12)) for r in rows}


def test_embedded_cluster_rows_match_in_process_plans(tmp_path: Path) -> None:
    out = tmp_path / "s.jsonl"
    result = dex(
        "sweep",
        str(QUICK),
        "--param",
        "err_x=-8mm..5mm:14",
        "--param",
        "err_phi=-4deg..4deg:15",
        "--out",
        str(out),
        "--workers",
        "2",
        "--dashboard",
        "127.0.0.1:0",
    )
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""  # no progress bar when standard error is not a terminal
    first = result.stdout.splitlines()[0]
    assert first.startswith(
        f"dex sweep: 210 of 210 points of {QUICK} on 2 worker thread(s), dashboard http://127.0.0.1:"
    )
    rows = journal_rows(out)
    assert sorted(r["point"] for r in rows) == list(range(210))
    xs = np.linspace(-0.008, 0.005, 14)
    phis = np.linspace(-np.deg2rad(4), np.deg2rad(4), 15)
    by_point = {r["point"]: r for r in rows}
    for k, (x, p) in enumerate((x, p) for x in xs for p in phis):  # the grid, err_x slowest
        assert by_point[k]["err_x"] == pytest.approx(x, abs=1e-15)
        assert by_point[k]["err_phi"] == pytest.approx(p, abs=1e-15)
    assert {r["status"] for r in rows} == {"ok", "infeasible", "failed"}
    assert {r["insertion"] for r in rows} == {"inserted", "wedge", None}
    _check_rows(rows)
    failed = [r for r in rows if r["status"] == "failed"]
    assert {r["error"] for r in failed} == {"the peg misses the chamfer and lands on the block's top face"}
    assert "failed: 43 x the peg misses the chamfer and lands on the block's top face" in result.stdout


def test_scheduler_and_worker_processes_with_samples(tmp_path: Path, dask_cluster: str) -> None:
    from scipy.stats import qmc

    from dexlang.preview.cli import plan_file_for_preview

    out, plans = tmp_path / "s.parquet", tmp_path / "plans"
    result = dex(
        "sweep",
        str(QUICK),
        "--param",
        "err_x=-5mm..5mm",
        "--param",
        "err_phi=-7deg..7deg",
        "--samples",
        "16",
        "--seed",
        "3",
        "--set",
        "hole_mu=0.6",
        "--scheduler",
        dask_cluster,
        "--out",
        str(out),
        "--keep-plans",
        str(plans),
        "--plot",
        str(tmp_path / "figs"),
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f"dex sweep: 16 of 16 points of {QUICK} on 2 worker thread(s)")
    assert not out.with_name("s.parquet.journal.jsonl").exists()
    rows = pq.read_table(out).to_pylist()
    assert [r["point"] for r in rows] == list(range(16))
    unit = qmc.Sobol(d=2, scramble=True, rng=3).random(16)
    want = qmc.scale(unit, [-0.005, -np.deg2rad(7)], [0.005, np.deg2rad(7)])
    assert np.array([[r["err_x"], r["err_phi"]] for r in rows]) == pytest.approx(want, abs=1e-15)
    assert {r["hole_mu"] for r in rows} == {0.6}
    _check_rows(rows, hole_mu="0.6")
    for row in rows:
        plan = json.loads((plans / f"point-{row['point']:06d}.json").read_text())
        assert plan["format"] == "dexlang.plan/1"
        assert plan["program"] == str(QUICK)
        assert _expected_row(plan)["least_margin"] == row["least_margin"]
    kept = plans / "point-000000.json"  # a kept point opens in dex preview
    shown, program, _ = plan_file_for_preview(kept)
    assert Path(program.file).resolve() == QUICK.resolve()
    assert shown.step_count == len(json.loads(kept.read_text())["steps"])
    assert (tmp_path / "figs" / "margin_map.png").stat().st_size > 10_000


def test_killed_worker_loses_and_duplicates_no_point(tmp_path: Path, dask_cluster: str) -> None:
    from distributed import Client

    out = tmp_path / "s.jsonl"
    sweep = dex_popen(
        "sweep",
        str(QUICK),
        "--param",
        "err_x=-5mm..5mm:20",
        "--param",
        "err_phi=-7deg..7deg:12",
        "--set",
        "hole_mu=0.15",  # no wedges: every point takes a few steps
        "--scheduler",
        dask_cluster,
        "--out",
        str(out),
    )
    with Client(dask_cluster, timeout=30) as client:
        wait_for_rows(out, 20, sweep)
        deadline = time.monotonic() + 30
        busy: list[str] = []
        while not busy and time.monotonic() < deadline:  # a worker in the middle of a chunk
            busy = [w for w, keys in client.processing().items() if any("dex-sweep" in str(k) for k in keys)]
            time.sleep(0.01)
        assert busy, "no worker was planning a chunk"
        pid = client.run(os.getpid, workers=busy[:1])[busy[0]]
        before = len(journal_rows(out))
        os.kill(pid, signal.SIGKILL)
        stdout, stderr = sweep.communicate(timeout=120)
        assert sweep.returncode == 0, stderr
        client.wait_for_workers(2, timeout=60)  # the nanny started a new worker process
        assert pid not in client.run(os.getpid).values()
    rows = journal_rows(out)
    assert before < 240, "the sweep was over before the worker was killed"
    assert sorted(r["point"] for r in rows) == list(range(240))  # every point exactly once
    assert _points(rows) == _grid(20, 12)
    assert {r["status"] for r in rows} <= {"ok", "infeasible", "failed"}
    _check_rows(rows[::12], hole_mu="0.15")
    assert "240 points in" in stdout


def test_ctrl_c_leaves_a_readable_file_and_resume_completes_it_with_a_progress_bar(tmp_path: Path) -> None:
    """Ctrl-C (SIGINT) in the middle; then --resume on a terminal, which shows the bar."""
    import pexpect

    out = tmp_path / "s.parquet"
    journal = tmp_path / "s.parquet.journal.jsonl"
    args = (
        "sweep",
        str(QUICK),
        "--param",
        "err_x=-5mm..5mm:12",
        "--param",
        "err_phi=-7deg..7deg:12",
        "--set",
        "hole_mu=0.15",
        "--out",
        str(out),
        "--workers",
        "2",
        "--dashboard",
        "127.0.0.1:0",
    )
    sweep = dex_popen(*args)
    wait_for_rows(journal, 30, sweep)
    sweep.send_signal(signal.SIGINT)
    _, stderr = sweep.communicate(timeout=60)
    assert sweep.returncode == 130
    part = pq.read_table(out).to_pylist()
    done = len(part)
    assert 30 <= done < 144
    assert stderr.splitlines()[-1] == (
        f"interrupted: {done} of 144 points planned; {out} holds every finished point, --resume completes it"
    )
    assert len({r["point"] for r in part}) == done
    assert journal.exists()
    terminal = pexpect.spawn(
        sys.executable,
        ["-m", "dexlang", *args, "--resume"],
        encoding="utf-8",
        timeout=90,
        dimensions=(24, 120),
    )
    terminal.expect(f"dex sweep: {144 - done} of 144 points")
    # the bar, on standard error (its colours between the words)
    terminal.expect(rf"sweeping [^\r\n]* (\x1b\[[0-9;]*m)?{144 - done}/{144 - done}(\x1b\[[0-9;]*m)? points")
    terminal.expect(pexpect.EOF)
    terminal.close()
    assert terminal.exitstatus == 0
    rows = pq.read_table(out).to_pylist()
    assert [r["point"] for r in rows] == list(range(144))
    assert _points(rows) == _grid(12, 12)
    by_point = {r["point"]: r for r in rows}
    assert all(by_point[r["point"]] == r for r in part)  # the rows before Ctrl-C are kept as they were
    assert not journal.exists()
    _check_rows(rows[::16], hole_mu="0.15")
    done_again = dex(*args, "--resume")
    assert done_again.returncode == 0
    assert done_again.stdout.startswith(f"dex sweep: all 144 points are in {out} already")


def test_a_chunk_whose_worker_dies_is_planned_again_point_by_point() -> None:
    """With ``allowed-failures`` 0 a killed worker fails its chunk at once (KilledWorker): the
    engine sends the chunk's points again one per task, and every point is planned once."""
    import threading

    import dask
    from distributed import Client, LocalCluster

    from dexlang.dimensions import ANGLE, DIMENSIONLESS, LENGTH
    from dexlang.semantics.units import Quantity
    from dexlang.sweep.bundle import Prepared, make_bundle
    from dexlang.sweep.engine import Engine
    from dexlang.sweep.point import PointResult, SweepJob
    from dexlang.sweep.space import grid, parse_range

    fixed = (("hole_mu", Quantity(0.15, DIMENSIONLESS)),)
    job = SweepJob(make_bundle(QUICK, Prepared(QUICK)), "lp", ("err_x", "err_phi"), (LENGTH, ANGLE), fixed)
    points = np.array(grid([parse_range("err_x=-5mm..5mm:12"), parse_range("err_phi=-3deg..3deg:12")]))
    sizes: list[int] = []
    rows: list[dict[str, Any]] = []
    lock = threading.Lock()

    def sink(chunk: list[PointResult]) -> None:
        with lock:
            sizes.append(len(chunk))
            rows.extend(r.row for r in chunk)

    with (
        dask.config.set({"distributed.scheduler.allowed-failures": 0}),
        LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=":0") as cluster,
        Client(cluster) as client,
    ):
        engine = Engine(scheduler=cluster.scheduler_address)

        def sweep() -> None:
            with engine:
                engine.run(job, points, np.arange(len(points)), sink)

        thread = threading.Thread(target=sweep)
        thread.start()
        deadline = time.monotonic() + 60
        while len(rows) < 20 and time.monotonic() < deadline:
            time.sleep(0.02)
        busy: list[str] = []
        while not busy and time.monotonic() < deadline:
            busy = [w for w, keys in client.processing().items() if keys]
            time.sleep(0.01)
        with lock:
            before = len(sizes)
        os.kill(client.run(os.getpid, workers=busy[:1])[busy[0]], signal.SIGKILL)
        thread.join(timeout=120)
        assert not thread.is_alive()
    assert sorted(r["point"] for r in rows) == list(range(len(points)))
    assert {r["status"] for r in rows} <= {"ok", "infeasible", "failed"}
    # the lost chunks' points, one a task (a sweep without a loss has at most 4 single-point
    # chunks after its first ones: the last, spread over twice the threads)
    assert sizes[before:].count(1) >= 10

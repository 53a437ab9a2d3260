"""Benchmark of the force core: the robust LP against scipy.optimize.linprog, and the report's planners.

Run:  .venv/bin/python benchmarks/forces/bench_robust_lp.py [--steps 1000] [--repeats 5]

Problem: the sec. 7 peg grasp (3 PF contacts, Karlsruhe-finger Jacobians, torque limits) with
the 64-vertex force area (non-degenerate extra ranges), over a plan whose object orientation
and first contact angle vary from step to step (so every step has its own G, N, D, H).

Compared, in the same run:
* ``linprog``: scipy.optimize.linprog (HiGHS), once per step, on the *stacked* robust problem
  (one row per constraint and vertex: R x 64 rows, ndim + 1 variables);
* ``ours LP``: the vertex collapse (one worst-case right-hand side per row) + the batched dual
  simplex, from the same H, N, G* (the same normalised problem);
* ``ours solve_steps``: the whole public pipeline from StepGeometry to ForceResult objects.
The optimum t of every step is compared with linprog's (must agree to 1e-6).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from dexlang.forces import solve_step, solve_steps
from dexlang.forces.batch import prepare
from dexlang.forces.examples import peg_force_area, peg_grasp
from dexlang.forces.force_area import robust_system
from dexlang.forces.methods.adaptive import adaptive_system, area_coordinates
from dexlang.forces.robust_lp import linprog_stacked, solve_maxmin


def plan(steps: int):
    geoms, specs = [], None
    for k in range(steps):
        ang = 0.3 * np.sin(k / 100)
        rot = np.array([[np.cos(ang), 0, np.sin(ang)], [0, 1, 0], [-np.sin(ang), 0, np.cos(ang)]])
        g, specs = peg_grasp(
            mu=0.5,
            f_max=15.0,
            object_rotation=rot,
            torque_limit=2.0,
            angles_deg=(90 + 5 * np.sin(k / 50), 210, 330),
        )
        geoms.append(g)
    return geoms, specs


def timed(fn, repeats: int, timer=time.perf_counter) -> tuple[float, object]:
    ts, out = [], None
    for _ in range(repeats):
        t0 = timer()
        out = fn()
        ts.append(timer() - t0)
    return statistics.median(ts), out


def ours_lp(batch):
    sys = robust_system(
        batch.h, batch.gvec, batch.n, batch.g_star, batch.vertices, metric=batch.layout.metric
    )
    return solve_maxmin(sys.a, np.where(sys.finite, sys.b, -np.inf))


def solve_steps_ms_per_step(
    steps: int = 1000, vertices: int = 64, repeats: int = 5, timer=time.perf_counter
) -> float:
    """Median time per step (ms) of the public pipeline ``solve_steps`` over a ``steps``-step
    batch with the sec. 7 force area of ``vertices`` (8 or 64) vertices and the actual wrench."""
    verts = peg_force_area(vertices, extra=vertices == 64)
    geoms, specs = plan(steps)
    actual = np.tile(verts.mean(axis=0), (steps, 1))
    seconds, _ = timed(lambda: solve_steps(geoms, specs, verts, actual), repeats, timer)
    return seconds / steps * 1e3


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    verts = peg_force_area(64, extra=True)
    geoms, specs = plan(args.steps)
    actual = np.tile(verts.mean(axis=0), (args.steps, 1))
    print(f"robust LP benchmark: {args.steps} steps x {len(verts)} vertices, fno=3, PF, ndim=3")

    # ---- one step
    b1 = prepare(geoms[:1], specs, verts, actual[:1])
    t_lin1, (_, t_ref) = timed(lambda: linprog_stacked(b1.system.a[0], b1.system.b_all[0]), 21)
    t_our1, sol1 = timed(lambda: ours_lp(b1), 201)
    t_full1, _ = timed(lambda: solve_step(geoms[0], specs, verts, actual[0]), 51)
    print("\none step, 64 vertices (median):")
    print(f"  linprog stacked ({b1.system.a.shape[1] * len(verts)} rows)   {t_lin1 * 1e3:9.3f} ms")
    print(f"  ours LP (collapse + dual simplex)  {t_our1 * 1e3:9.3f} ms   x{t_lin1 / t_our1:7.1f} faster")
    print(f"  ours solve_step (whole pipeline)   {t_full1 * 1e3:9.3f} ms   x{t_lin1 / t_full1:7.1f} faster")
    print(f"  optimum: ours {sol1.t[0]:.12f}  linprog {t_ref:.12f}  |diff| {abs(sol1.t[0] - t_ref):.2e}")

    # ---- the whole plan
    batch = prepare(geoms, specs, verts, actual)
    t0 = time.perf_counter()
    ref = np.array([linprog_stacked(batch.system.a[k], batch.system.b_all[k])[1] for k in range(args.steps)])
    t_lin = time.perf_counter() - t0
    t_our, sol = timed(lambda: ours_lp(batch), args.repeats)
    t_prep, _ = timed(lambda: prepare(geoms, specs, verts, actual), args.repeats)
    t_full, results = timed(lambda: solve_steps(geoms, specs, verts, actual), args.repeats)
    err = np.abs(sol.t - ref).max()
    print(f"\n{args.steps}-step plan x {len(verts)} vertices:")
    print(f"  linprog per step (total)           {t_lin:9.3f} s    ({t_lin / args.steps * 1e3:.3f} ms/step)")
    print(f"  ours LP, batched (median)          {t_our:9.4f} s    x{t_lin / t_our:7.1f} faster")
    print(f"  ours prepare G,N,D,H (median)      {t_prep:9.4f} s")
    print(
        f"  ours solve_steps, all (median)     {t_full:9.4f} s    x{t_lin / t_full:7.1f} faster"
        f"   goal < 0.25 s: {'met' if t_full < 0.25 else 'NOT met'}"
    )
    print(
        f"  max |t_ours - t_linprog| over steps: {err:.2e}  (goal 1e-6: {'met' if err <= 1e-6 else 'NOT met'})"
    )
    print(f"  dual simplex iterations: max {sol.iterations.max()}, mean {sol.iterations.mean():.1f}")
    feas = sum(r.feasible for r in results)
    print(f"  feasible steps: {feas}/{args.steps}")

    # ---- the report's planners beside them
    n_hj = min(50, args.steps)
    t_hj, hj = timed(lambda: solve_steps(geoms[:n_hj], specs, verts, actual[:n_hj], method="hooke-jeeves"), 1)
    gap = max(abs(h.margin - sol.t[k]) / abs(sol.t[k]) for k, h in enumerate(hj))
    n_pl = min(20, args.steps)
    t_pl, _ = timed(lambda: solve_steps(geoms[:n_pl], specs, verts, actual[:n_pl], method="planning"), 1)
    n_so = min(20, args.steps)
    t_so, _ = timed(lambda: solve_steps(geoms[:n_so], specs, verts, actual[:n_so], method="socp"), 1)
    print("\nper step, same problem:")
    print(f"  ours solve_steps (lp), per step    {t_full / args.steps * 1e3:9.3f} ms")
    print(f"  linprog stacked                    {t_lin / args.steps * 1e3:9.3f} ms")
    print(
        f"  Hooke-Jeeves (sec. 6.3)            {t_hj / n_hj * 1e3:9.3f} ms   (max rel. gap to LP {gap:.1e})"
    )
    print(f"  sec. 5 planner (true cones)        {t_pl / n_pl * 1e3:9.3f} ms")
    print(f"  SOCP true cones (clarabel)         {t_so / n_so * 1e3:9.3f} ms")

    # ---- beyond the report: the internal force adapting linearly to the load (method adaptive)
    n_ad = min(50, args.steps)
    t_ad, ad = timed(lambda: solve_steps(geoms[:n_ad], specs, verts, actual[:n_ad], method="adaptive"), 1)
    gain = np.array([a.margin - results[k].margin for k, a in enumerate(ad)])
    b_ad = batch.subset(np.arange(n_ad))
    t_ad_lin = 0.0
    for s_ in range(n_ad):
        coords = [area_coordinates(b_ad.vertices[s_], float(b_ad.length[s_]))]
        a_s, b_s, _ = adaptive_system(b_ad, np.array([s_]), coords)
        t0 = time.perf_counter()
        _, t_lin_ad = linprog_stacked(a_s[0], b_s[0][:, None])
        t_ad_lin += time.perf_counter() - t0
        assert abs(t_lin_ad - ad[s_].details["t"]) <= 1e-6 * max(1.0, abs(t_lin_ad)), (
            t_lin_ad,
            ad[s_].details,
        )
    print("\nadaptive internal force (lambda(w) = lambda0 + K c(w), one LP per step):")
    print(
        f"  ours, per step (whole pipeline)    {t_ad / n_ad * 1e3:9.3f} ms   "
        f"x{t_ad / n_ad / (t_full / args.steps):.1f} the lp method's cost"
    )
    print(
        f"  linprog on the same LP, per step   {t_ad_lin / n_ad * 1e3:9.3f} ms   "
        f"x{t_ad_lin / t_ad:.1f} slower than ours"
    )
    print(
        f"  stability margin gained over lp   mean {gain.mean():+.4f} N, min {gain.min():+.4f} N, "
        f"max {gain.max():+.4f} N  (never below lp: {'yes' if gain.min() >= -1e-9 else 'NO'})"
    )


if __name__ == "__main__":
    main()

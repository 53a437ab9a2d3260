"""Benchmarks of the kinematic core (report sec. 3.3): one RK4 step and the sec. 7 peg trajectory.

Run:  .venv/bin/python benchmarks/kinematics/bench_kinematics.py [--repeat N]

Prints medians and ratios:

* one step (three fingers, four RK4 evaluations, drift check, full state): the batched
  ``RollingIntegrator`` with pre-sampled object poses (kinematics only), the same through
  ``RollingIntegrator.step`` with ``dexlang.motion.ScrewPath`` evaluated point by point, and a
  plain per-finger loop (one Pinocchio pass per finger and stage, ``numpy.linalg.lstsq`` per
  finger) computing the same RK4 step; goal for the batched step: < 100 us;
* the whole sec. 7 peg trajectory of ``programs/peg_in_hole.dex`` (approach, touch, insert
  along their nominal screw paths) at 0.1 mm / 0.1 deg resolution; goal: < 0.5 s; and the
  sec. 7 orientation tolerance (tilt +-7 deg) as a second manoeuvre.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin

from dexlang.compiled.ir import MotionSpec, Program, Transform
from dexlang.compiler import compile_file
from dexlang.kinematics import HandModel, RollingIntegrator, initial_state, object_surface
from dexlang.kinematics.surfaces import Surface, fingertip_surface
from dexlang.motion import ScrewPath
from dexlang.motion.timelaw import dt_for_resolution, sample_times
from dexlang.rotations import skew

ROOT = Path(__file__).resolve().parents[2]
Pose = tuple[np.ndarray, np.ndarray, np.ndarray]
PROGRAM = ROOT / "programs" / "peg_in_hole.dex"


class LoopBaseline:
    """The plain method: every finger on its own, ``numpy.linalg.lstsq`` on each 9 x 7 system."""

    def __init__(self, hand: HandModel, program: Program) -> None:
        self.hand = hand
        grasp = program.grasp_of(program.moves[0])
        self.fingers = [hand.finger_index(c.finger) for c in grasp.contacts]
        self.surfaces: list[Surface] = [object_surface(program.object, c.surface) for c in grasp.contacts]
        self.tips = [fingertip_surface(hand.tip_radius[i]) for i in self.fingers]
        self.model, self.data = hand.model, hand.model.createData()

    def rates(
        self,
        q: np.ndarray,
        eta: np.ndarray,
        xi: np.ndarray,
        pos: np.ndarray,
        rot: np.ndarray,
        twist: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        qd = np.zeros_like(q)
        ed = np.zeros_like(eta)
        xd = np.zeros_like(xi)
        for k, i in enumerate(self.fingers):
            fid = self.hand.tip_frame_ids[i]
            pin.computeJointJacobians(self.model, self.data, q)
            pin.updateFramePlacements(self.model, self.data)
            frame = self.data.oMf[fid]
            jac = pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)[
                :, self.hand.joint_slices[i]
            ]
            a_f = frame.rotation
            tp = self.tips[k].evaluate(eta[k])
            op = self.surfaces[k].evaluate(xi[k])
            r_t = a_f @ tp.r[0]
            n_t = a_f @ tp.n[0]
            r_o = rot @ op.r[0]
            n_o = rot @ op.n[0]
            jv, jw = jac[:3], jac[3:]
            m = np.block(
                [
                    [jv - skew(r_t) @ jw, np.zeros((3, 2)), np.zeros((3, 2))],
                    [np.zeros((3, 3)), a_f @ tp.J_r[0], -rot @ op.J_r[0]],
                    [-skew(n_t) @ jw, a_f @ tp.J_n[0], rot @ op.J_n[0]],
                ]
            )
            r = np.block(
                [
                    [np.eye(3), -skew(r_o)],
                    [np.zeros((3, 3)), np.zeros((3, 3))],
                    [np.zeros((3, 3)), skew(n_o)],
                ]
            )
            x = np.linalg.lstsq(m, r @ twist, rcond=None)[0]
            qd[self.hand.joint_slices[i]] = x[:3]
            ed[k] = x[3:5]
            xd[k] = x[5:7]
        return qd, ed, xd

    def gaps(
        self, q: np.ndarray, eta: np.ndarray, xi: np.ndarray, pos: np.ndarray, rot: np.ndarray
    ) -> np.ndarray:
        out = np.zeros(len(self.fingers))
        for k, i in enumerate(self.fingers):
            p, a = self.hand.fingertip_pose(q, i)
            tp = self.tips[k].evaluate(eta[k])
            op = self.surfaces[k].evaluate(xi[k])
            out[k] = np.linalg.norm(p + a @ tp.r[0] - pos - rot @ op.r[0])
        return out

    def step(
        self, y: tuple[np.ndarray, np.ndarray, np.ndarray], pose0: Pose, half: Pose, end: Pose, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, eta, xi = y
        h = 0.5 * dt
        k1 = self.rates(q, eta, xi, *pose0)
        k2 = self.rates(q + h * k1[0], eta + h * k1[1], xi + h * k1[2], *half)
        k3 = self.rates(q + h * k2[0], eta + h * k2[1], xi + h * k2[2], *half)
        k4 = self.rates(q + dt * k3[0], eta + dt * k3[1], xi + dt * k3[2], *end)
        s = dt / 6.0
        new = tuple(y[j] + s * (k1[j] + 2 * (k2[j] + k3[j]) + k4[j]) for j in range(3))
        self.gaps(*new, end[0], end[1])
        return new


def median_us(
    fn: Callable[[], object], number: int, repeat: int, timer: Callable[[], float] = time.perf_counter
) -> float:
    samples = []
    for _ in range(repeat):
        t0 = timer()
        for _ in range(number):
            fn()
        samples.append((timer() - t0) / number)
    return statistics.median(samples) * 1e6


def program_motions(program: Program) -> list[MotionSpec]:
    """The nominal motions of every move of the program (approach, touch, insert)."""
    return [move.motion for move in program.moves]


def tolerance_motions(program: Program) -> list[MotionSpec]:
    """The sec. 7 orientation tolerance phi_y = +-7 deg: tilt the peg about the y axis through
    its tip and back, then turn it 10 deg about its axis (object-frame screws)."""
    law = program.moves[0].motion.time_law
    tip = np.array([0.0, 0.0, -(program.object.length or 0.0) / 2])
    y, z = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    return [
        MotionSpec("rotate", "object", tip, y, np.radians(7.0), 0.0, law),
        MotionSpec("rotate", "object", tip, y, np.radians(-7.0), 0.0, law),
        MotionSpec("rotate", "object", np.zeros(3), z, np.radians(10.0), 0.0, law),
    ]


def run_motions(hand: HandModel, program: Program, motions: list[MotionSpec]) -> tuple[int, float]:
    """Integrate the motions one after the other at 0.1 mm / 0.1 deg per step (grasp kept)."""
    obj = program.object
    grasp = program.grasp_of(program.moves[0])
    integ = RollingIntegrator(hand, obj, grasp)
    start = Transform(program.moves[0].trajectory.positions[0], program.moves[0].trajectory.rotations[0])
    state = initial_state(hand, obj, (start.position, start.rotation), grasp)
    steps, offset, worst = 0, 0, 0.0
    for k, motion in enumerate(motions):
        path = ScrewPath(motion, Transform(state.object_position, state.object_rotation))
        law = motion.time_law
        dt = dt_for_resolution(law.duration, motion.distance, motion.angle, 1e-4, np.radians(0.1))
        run = integ.run(state, path, sample_times(law.duration, dt), step_offset=offset, move=k)
        state, offset = run.states[-1], run.last_step
        steps += len(run) - 1
        worst = max(worst, run.max_gap, run.max_mismatch)
    return steps, worst


def time_motions(
    hand: HandModel, program: Program, motions: list[MotionSpec], repeat: int
) -> tuple[int, float, float]:
    samples = []
    n_steps, worst = 0, 0.0
    for _ in range(repeat):
        t0 = time.perf_counter()
        n_steps, worst = run_motions(hand, program, motions)
        samples.append(time.perf_counter() - t0)
    return n_steps, statistics.median(samples), worst


class OneStep:
    """One RK4 step of the program's first move (its grasp, mid-way along its path)."""

    def __init__(self, program_file: Path = PROGRAM) -> None:
        self.program = program = compile_file(program_file)
        self.hand = hand = HandModel.from_def(program.hand, program_file.parent)
        move = program.moves[0]
        grasp = program.grasp_of(move)
        traj = move.trajectory
        self.path = path = ScrewPath(move.motion, Transform(traj.positions[0], traj.rotations[0]))
        s0 = initial_state(hand, program.object, (traj.positions[0], traj.rotations[0]), grasp)
        self.integ = RollingIntegrator(hand, program.object, grasp)
        self.t, self.dt = t, dt = 0.5, 0.01
        self.state = self.integ.settle(s0.q, s0.eta, s0.xi, *path(t), t)
        self.half, self.end = path(t + 0.5 * dt), path(t + dt)

    def batched(self) -> object:
        """The kernel: the batched integrator's step with the poses sampled beforehand, as a
        run makes it (four evaluations, the start's Gram matrix and the drift correction; a
        run checks its steps after, all at once)."""
        ev = self.state.cache
        ev.gram = None  # every step computes its start's Gram matrix once
        return self.integ._advance_evaluation(
            ev, self.state.twist, self.t, self.dt, self.half, self.end, 1, None
        )


def batched_step_us(
    program_file: Path = PROGRAM, repeat: int = 7, timer: Callable[[], float] = time.perf_counter
) -> float:
    """Median time (us) of one batched RK4 step with pre-sampled poses (the kernel's figure)."""
    return median_us(OneStep(program_file).batched, 500, repeat, timer)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    one = OneStep()
    program, hand, path, integ, state = one.program, one.hand, one.path, one.integ, one.state
    t, dt, half, end = one.t, one.dt, one.half, one.end
    base = LoopBaseline(hand, program)

    batched = median_us(one.batched, 500, args.repeat)
    with_path = median_us(lambda: integ.step(state, path, t, dt), 200, args.repeat)
    y0 = (state.q, state.eta, state.xi)
    pose0 = (state.object_position, state.object_rotation, state.twist)
    loop = median_us(lambda: base.step(y0, pose0, half, end, dt), 100, args.repeat)
    ours = integ.step(state, path, t, dt, 1)  # the poses of half, end
    theirs = base.step(y0, pose0, half, end, dt)
    agree = max(float(np.max(np.abs(ours.q - theirs[0]))), float(np.max(np.abs(ours.eta - theirs[1]))))
    print("one RK4 step, 3 fingers, 4 evaluations (median of", args.repeat, "runs)")
    print(f"  batched RollingIntegrator (poses pre-sampled)   {batched:8.1f} us   goal < 100 us")
    print(f"  RollingIntegrator.step with ScrewPath calls      {with_path:8.1f} us")
    print(f"  per-finger loop with numpy.linalg.lstsq          {loop:8.1f} us")
    print(f"  ratio loop / batched                             {loop / batched:8.2f} x")
    print(f"  max |difference| of the two steps' q, eta        {agree:8.1e}")

    reps = max(3, args.repeat // 2)
    n_steps, total, worst = time_motions(hand, program, program_motions(program), reps)
    print("sec. 7 peg trajectory: programs/peg_in_hole.dex, every move's nominal path, 0.1 mm / 0.1 deg")
    print(
        f"  steps {n_steps}, median {total * 1e3:.1f} ms ({total / n_steps * 1e6:.0f} us/step, initial "
        f"state and path sampling included), goal < 500 ms; largest gap {worst:.1e} m"
    )
    n_tol, total_tol, worst_tol = time_motions(hand, program, tolerance_motions(program), reps)
    print("sec. 7 tolerance manoeuvre: tilt +7 / -7 deg about the peg tip, turn 10 deg, 0.1 deg")
    print(f"  steps {n_tol}, median {total_tol * 1e3:.1f} ms; largest gap {worst_tol:.1e} m")
    loop_est = loop * 1e-6 * n_steps
    print(
        f"  per-finger lstsq loop, estimated from its step   {loop_est * 1e3:8.1f} ms   ratio {loop_est / total:.2f} x"
    )


if __name__ == "__main__":
    main()

"""The compiler, the pipeline's stage after the checker: a checked program
(:class:`~dexlang.semantics.model.CheckedProgram`) to the IR :class:`~dexlang.compiled.ir.Program`.

Per move it resolves the time law (duration from a speed, ``dt`` from a resolution), samples
the object trajectory with :func:`dexlang.motion.sample_motion` starting at the nominal end
pose of the previous move (the object's declared pose for the first), and builds the force
area: the box corners over its ``k`` non-degenerate axes and, for ``k >= 2``, the convex
hull's facets in that ``k``-dimensional subspace (scipy's qhull).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from dexlang.boxes import box_corners, wide_axes
from dexlang.compiled.ir import (
    ForceArea,
    ForceSpec,
    MotionSpec,
    Move,
    Program,
    TimeLaw,
    Trajectory,
    Transform,
)
from dexlang.errors import SourceError, SourceErrors, SourceSpan
from dexlang.limits import MAX_SAMPLES, MAX_SAMPLES_PER_MOVE
from dexlang.motion import dt_for_resolution, duration_for_speed, sample_motion
from dexlang.semantics.checker import check_path, check_text
from dexlang.semantics.model import CheckedProgram, Diagnostics, ForcePlan, MotionPlan, MovePlan

__all__ = [
    "end_pose",
    "compile_file",
    "compile_source",
    "compile_checked",
    "sample_count",
    "force_area",
    "time_law",
    "DEGENERATE_WIDTH",
]

#: Box axes narrower than this fraction of the box's size (at least 1 N or N·m) count as
#: degenerate: the hull of the others would be numerically flat.
DEGENERATE_WIDTH = 1e-9


def force_area(lo: np.ndarray, hi: np.ndarray) -> ForceArea:
    """The 6-D box [lo, hi] as corners over its non-degenerate axes, with its hull."""
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    size = max(1.0, float(np.max(np.abs(np.concatenate([lo, hi])))))
    axes = tuple(int(i) for i in wide_axes(lo, hi, DEGENERATE_WIDTH * size))
    vertices = box_corners(lo, hi, axes)
    equations = None
    if len(axes) >= 2:
        from scipy.spatial import ConvexHull  # qhull: only programs with a force box pay its import

        equations = ConvexHull(vertices[:, list(axes)]).equations
    return ForceArea(lo.copy(), hi.copy(), vertices, equations, axes)


def time_law(motion: MotionPlan) -> TimeLaw:
    """The move's time law: duration (given, or from the speeds) and sampling step."""
    duration = motion.duration
    if duration is None:
        duration = duration_for_speed(
            motion.profile, motion.distance, motion.angle, motion.linear_speed, motion.angular_speed
        )
    dt = motion.dt
    if dt is None:
        dt = dt_for_resolution(
            duration, motion.distance, motion.angle, motion.linear_step, motion.angular_step
        )
    return TimeLaw(duration=duration, profile=motion.profile, dt=min(dt, duration))


def _force_spec(force: ForcePlan) -> ForceSpec:
    area = force_area(*force.box) if force.box is not None else None
    return ForceSpec(force.constant, force.weight, area, force.spectrum)


def end_pose(trajectory: Trajectory) -> Transform:
    """Where a move's trajectory leaves the object: its last pose (a copy)."""
    return Transform(trajectory.positions[-1].copy(), trajectory.rotations[-1].copy())


def _move(index: int, plan: MovePlan, start: Transform, law: TimeLaw) -> Move:
    motion = MotionSpec(
        plan.motion.kind,
        plan.motion.frame,
        plan.motion.point,
        plan.motion.direction,
        plan.motion.angle,
        plan.motion.distance,
        law,
    )
    return Move(
        index=index,
        kind=plan.kind,
        motion=motion,
        trajectory=sample_motion(motion, start),
        force=_force_spec(plan.force),
        grasp=plan.grasp,
        spec=plan.spec,
        call_stack=plan.call_stack,
        span=plan.span,
        grasp_choice=plan.grasp_choice,
    )


def _resolution_steps(motion: MotionPlan) -> float:
    """How many steps a ``step`` given as a length or angle resolution asks for."""
    counts = [
        abs(amount) / step
        for amount, step in ((motion.distance, motion.linear_step), (motion.angle, motion.angular_step))
        if step is not None and step > 0
    ]
    return max(counts, default=1.0)


def _too_many_samples(plan: MovePlan, law: TimeLaw | None, total: int) -> SourceError | None:
    """The error of a move beyond MAX_SAMPLES_PER_MOVE or a program beyond MAX_SAMPLES, before
    sampling (values are within MAX_MAGNITUDE and positive ones at least MIN_POSITIVE, so the
    count is finite; a NaN would be refused too)."""
    samples = _resolution_steps(plan.motion) if law is None else law.duration / law.dt
    if not samples <= MAX_SAMPLES_PER_MOVE:
        return SourceError(
            f"this move would have {samples:.3g} samples (a move may have {MAX_SAMPLES_PER_MOVE:,})",
            plan.span,
            hint="give a larger 'step', a shorter move or a higher speed",
        )
    if total + samples > MAX_SAMPLES:
        return SourceError(
            f"the program would have more than {MAX_SAMPLES:,} trajectory samples",
            plan.span,
            hint="use larger steps or fewer moves",
        )
    return None


def sample_count(law: TimeLaw) -> int:
    """How many trajectory samples a move of time law ``law`` has (counted against MAX_SAMPLES)."""
    return int(law.duration / law.dt) + 1


def compile_checked(
    checked: CheckedProgram,
    sources: Mapping[str, str] | None = None,
    *,
    start: Transform | None = None,
    first_index: int = 0,
    samples_before: int = 0,
) -> Program:
    """Sample every move's trajectory (chained) and build its force area.

    ``sources`` (file -> text) fills in the source line of a sample-count error.  Moves that
    continue earlier ones (the REPL's, typed one entry after the other) give where those ended:
    ``start`` the nominal pose (default: the object's declared pose), ``first_index`` the
    index of the first move, ``samples_before`` the samples of the moves before (for
    MAX_SAMPLES), so that they compile as they would after those moves in one program.
    """
    moves: list[Move] = []
    pose = checked.object.pose if start is None else start
    total = samples_before
    for index, plan in enumerate(checked.moves, start=first_index):
        error = _too_many_samples(plan, None, total)
        law = time_law(plan.motion) if error is None else None
        error = error or _too_many_samples(plan, law, total)
        if error is not None:
            error.source_line = Diagnostics(sources or {}).line(plan.span)
            raise SourceErrors([error])
        assert law is not None
        total += sample_count(law)
        move = _move(index, plan, pose, law)
        pose = end_pose(move.trajectory)
        moves.append(move)
    return Program(
        checked.file,
        checked.hand,
        checked.object,
        checked.environment,
        dict(checked.grasps),
        tuple(moves),
        dict(sources or {}),
    )


def _no_run(file: str) -> SourceErrors:
    return SourceErrors(
        [
            SourceError(
                "this file has no 'run': it is a library and cannot be compiled on its own",
                SourceSpan(file, 1, 1),
                hint="add e.g. 'run main()' at the end",
            )
        ]
    )


def compile_file(path: str | Path) -> Program:
    """Check and compile a program file (with its imports) into the IR."""
    analysis = check_path(Path(path), compile_mode=True)
    analysis.raise_errors()
    if analysis.program is None:
        raise _no_run(str(path))
    return compile_checked(analysis.program, analysis.sources)


def compile_source(text: str, filename: str = "<input>", base_dir: str | Path = ".") -> Program:
    """Check and compile program text; imports by path resolve against ``base_dir``."""
    analysis = check_text(text, filename, base_dir, compile_mode=True)
    analysis.raise_errors()
    if analysis.program is None:
        raise _no_run(filename)
    return compile_checked(analysis.program, analysis.sources)

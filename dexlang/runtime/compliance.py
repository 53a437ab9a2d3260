"""COMPLIANT_MOVE into a hole: the executed motion and the reaction wrench from the Whitney
insertion simulator (report sec. 2 and 7; :mod:`dexlang.insertion`).

"The execution of the object motion is not pre-computed but depends on an active stiffness
control strategy" (sec. 2).  Here the commanded motion (the move's motion spec, along the
hole's axis) drives the compliant support; the simulator gives, per commanded depth, the peg's
actual tip position and tilt (the support deflected under the reaction) and the reaction
wrench of the hole on the peg.  The kinematic core then follows the *executed* poses, and the
force core compensates the reaction at each step.

Decisions:

* The insertion plane is the hole frame's x-z plane; the peg's tip is the centre of the
  cylinder's lower cap (object ``z = -length / 2``), its axis the object z axis.
* The compliance law of the stiffness spec: ``lateral`` is the simulator's ``K_x``,
  ``angular`` its ``K_theta``, and the compliance centre's height above the tip is
  ``center_z + length / 2`` (object frame).  The axial motion is commanded (position
  controlled), as a hand pushing a peg in is.
* The hole's ``error`` (``hole hole1 ... error x 2 mm, phi_y 1 deg``) is how far the real hole
  lies from where the program believes it: the world holds the hole displaced (see
  :func:`dexlang.runtime.world.actual_environment`), so the peg arrives with that lateral error
  and tilt.  The simulator's initial error is measured, not assumed: the peg tip's lateral
  offset and tilt in the actual hole frame when the move starts.  A spectrum's ``z`` tolerance means
  the same as ``error z`` (the peg's height relative to the hole), i.e. minus the simulator's
  ``axial`` (the hole's rise).  The simulator is planar: tolerances in ``y``, ``phi_x``,
  ``phi_z`` and a compliance centre off the peg axis are refused, not dropped (a hole's error
  has only ``x``, ``z`` and ``phi_y``, checked with the program).
* A spectrum reference ``spectrum(hole1, x [..], z [..], phi_y [..], runs N)`` runs the
  tolerance sweep (report sec. 7's force simulator) with this move's compliance, each run from
  above the chamfer (allowing for the axial tolerance) down to this move's final depth; its box
  (hole frame, moment about the object centre) is rotated into the object frame (the bounding
  box of the rotated corners, conservative).
"""

from __future__ import annotations

import numpy as np
from msgspec import Struct

from dexlang.boxes import box_corners
from dexlang.compiled.ir import (
    CompliantSpec,
    EnvironmentPart,
    HoleBlock,
    Move,
    Program,
    Trajectory,
    Transform,
)
from dexlang.errors import PhysicsError
from dexlang.forces.transforms import rotate_wrench
from dexlang.insertion import (
    Compliance,
    InitialError,
    InsertionResult,
    PegHoleGeometry,
    Phase,
    simulate_insertion,
    tolerance_sweep,
    wrench_about,
)
from dexlang.motion import (
    SampledPath,
    ScrewPath,
    progress,
    sample_times,
    screw_rotation,
)
from dexlang.plan import Event
from dexlang.runtime.world import World

__all__ = [
    "Compliant",
    "CompliantExecution",
    "CompliantContact",
    "plan_compliant_path",
    "plan_compliant_contact",
]

_Y = np.array([0.0, 1.0, 0.0])


def _sample_index(times: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The indices of the samples at times ``t`` (the path's own samples), vectorised."""
    return np.clip(np.searchsorted(times, np.asarray(t, dtype=float) - 1e-12), 0, len(times) - 1)


def _hole(environment: tuple[EnvironmentPart, ...], name: str) -> HoleBlock:
    for part in environment:
        if part.name == name and isinstance(part, HoleBlock):
            return part
    raise PhysicsError(f"COMPLIANT_MOVE into '{name}', which is not a hole of the environment")


class CompliantExecution(Struct):
    """A compliant insertion: the executed path and the simulator's per-sample results.

    ``wrenches`` (N, 6): the hole's wrench on the peg at each of the simulator's samples, in
    the hole's frame, the moment about the peg's centre (the object's origin):
    :func:`~dexlang.insertion.simulator.wrench_about` half the peg's length above its tip."""

    path: SampledPath
    times: np.ndarray
    result: InsertionResult
    hole: HoleBlock
    wrenches: np.ndarray
    spectrum_lo: np.ndarray | None
    spectrum_hi: np.ndarray | None

    def reactions_object(self, times: np.ndarray, rotations: np.ndarray) -> np.ndarray:
        """The hole's wrenches on the peg (S, 6) at ``times`` in the object frames
        ``rotations`` (S, 3, 3), moment about the object's origin."""
        w = self.wrenches[_sample_index(self.times, times)]
        return rotate_wrench(np.swapaxes(rotations, 1, 2) @ self.hole.pose.rotation, w)

    def spectrum_boxes_object(self, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The spectrum's box (S, 6) lo and hi in the object frames ``rotations`` (the bounding
        box of its rotated corners), or zeros when the move has no spectrum."""
        if self.spectrum_lo is None or self.spectrum_hi is None:
            return np.zeros((len(rotations), 6)), np.zeros((len(rotations), 6))
        corners = box_corners(self.spectrum_lo, self.spectrum_hi)
        to_object_t = self.hole.pose.rotation.T @ rotations  # (S, 3, 3): to_object transposed
        rotated = np.concatenate([corners[:, :3] @ to_object_t, corners[:, 3:] @ to_object_t], axis=2)
        return rotated.min(axis=1), rotated.max(axis=1)

    def stop_index(self, times: np.ndarray) -> int | None:
        """Where in ``times`` the insertion ended (jam, wedge or bottom), if it did: the first
        sample past the end, which holds the final (event) state, so the move ends in it."""
        valid = self.result.valid[_sample_index(self.times, times)]
        ended = np.nonzero(~valid)[0]
        return int(ended[0]) if ended.size else None

    def samples(self, times: np.ndarray) -> tuple[list[str | None], np.ndarray, np.ndarray]:
        """The phase, the simulator's values (S, 6) (the plan's ``depth, fx, fz, my, tilt,
        lateral``) and whether there are any, at ``times``, for the plan."""
        r, k = self.result, _sample_index(self.times, times)
        values = np.column_stack([r.depth[k], r.fx[k], r.fz[k], r.my[k], r.tilt[k], r.lateral_deflection[k]])
        phases: list[str | None] = [Phase(p).name.lower() for p in r.phase[k].tolist()]
        return phases, values, np.ones(len(k), bool)

    def events(self, step: int, t_plan: float, t_move: float) -> list[Event]:
        """How the insertion ended at plan step ``step`` (plan time ``t_plan``, move time
        ``t_move``): the jam or wedge that stopped it, or else where the peg got to
        (``inserted`` event: depth below the mouth and the contact phase there)."""
        ev = self.result.event
        if ev is None:
            phases, values, _ = self.samples(np.array([t_move]))
            phase, depth = str(phases[0]), float(values[0, 0])
            return [
                Event(
                    "inserted",
                    t_plan,
                    step,
                    f"peg {1e3 * depth:.2f} mm deep in '{self.hole.name}' ({phase.replace('_', '-')})",
                    {"depth": depth, "phase": phase},
                )
            ]
        return [
            Event(
                ev.kind,
                t_plan,
                step,
                ev.message,
                {
                    "depth": ev.depth,
                    "phase": Phase(int(ev.phase)).name.lower(),
                    "forces": [ev.fx, ev.fz, ev.my],
                    "diagram": list(ev.diagram_point),
                    "diagram_bounds": np.asarray(ev.diagram_bounds).tolist(),
                },
            )
        ]


def _stroke(
    move: Move, start: Transform, hole: HoleBlock, tip: np.ndarray, times: np.ndarray, chamfer_height: float
) -> np.ndarray:
    """The commanded support displacement ``s`` along the hole's -z (simulator convention:
    0 with the undeflected tip at the mouth, ``chamfer_height`` below the top face) at each time."""
    motion = move.motion
    if motion.kind != "translate":
        raise PhysicsError(
            "a COMPLIANT_MOVE into a hole must be a translation (the insertion "
            "simulator pushes the peg along the hole)",
            span=move.span,
            motion=motion.kind,
        )
    law = motion.time_law
    sigma, _ = progress(law.profile, law.duration, times, law.accel_fraction)
    axis_hand = hole.pose.rotation[:, 2]
    direction = np.asarray(motion.direction, float)
    direction = direction / np.linalg.norm(direction)
    if motion.frame == "object":
        direction = start.rotation @ direction
    descent = -(direction @ axis_hand) * motion.distance * sigma
    tip_height = (tip - hole.pose.position) @ axis_hand + chamfer_height  # above the mouth
    return descent - tip_height


def _spec(move: Move) -> CompliantSpec:
    assert isinstance(move.spec, CompliantSpec)
    return move.spec


def _check_planar(move: Move) -> None:
    """The Whitney simulator is planar (hole x-z plane, tilt about y): refuse what it cannot do."""
    dropped = []
    if move.force.spectrum is not None:
        dropped += [
            f"spectrum {k}"
            for k, (lo, hi) in move.force.spectrum.tolerances.items()
            if k in ("y", "phi_x", "phi_z") and (lo != 0.0 or hi != 0.0)
        ]
    if np.any(np.asarray(_spec(move).stiffness.center)[:2] != 0.0):
        dropped.append("a compliance centre off the peg axis")
    if dropped:
        raise PhysicsError(
            "the insertion simulator is planar (x, z, phi_y in the hole frame, compliance "
            "centre on the peg axis); it cannot take " + ", ".join(dropped),
            span=move.span,
            hole=_spec(move).hole,
        )


def plan_compliant_path(
    program: Program, environment: tuple[EnvironmentPart, ...], move: Move, start: Transform
) -> CompliantExecution:
    """Simulate the insertion of ``move`` from ``start`` and build the executed path."""
    obj = program.object
    if obj.length is None or obj.radius is None:
        raise PhysicsError(
            "a COMPLIANT_MOVE into a hole needs a cylindrical peg", span=move.span, object=obj.name
        )
    hole = _hole(environment, _spec(move).hole or "")
    hole_rot = hole.pose.rotation
    half = 0.5 * obj.length
    axis = start.rotation[:, 2]
    tip = start.position - half * axis
    axis_local = hole_rot.T @ axis
    tip_local = hole_rot.T @ (tip - hole.pose.position)
    error = InitialError(lateral=float(tip_local[0]), tilt=float(np.arctan2(axis_local[0], axis_local[2])))
    _check_planar(move)
    geom = PegHoleGeometry(
        obj.radius, hole.diameter, hole.depth, hole.chamfer_width, hole.chamfer_angle, hole.mu
    )
    stiff = _spec(move).stiffness
    compliance = Compliance(stiff.lateral, stiff.angular, float(stiff.center[2] + half))
    times = sample_times(move.motion.time_law.duration, move.motion.time_law.dt)
    stroke = _stroke(move, start, hole, tip, times, geom.chamfer_height)
    result = simulate_insertion(geom, compliance, error, stroke)
    spectrum_lo = spectrum_hi = None
    if move.force.spectrum is not None:
        tol = move.force.spectrum.tolerances
        # the simulator's axial error is the hole's rise, so the peg's z tolerance flips sign
        box = {name: tol[key] for key, name in (("x", "lateral"), ("phi_y", "tilt")) if key in tol}
        if "z" in tol:
            box["axial"] = (-tol["z"][1], -tol["z"][0])
        # every uncertain peg starts above the chamfer (room for the axial tolerance) and is
        # pushed as deep as this move goes
        above = -(geom.chamfer_height + max(abs(v) for v in box.get("axial", (0.0, 0.0))) + 1e-3)
        sweep_stroke = np.linspace(min(above, stroke[0]), stroke[-1], len(stroke))
        sweep = tolerance_sweep(geom, compliance, box, move.force.spectrum.runs, sweep_stroke, h_moment=half)
        spectrum_lo, spectrum_hi = sweep.box_lo, sweep.box_hi
    path = SampledPath(
        _executed_trajectory(result, hole, start, tip_local, error.tilt, half, times, geom.chamfer_height)
    )
    wrenches = wrench_about(result, 0.5 * obj.length)
    return CompliantExecution(path, times, result, hole, wrenches, spectrum_lo, spectrum_hi)


def _executed_trajectory(
    result: InsertionResult,
    hole: HoleBlock,
    start: Transform,
    tip_local0: np.ndarray,
    tilt0: float,
    half: float,
    times: np.ndarray,
    chamfer_height: float,
) -> Trajectory:
    """The object's executed poses: tip at the simulator's ``(tip_x, -depth)`` relative to the
    mouth (which lies ``w cot(alpha)`` below the hole frame's origin on the top face), tilted by
    ``theta - theta0`` about the hole's y axis; y offset kept."""
    hole_rot = hole.pose.rotation
    tips_local = np.column_stack(
        [
            result.tip_x,
            np.full_like(result.tip_x, tip_local0[1]),
            -chamfer_height - result.depth,
        ]
    )
    tilt_change = screw_rotation(_Y, result.tilt - tilt0)  # (N, 3, 3) in the hole frame
    rotations = hole_rot @ tilt_change @ hole_rot.T @ start.rotation
    tips = hole.pose.position + tips_local @ hole_rot.T
    positions = tips + half * rotations[:, :, 2]
    velocities = np.gradient(positions, times, axis=0)
    tilt_rate = np.gradient(result.tilt, times)
    omegas = tilt_rate[:, None] * (hole_rot @ _Y)
    return Trajectory(times, positions, rotations, np.hstack([velocities, omegas]))


class CompliantContact(Struct):
    """A COMPLIANT_MOVE against the environment without a hole (e.g. sliding on a table).

    The stiffness law of report sec. 2: the object is held by a 6-D spring of diagonal
    stiffness ``K`` (the stiffness spec's ``diagonal``, object-frame axes at the compliance
    centre ``c``) around the commanded pose; at each step the executed pose is the
    quasi-static equilibrium ``K d = w_c(x(d))``, with ``d = (u, phi)`` the small translation
    and rotation of the compliance centre and ``w_c`` the environment's wrench about it, solved
    by Newton's method with a finite-difference Jacobian (warm-started from the previous step).
    """

    path: SampledPath
    times: np.ndarray
    reactions: np.ndarray  # (N, 6) environment on object, object frame, about its origin
    touching: np.ndarray  # (N,) bool

    def reactions_object(self, times: np.ndarray, rotations: np.ndarray) -> np.ndarray:
        return self.reactions[_sample_index(self.times, times)]

    def spectrum_boxes_object(self, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros((len(rotations), 6)), np.zeros((len(rotations), 6))

    def stop_index(self, times: np.ndarray) -> int | None:
        return None

    def samples(self, times: np.ndarray) -> tuple[list[str | None], np.ndarray, np.ndarray]:
        touching = self.touching[_sample_index(self.times, times)].tolist()
        phases: list[str | None] = ["contact" if t else "free" for t in touching]
        return phases, np.zeros((len(touching), 6)), np.zeros(len(touching), bool)

    def events(self, step: int, t_plan: float, t_move: float) -> list[Event]:
        return []


#: What the executor needs of a compliant move's execution, with or without a hole.
Compliant = CompliantExecution | CompliantContact


def _displaced(
    position: np.ndarray, rotation: np.ndarray, centre: np.ndarray, d: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The pose after moving the compliance centre by ``u = d[:3]`` and turning about it by
    ``phi = d[3:]`` (object-frame axes)."""
    norm = np.linalg.norm(d[3:])
    turn = screw_rotation(d[3:] / norm, norm) if norm > 0 else np.eye(3)
    return position + rotation @ (d[:3] + centre - turn @ centre), rotation @ turn


def plan_compliant_contact(
    world: World, move: Move, start: Transform, max_newton: int = 40, tol: float = 1e-7
) -> CompliantContact:
    """Execute a compliant move's stiffness law against the environment.

    ``world`` gives the environment's wrench (moment about the object origin, with friction:
    trial poses of a step are evaluated from the friction anchors of the previous step, the
    equilibrium then advances them).  The equilibrium is found by Newton's method with a
    finite-difference Jacobian and backtracking (warm-started from the previous step).  Raises
    :class:`PhysicsError` when it cannot be found (the commanded motion pushes the support beyond
    its compliance).
    """
    stiff = _spec(move).stiffness
    k = np.asarray(stiff.diagonal, float)
    centre = np.asarray(stiff.center, float)
    times = sample_times(move.motion.time_law.duration, move.motion.time_law.dt)
    commanded = ScrewPath(move.motion, start).sample(times)

    def residual(d: np.ndarray, p_cmd: np.ndarray, r_cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        p, r = _displaced(p_cmd, r_cmd, centre, d)
        w_hand, pen = (x[0] for x in world.reaction(p[None], r[None], commit=False))
        f, m = r.T @ w_hand[:3], r.T @ w_hand[3:]
        moment_c = m - np.cross(centre, f)  # about the compliance centre (object frame)
        return k * d - np.concatenate([f, moment_c]), np.concatenate([f, m]), pen

    d = np.zeros(6)
    positions, rotations, reactions, touching = [], [], [], []
    scale = np.concatenate([np.full(3, 1e-6), np.full(3, 1e-6)])
    for step, (p_cmd, r_cmd) in enumerate(zip(commanded.positions, commanded.rotations, strict=True)):
        res, wrench, pen = residual(d, p_cmd, r_cmd)
        for _ in range(max_newton):
            if np.all(np.abs(res) <= tol * np.maximum(1.0, np.abs(k * d))):
                break
            jac = np.empty((6, 6))
            for j in range(6):
                dj = d.copy()
                dj[j] += scale[j]
                jac[:, j] = (residual(dj, p_cmd, r_cmd)[0] - res) / scale[j]
            step_d = np.linalg.solve(jac, res)
            # backtracking: the friction law has a kink where sticking turns into sliding, on
            # which full Newton steps can cycle; halve the step until the residual decreases
            for _ in range(30):
                trial = residual(d - step_d, p_cmd, r_cmd)
                if np.abs(trial[0]).max() < np.abs(res).max():
                    break
                step_d = 0.5 * step_d
            d = d - step_d
            res, wrench, pen = trial
        else:
            raise PhysicsError(
                "COMPLIANT_MOVE: no quasi-static equilibrium between the support's "
                "stiffness and the environment",
                span=move.span,
                step=step,
                time=float(times[step]),
                residual=float(np.abs(res).max()),
            )
        p, r = _displaced(p_cmd, r_cmd, centre, d)
        world.reaction(p[None], r[None], commit=True)
        positions.append(p)
        rotations.append(r)
        reactions.append(wrench)
        touching.append(pen > 0)
    positions_arr, rotations_arr = np.array(positions), np.array(rotations)
    velocities = np.gradient(positions_arr, times, axis=0)
    omegas = _angular_rates(rotations_arr, times)
    trajectory = Trajectory(times, positions_arr, rotations_arr, np.hstack([velocities, omegas]))
    return CompliantContact(SampledPath(trajectory), times, np.array(reactions), np.array(touching))


def _angular_rates(rotations: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Hand-frame angular velocities of sampled rotations (central differences, one-sided at
    the ends), vectorised over the samples."""
    last = len(times) - 1
    a = np.clip(np.arange(len(times)) - 1, 0, last)
    b = np.clip(np.arange(len(times)) + 1, 0, last)
    from scipy.spatial.transform import Rotation  # lazily: scipy.spatial only for the moves that need it

    delta = Rotation.from_matrix(rotations[b] @ np.swapaxes(rotations[a], 1, 2)).as_rotvec()
    return delta / (times[b] - times[a])[:, None]

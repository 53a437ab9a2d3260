"""Contact and rolling invariants over every program: the FREE moves' nominal trajectories of
``programs/*.dex`` (and this folder's ``programs/*.dex``), compiled by the front end."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dexlang.compiled.ir import MoveKind, Transform
from dexlang.errors import PhysicsError
from dexlang.kinematics import HandModel, KinematicRun, RollingIntegrator, initial_state

try:
    from dexlang.compiler import compile_file
    from dexlang.motion import ScrewPath

    compile_file.__name__  # noqa: B018 - the lazy attribute imports the compiler now
    HAVE_COMPILER = True
except (ImportError, AttributeError):  # the front end is not importable yet
    HAVE_COMPILER = False

ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = sorted(ROOT.glob("programs/*.dex")) + sorted(
    Path(__file__).resolve().parent.glob("programs/*.dex")
)

pytestmark = pytest.mark.skipif(
    not HAVE_COMPILER, reason="dexlang.compiled.compile_file is not importable yet"
)


def run_free_moves(path: Path) -> list[KinematicRun]:
    """Integrate every FREE move of a program along its nominal trajectory (grasp kept while
    consecutive moves share grasp and pose, re-initialised on the pre-selected contacts otherwise).

    A FREE move after a guarded or compliant move starts at that move's *nominal* end, which
    the runtime replaces by where the move actually stopped (a guard stops a descent at the
    table); such a move is skipped when its grasp cannot be reached at the nominal pose.
    """
    program = compile_file(path)
    hand = HandModel.from_def(program.hand)
    runs: list[KinematicRun] = []
    state = None
    grasp_name = None
    after_sensor_move = False
    step = 0
    for move in program.moves:
        traj = move.trajectory
        n = traj.times.size
        if move.kind is not MoveKind.FREE:
            state = None
            after_sensor_move = True
            step += n - 1
            continue
        grasp = program.grasp_of(move)
        start = Transform(traj.positions[0], traj.rotations[0])
        same_pose = (
            state is not None
            and np.allclose(state.object_position, start.position, atol=1e-9)
            and np.allclose(state.object_rotation, start.rotation, atol=1e-9)
        )
        if state is None or grasp_name != move.grasp or not same_pose:
            try:
                state = initial_state(hand, program.object, (start.position, start.rotation), grasp)
            except PhysicsError as err:
                if not after_sensor_move or not err.message.startswith("contact out of reach"):
                    raise
                step += n - 1
                continue
        integ = RollingIntegrator(hand, program.object, grasp)
        run = integ.run(state, ScrewPath(move.motion, start), traj.times, step_offset=step, move=move.index)
        runs.append(run)
        state, grasp_name = run.states[-1], move.grasp
        step = run.last_step
        after_sensor_move = False
    return runs


@pytest.mark.parametrize("path", PROGRAMS, ids=[p.name for p in PROGRAMS])
def test_free_moves_keep_contact_and_roll(path: Path) -> None:
    runs = run_free_moves(path)
    program = compile_file(path)
    first = next((m for m in program.moves if m.kind is MoveKind.FREE), None)
    if first is not None and all(m.kind is MoveKind.FREE for m in program.moves[: first.index]):
        assert runs, "the first FREE move must run"
    for run in runs:
        assert run.max_gap < 1e-6, (path.name, run.move, run.max_gap)
        assert run.max_mismatch < 1e-6 and run.max_normal_error < 1e-6
        assert run.closest_joint_limit.margin >= -1e-9
        for s in run.states:
            assert np.all(np.isfinite(s.q)) and np.all(np.isfinite(s.gamma))
            radius = np.linalg.norm(s.tip_points_finger, axis=1)
            np.testing.assert_allclose(
                np.linalg.norm(s.tip_centers - s.contact_points, axis=1), radius, atol=1e-6
            )
        json.dumps(run.to_steps_json()[:2])


PEG = ROOT / "programs" / "peg_in_hole.dex"


@pytest.mark.skipif(not PEG.is_file(), reason="programs/peg_in_hole.dex not written yet")
def test_sec7_peg_program_nominal_trajectory() -> None:
    """All moves of the sec. 7 program along their nominal paths at the default step, chained.

    The FREE approach must keep the gap below 1e-6 m.  The later moves lower the peg further in
    the hand frame; where that leaves the fingers' reach the run must stop with a clean
    PhysicsError naming step, time and finger (not later than the gap bound allows, never NaN).
    """
    program = compile_file(PEG)
    hand = HandModel.from_def(program.hand)
    first = program.moves[0]
    grasp = program.grasp_of(first)
    state = initial_state(
        hand, program.object, (first.trajectory.positions[0], first.trajectory.rotations[0]), grasp
    )
    integ = RollingIntegrator(hand, program.object, grasp)
    step = 0
    for move in program.moves:
        traj = move.trajectory
        path = ScrewPath(move.motion, Transform(traj.positions[0], traj.rotations[0]))
        try:
            run = integ.run(state, path, traj.times, step_offset=step, move=move.index)
        except PhysicsError as err:
            assert move.kind is not MoveKind.FREE, err.render()
            assert err.finger in hand.finger_names and err.step > step and np.isfinite(err.value)
            assert err.message.startswith(("singular finger", "loss of reach", "joint limit"))
            return
        assert run.max_gap < 1e-6 and run.max_mismatch < 1e-6, (move.index, run.max_gap)
        state, step = run.states[-1], run.last_step


@pytest.mark.skipif(not PEG.is_file(), reason="programs/peg_in_hole.dex not written yet")
def test_stdlib_karlsruhe_hand_reproduces_sec7_closed_forms() -> None:
    from kinematics_testlib import BASE_POSITIONS, BASE_ROTATIONS, karlsruhe_closed_form

    hand = HandModel.from_def(compile_file(PEG).hand)  # `use hands.karlsruhe`
    assert hand.jno == (3, 3, 3)
    np.testing.assert_allclose(hand.tip_radius, 0.010)
    rng = np.random.default_rng(5)
    for _ in range(100):
        q = rng.uniform(-np.pi, np.pi, size=9)
        pos, rot = hand.fingertip_poses(q)
        for i in range(3):
            r_fb, a_fb = karlsruhe_closed_form(q[3 * i : 3 * i + 3])
            np.testing.assert_allclose(
                pos[i], BASE_POSITIONS[i] + BASE_ROTATIONS[i] @ r_fb, rtol=0, atol=1e-12
            )
            np.testing.assert_allclose(rot[i], BASE_ROTATIONS[i] @ a_fb, rtol=0, atol=1e-12)

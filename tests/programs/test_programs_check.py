"""Every shipped ``stdlib/`` and ``programs/`` file checks clean; programs with a ``run``
compile; the stdlib Karlsruhe hand is exactly the report's sec. 7 hand."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dexlang.compiled.ir import FingerDef, Transform
from dexlang.compiler import compile_file
from dexlang.resources import stdlib_dir
from dexlang.semantics import check_file
from dexlang.syntax import ast, parse

ROOT = Path(__file__).resolve().parents[2]
SOURCES = sorted(stdlib_dir().rglob("*.dex")) + sorted((ROOT / "programs").rglob("*.dex"))
RUNNABLE = [p for p in SOURCES if any(isinstance(i, ast.RunAst) for i in parse(p.read_text(), str(p)).items)]


def _id(path: Path) -> str:
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else path.name


def test_there_are_programs() -> None:
    names = {p.name for p in RUNNABLE}
    assert {
        "peg_in_hole.dex",
        "rolling_sphere.dex",
        "light_bulb.dex",
        "table_approach.dex",
        "soft_finger_turn.dex",
    } <= names


@pytest.mark.parametrize("path", SOURCES, ids=_id)
def test_checks_clean(path: Path) -> None:
    check_file(path)


@pytest.mark.parametrize("path", RUNNABLE, ids=_id)
def test_compiles(path: Path) -> None:
    program = compile_file(path)
    assert program.moves
    for move in program.moves:
        assert len(move.trajectory.times) >= 2
        assert move.grasp in program.grasps


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def _tip(finger: FingerDef, angles: list[float]) -> Transform:
    """Forward kinematics of the IR chain: the tip frame in the finger base frame."""
    pos, rot = np.zeros(3), np.eye(3)
    for joint, angle in zip(finger.joints, angles):
        pos, rot = pos + rot @ joint.origin.position, rot @ joint.origin.rotation
        rot = rot @ _rot(joint.axis, angle)
    pos, rot = pos + rot @ finger.tip_origin.position, rot @ finger.tip_origin.rotation
    return Transform(pos, rot)


def _report_tip(th: list[float]) -> Transform:
    """Report sec. 7: b r_f,b and A_f,b of the Karlsruhe finger (l in m)."""
    l1, l2, l3 = 0.020, 0.055, 0.054
    c1, s1 = math.cos(th[0]), math.sin(th[0])
    c2, s2 = math.cos(th[1]), math.sin(th[1])
    c23, s23 = math.cos(th[1] + th[2]), math.sin(th[1] + th[2])
    reach = l3 * c23 + l2 * c2 + l1
    pos = np.array([c1 * reach, s1 * reach, l3 * s23 + l2 * s2])
    rot = np.array([[c1 * c23, -c1 * s23, s1], [s1 * c23, -s1 * s23, -c1], [s23, c23, 0.0]])
    return Transform(pos, rot)


def test_karlsruhe_hand_is_the_report_hand() -> None:
    hand = compile_file(ROOT / "programs" / "peg_in_hole.dex").hand
    s, c = math.sin(math.radians(30)), math.cos(math.radians(30))
    bases = [(0, 0.05, -0.08), (-0.05 * c, -0.05 * s, -0.08), (0.05 * c, -0.05 * s, -0.08)]
    rotations = [
        [[0, -1, 0], [0, 0, 1], [-1, 0, 0]],
        [[0, s, -c], [0, -c, -s], [-1, 0, 0]],
        [[0, s, c], [0, c, -s], [-1, 0, 0]],
    ]
    assert [f.name for f in hand.fingers] == ["f1", "f2", "f3"]
    rng = np.random.default_rng(7)
    for finger, base, rotation in zip(hand.fingers, bases, rotations):
        np.testing.assert_allclose(finger.base.position, base, atol=1e-15)
        np.testing.assert_allclose(finger.base.rotation, rotation, atol=1e-15)
        assert finger.tip_radius == pytest.approx(0.010)
        assert len(finger.joints) == 3
        for _ in range(20):
            th = list(rng.uniform(-1.5, 1.5, 3))
            ours, report = _tip(finger, th), _report_tip(th)
            np.testing.assert_allclose(ours.position, report.position, atol=1e-12)
            np.testing.assert_allclose(ours.rotation, report.rotation, atol=1e-12)


def test_benchmark_program_is_valid(tmp_path: Path) -> None:
    """The benchmark's generated program checks clean (so the benchmark measures real work)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "bench_parse_check", ROOT / "benchmarks" / "language" / "bench_parse_check.py"
    )
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    path = tmp_path / "bench.dex"
    path.write_text(bench.generate(300))
    check_file(path)
    assert 250 <= path.read_text().count("\n") <= 320

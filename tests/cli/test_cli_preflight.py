"""``dex check``'s pre-flight physics (issue 9): without a hand model by default, the first grasp
through the hand model with ``--kinematics``; each problem with its caret, through the CLI."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dexlang.compiler import compile_file
from dexlang.kinematics import HandModel, initial_state

pytestmark = pytest.mark.slow


ROOT = Path(__file__).resolve().parents[2]
PEG = ROOT / "programs" / "peg_in_hole.dex"
PEG_AT = (
    "  at (0, 0, -145) mm                  // its top end 5 mm below the finger bases' plane (z = -80 mm)\n"
)
BENCH = "  table bench at (0, 0, -260) mm normal (0, 0, 1) stiffness 20 N/mm mu 0.5\n"


def dex(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "dexlang", *args], capture_output=True, text=True, cwd=ROOT, timeout=120
    )


def peg_variant(tmp_path: Path, old: str, new: str) -> Path:
    text = PEG.read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / "peg.dex"
    path.write_text(text.replace(old, new), encoding="utf-8")
    (tmp_path / "hands").mkdir(exist_ok=True)
    return path


def test_an_object_inside_a_table_fails_the_check_without_a_hand_model(tmp_path: Path) -> None:
    path = peg_variant(tmp_path, BENCH, BENCH.replace("-260", "-190"))  # the peg's tip is at z = -205 mm
    result = dex("check", str(path))
    assert result.returncode == 1 and result.stdout == ""
    assert result.stderr.splitlines() == [
        f"{path}:27:1: error: the object starts inside 'bench' (part=bench, penetration=15 mm)",
        "    object peg {",
        "    ^^^^^^^^^^^^",
        "hint: place the object at least 15 mm higher (or away from 'bench')",
    ]


@pytest.mark.slow
def test_kinematics_reports_each_fingers_closest_joint_limit() -> None:
    result = dex("check", "--kinematics", str(PEG))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[:2] == [f"ok: {PEG}", "grasp 'tripod' at the object's declared pose: every contact reached"]
    program = compile_file(PEG)
    hand = HandModel.from_def(program.hand, PEG.parent)
    state = initial_state(hand, program.object, program.object.pose, program.grasps["tripod"])
    for line, finger in zip(lines[2:], state.contact_fingers, strict=True):
        found = re.fullmatch(r"  (\w+): closest joint limit (\w+) ([\d.]+) rad away", line)
        assert found is not None, line
        name, joint, shown = found.groups()
        assert name == hand.finger_names[finger]
        q, limits = state.q[hand.joint_slices[finger]], hand.limits[finger]
        margins = np.minimum(q - limits[:, 0], limits[:, 1] - q)
        assert joint == hand.joint_names[finger][int(np.argmin(margins))]
        assert float(shown) == pytest.approx(margins.min(), abs=5e-5)
        assert margins.min() > 0  # the grasp is within the limits


@pytest.mark.slow
def test_kinematics_reports_a_contact_out_of_reach_at_the_contact(tmp_path: Path) -> None:
    path = peg_variant(tmp_path, PEG_AT, "  at (250, 0, -145) mm\n")
    assert dex("check", str(path)).returncode == 0  # no hand model: nothing to say
    result = dex("check", "--kinematics", str(path))
    assert result.returncode == 1 and result.stdout == ""
    head, source, caret, hint = result.stderr.splitlines()
    found = re.fullmatch(
        rf"{re.escape(str(path))}:58:3: error: contact out of reach: within its joint limits the fingertip "
        r"centre stays ([\d.]+) mm away from where this contact needs it \(finger=f1, distance=\1 mm\)",
        head,
    )
    assert found is not None, head
    # f1's base is at (0, 50, -80) mm and the contact needs its tip centre at about (250, 20, -140) mm,
    # 253 mm away; the finger is 129 mm long, so it stays at least 253 - 129 = 124 mm short
    assert float(found.group(1)) >= 124.0
    assert source == "      contact f1 on side(90 deg, 5 mm)  model PF mu 0.4 fmax 10 N"
    assert caret == "      " + "^" * len(source.strip())
    assert hint == "hint: choose a contact point nearer the finger, or move the object towards it"


@pytest.mark.slow
def test_kinematics_reports_a_finger_inside_the_environment(tmp_path: Path) -> None:
    ceiling = "  table ceiling at (0, 0, -82) mm normal (0, 0, -1) stiffness 20 N/mm mu 0.5\n"
    path = peg_variant(tmp_path, BENCH, BENCH + ceiling)  # the finger bases are at z = -80 mm
    result = dex("check", "--kinematics", str(path))
    assert result.returncode == 1
    assert result.stderr.splitlines()[0] == (
        f"{path}:59:3: error: the finger of 'f1' starts inside 'ceiling' with this grasp "
        "(finger=f1, part=ceiling, penetration=2 mm)"
    )


TABLE = ROOT / "programs" / "table_approach.dex"
F2 = "  contact f2 on -y(-12 mm, 0 mm)  model PF mu 0.5 fmax 12 N\n"


def table_variant(tmp_path: Path, f2_x_mm: float) -> Path:
    """``table_approach.dex`` with f2's contact at ``(f2_x_mm, 0)`` on the -y face (f3 is at 12 mm)."""
    text = TABLE.read_text(encoding="utf-8")
    assert F2 in text
    path = tmp_path / "table.dex"
    path.write_text(text.replace(F2, F2.replace("-12 mm", f"{f2_x_mm:g} mm")), encoding="utf-8")
    (tmp_path / "lib").mkdir(exist_ok=True)
    (tmp_path / "lib" / "moves.dex").write_text((TABLE.parent / "lib" / "moves.dex").read_text())
    return path


def test_fingertips_inside_each_other_fail_the_kinematic_check_and_the_run(tmp_path: Path) -> None:
    path = table_variant(tmp_path, 12)  # f2 and f3 at one point: both tips (r = 10 mm) in one place
    expected = [
        f"{path}:27:3: error: the fingertips of 'f2' and 'f3' start inside each other with this grasp "
        "(fingers=f2, f3, overlap=20 mm)",
        "      contact f3 on -y(12 mm, 0 mm)   model PF mu 0.5 fmax 12 N",
        "      ^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^",
        "hint: move the contacts of 'f2' and 'f3' apart: the fingertips overlap by 20 mm",
    ]
    assert dex("check", str(path)).returncode == 0  # no hand model: nothing to say
    check = dex("check", "--kinematics", str(path))
    assert check.returncode == 1 and check.stderr.splitlines() == expected
    run = dex("run", str(path))
    assert run.returncode == 1
    assert run.stderr.splitlines()[0] == expected[0].replace("overlap=20 mm)", "overlap=20 mm, move=0)")

"""``dex show hand``: the printed table against the hand definitions, the workspace against
forward kinematics computed independently (the report's sec. 7 chain; Pinocchio's own frame
placements), and the picture read back (each finger's colour present)."""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from matplotlib.image import imread

from dexlang.colors import finger_color
from dexlang.handview.layout import hand_layout
from dexlang.handview.load import load_hands
from dexlang.handview.workspace import finger_workspace, grid_size
from dexlang.kinematics import HandModel
from dexlang.resources import stdlib_dir

ROOT = Path(__file__).resolve().parents[2]
URDF = stdlib_dir() / "hands" / "urdf" / "four_finger_hand.urdf"


def dex(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "dexlang", *args], cwd=cwd, capture_output=True, text=True, timeout=300
    )


def parse_tables(text: str) -> tuple[dict[str, list[float]], dict[str, list[tuple[str, list[float]]]]]:
    """The finger rows (name -> 8 numbers) and joint rows (finger -> [(joint, 7 numbers)])."""
    fingers: dict[str, list[float]] = {}
    joints: dict[str, list[tuple[str, list[float]]]] = {}
    section, current = None, None
    for line in text.splitlines():
        words = line.replace("|", " ").split()  # (ASCII terminals get '|' box lines)
        if line.startswith("fingers ("):
            section = "fingers"
        elif line.startswith("joints ("):
            section = "joints"
        elif line.startswith("sources ("):
            section = "sources"
        elif section == "fingers" and len(words) == 9 and words[0] != "finger":
            fingers[words[0]] = [float(w) for w in words[1:]]
        elif section == "joints" and len(words) in (8, 9) and words[0] != "finger":
            if len(words) == 9:
                current, words = words[0], words[1:]
            joints.setdefault(current, []).append((words[0], [float(w) for w in words[1:]]))
    return fingers, joints


# ---------------------------------------------------------------------- the report's sec. 7 chain


def rot(axis: str, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return {
        "x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
        "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
    }[axis]


def karlsruhe_tip(base: np.ndarray, a_b: np.ndarray, th: np.ndarray) -> np.ndarray:
    """Report sec. 7: Rz(th1) Tx(l1) Rx(90 deg) Rz(th2) Tx(l2) Rz(th3) Tx(l3), l = 20, 55, 54 mm."""
    l1, l2, l3 = 0.020, 0.055, 0.054
    ex = np.array([1.0, 0.0, 0.0])
    r1 = a_b @ rot("z", th[0])
    r2 = r1 @ rot("x", np.pi / 2) @ rot("z", th[1])
    r3 = r2 @ rot("z", th[2])
    return base + r1 @ ex * l1 + r2 @ ex * l2 + r3 @ ex * l3


@pytest.fixture(scope="module")
def karlsruhe():
    _, (hand,) = load_hands("karlsruhe")
    return hand, HandModel.from_def(hand)


@pytest.fixture(scope="module")
def four_finger():
    path, (hand,) = load_hands("urdf.four_finger")
    return hand, HandModel.from_def(hand, path.parent)


# ---------------------------------------------------------------------- the table


@pytest.mark.slow
def test_the_karlsruhe_table_has_the_definitions_numbers(karlsruhe):
    hand, _ = karlsruhe
    result = dex("show", "hand", "karlsruhe")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("hand karlsruhe (stdlib/hands/karlsruhe.dex): 3 fingers, 9 joints\n")
    assert "base x [mm]" in result.stdout and "min [deg]" in result.stdout and "torque [N*m]" in result.stdout
    fingers, joints = parse_tables(result.stdout)
    assert list(fingers) == ["f1", "f2", "f3"]
    for finger in hand.fingers:
        row = fingers[finger.name]
        a_b = finger.base.rotation
        np.testing.assert_allclose(row[0:3], finger.base.position * 1e3, atol=0.05)
        # the sec. 7 chain at zero angles lies along the base frame's x axis
        np.testing.assert_allclose(row[3:6], a_b[:, 0], atol=5e-4)
        assert row[6] == pytest.approx(129.0)  # l1 + l2 + l3 = 20 + 55 + 54 mm
        assert row[7] == pytest.approx(finger.tip_radius * 1e3) == pytest.approx(10.0)
        names = [name for name, _ in joints[finger.name]]
        assert names == [j.name for j in finger.joints] == ["th1", "th2", "th3"]
        # joint axes at zero: th1 about the base z, th2 and th3 about Rx(90 deg) z
        axes = [a_b[:, 2], a_b @ rot("x", np.pi / 2)[:, 2], a_b @ rot("x", np.pi / 2)[:, 2]]
        for (_, numbers), joint, axis in zip(joints[finger.name], finger.joints, axes, strict=True):
            np.testing.assert_allclose(numbers[0:3], axis, atol=5e-4)
            np.testing.assert_allclose(numbers[3:5], np.rad2deg(joint.limits), atol=0.05)
            np.testing.assert_allclose(numbers[5:7], joint.torque_limits, atol=5e-4)
    # the stdlib file's documented choices, read off the table
    assert [n[3:5] for _, n in joints["f2"]] == [[-60.0, 60.0], [-90.0, 90.0], [-135.0, 135.0]]
    assert all(n[5:7] == [-1.5, 1.5] for rows in joints.values() for _, n in rows)


@pytest.mark.slow
def test_the_urdf_hand_table_has_the_urdf_files_numbers():
    result = dex("show", "hand", "urdf.four_finger")
    assert result.returncode == 0, result.stderr
    fingers, joints = parse_tables(result.stdout)
    assert list(fingers) == ["index", "middle", "ring", "thumb"]
    urdf = {j.get("name"): j for j in ET.parse(URDF).getroot().iter("joint")}
    for name, row in fingers.items():
        base = [float(v) for v in urdf[f"{name}_abduction"].find("origin").get("xyz").split()]
        np.testing.assert_allclose(row[0:3], np.array(base) * 1e3, atol=0.05)
        np.testing.assert_allclose(row[3:6], [0.0, 0.0, -1.0], atol=5e-4)  # the fingers hang down
        assert row[6] == pytest.approx(100.0)  # 10 + 50 + 40 mm (README beside the URDF)
        assert row[7] == pytest.approx(8.0)
        for joint, numbers in joints[name]:
            limit = urdf[joint].find("limit")
            lo, hi, effort = (float(limit.get(k)) for k in ("lower", "upper", "effort"))
            np.testing.assert_allclose(numbers[3:5], np.rad2deg([lo, hi]), atol=0.05)
            np.testing.assert_allclose(numbers[5:7], [-effort, effort], atol=5e-4)
        assert [j for j, _ in joints[name]] == [f"{name}_{k}" for k in ("abduction", "proximal", "distal")]


@pytest.mark.slow
def test_a_placed_urdf_hand_shows_where_it_sits_and_what_the_program_sets():
    result = dex("show", "hand", "programs/urdf_upright_hand.dex")
    assert result.returncode == 0, result.stderr
    fingers, joints = parse_tables(result.stdout)
    for name, azimuth in (("index", 270), ("middle", 150), ("thumb", 30)):  # the URDF's, turned over
        a = np.radians(azimuth)
        np.testing.assert_allclose(fingers[name][0:3], [35 * np.cos(a), 35 * np.sin(a), -45.0], atol=0.05)
        np.testing.assert_allclose(fingers[name][3:6], [0.0, 0.0, -1.0], atol=5e-4)  # +z fingers hang down
        assert fingers[name][6] == pytest.approx(100.0)
    assert [numbers[5:7] for _, numbers in joints["thumb"]] == [[-1.5, 1.5], [-0.2, 0.2], [-1.0, 1.0]]
    table = [line.rstrip() for line in result.stdout[result.stdout.index("sources (") :].splitlines()]
    assert table[0] == "sources (all other values from the URDF file programs/hands/upright_hand.urdf)"
    rows = [line.split(None, 1) for line in table[4:] if line.strip()]  # after the title, header, rule
    assert rows == [
        ["root", "program urdf_upright_hand.dex:10"],
        ["index.tip", "program urdf_upright_hand.dex:12 (in link 'index_distal_link', urdf line 85)"],
        ["middle.tip", "program urdf_upright_hand.dex:13 (in link 'middle_distal_link', urdf line 163)"],
        ["thumb.tip", "program urdf_upright_hand.dex:14 (in link 'thumb_distal_link', urdf line 241)"],
        ["thumb.thumb_proximal.torque", "program urdf_upright_hand.dex:15"],
    ]
    shipped = dex("show", "hand", "urdf.four_finger").stdout
    assert "root    default (the URDF's root link 'palm' is the hand frame)" in shipped


@pytest.mark.slow
def test_a_program_shows_the_hand_it_imports():
    result = dex("show", "hand", "programs/urdf_hand_ball.dex")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("hand four_finger (")
    assert list(parse_tables(result.stdout)[0]) == ["index", "middle", "ring", "thumb"]


@pytest.mark.slow
def test_a_zero_pose_outside_a_range_is_noted(tmp_path):
    source = (ROOT / "stdlib" / "hands" / "karlsruhe.dex").read_text()
    (tmp_path / "bent.dex").write_text(source.replace("limits [-135, 135] deg", "limits [10, 135] deg", 1))
    result = dex("show", "hand", str(tmp_path / "bent.dex"))
    assert result.returncode == 0, result.stderr
    assert (
        "note: finger f1: 0 deg is outside the range of joint(s) th3; the zero pose is the "
        "definition's reference pose, not a reachable one"
    ) in result.stdout
    assert "note: finger f2" not in result.stdout


@pytest.mark.slow
def test_an_ascii_terminal_gets_the_same_table():
    result = subprocess.run(
        [sys.executable, "-m", "dexlang", "show", "hand", "karlsruhe"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONIOENCODING": "ascii"},
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.isascii()
    assert parse_tables(result.stdout) == parse_tables(dex("show", "hand", "karlsruhe").stdout)


@pytest.mark.slow
def test_usage_and_program_errors(tmp_path):
    typo = dex("show", "hand", "karlsruh")
    assert typo.returncode == 2
    assert typo.stderr.startswith(
        "error: no stdlib hand 'karlsruh' and no such file (did you mean 'karlsruhe'?)\n"
    )
    unknown = dex("show", "hand", "shadow")
    assert unknown.returncode == 2
    assert "error: no stdlib hand 'shadow' and no such file (stdlib hands: karlsruhe, urdf.four_finger)" in (
        unknown.stderr
    )
    assert dex("show", "hand", "missing.dex").stderr.startswith("error: no such file: missing.dex")
    (tmp_path / "none.dex").write_text("const a = 3 mm\n")
    none = dex("show", "hand", str(tmp_path / "none.dex"))
    assert none.returncode == 2 and "none.dex defines no hand and imports none" in none.stderr
    (tmp_path / "bad.dex").write_text("use hands.karlsruhe\nconst a = 3 mm + 2 s\n")
    bad = dex("show", "hand", str(tmp_path / "bad.dex"))
    assert bad.returncode == 1 and "bad.dex:2:" in bad.stderr and "^" in bad.stderr
    few = dex("show", "hand", "karlsruhe", "--samples", "1")
    assert few.returncode == 2 and "--samples 1: give at least 2 configurations per finger" in few.stderr
    (tmp_path / "file").write_text("")
    plot = dex("show", "hand", "karlsruhe", "--plot", str(tmp_path / "file"))
    assert plot.returncode == 2 and "not a folder" in plot.stderr
    for result in (typo, unknown, none, bad, few, plot):
        assert "Traceback" not in result.stderr


# ---------------------------------------------------------------------- layout and workspace


def test_the_layout_matches_the_report_chain(karlsruhe):
    hand, model = karlsruhe
    layout = hand_layout(model)
    for finger, seen in zip(hand.fingers, layout.fingers, strict=True):
        tip = karlsruhe_tip(finger.base.position, finger.base.rotation, np.zeros(3))
        np.testing.assert_allclose(seen.tip, tip, atol=1e-12)
        np.testing.assert_allclose(seen.base, finger.base.position, atol=1e-12)
        assert seen.chain.shape == (4, 3) and seen.zero_outside == ()


def test_the_karlsruhe_workspace_is_the_report_chain_over_the_joint_ranges(karlsruhe):
    hand, model = karlsruhe
    for i, finger in enumerate(hand.fingers):
        cloud = finger_workspace(model, i, samples=1331)
        assert grid_size(3, 1331) == 11 and cloud.points.shape == (1331, 3)
        limits = np.array([j.limits for j in finger.joints])
        # the grid spans each joint's range, both limits included
        np.testing.assert_allclose(cloud.configurations.min(axis=0), limits[:, 0])
        np.testing.assert_allclose(cloud.configurations.max(axis=0), limits[:, 1])
        expected = np.array(
            [karlsruhe_tip(finger.base.position, finger.base.rotation, th) for th in cloud.configurations]
        )
        np.testing.assert_allclose(cloud.points, expected, atol=1e-12)
        # every point is within the finger's length of its base; the stretched finger (0 is on
        # the odd grid of the symmetric ranges) reaches it
        distance = np.linalg.norm(cloud.points - finger.base.position, axis=1)
        assert distance.max() == pytest.approx(0.129) and np.all(distance <= 0.129 + 1e-12)


def test_the_urdf_workspace_matches_pinocchios_frame_placements(four_finger):
    _, model = four_finger
    data = model.model.createData()
    for i in range(model.fno):
        cloud = finger_workspace(model, i, samples=300)
        assert len(cloud.points) == grid_size(3, 300) ** 3 == 216
        for angles, point in zip(cloud.configurations[::7], cloud.points[::7], strict=True):
            q = np.zeros(model.nq)
            q[model.joint_slices[i]] = angles
            pin.framesForwardKinematics(model.model, data, q)
            np.testing.assert_allclose(point, data.oMf[model.tip_frame_ids[i]].translation, atol=1e-12)


# ---------------------------------------------------------------------- the picture


def _finger_pixels(image: np.ndarray, rgb: tuple[int, int, int]) -> tuple[int, int]:
    """(opaque pixels of exactly ``rgb``, pixels of ``rgb`` blended alone over white)."""
    pixels = np.round(image[..., :3] * 255.0)
    colour = np.array(rgb, dtype=float)
    exact = int(np.all(np.abs(pixels - colour) <= 1.0, axis=-1).sum())
    # a lighter shade of the colour: white + a (colour - white), one a for all channels
    white = 255.0 - pixels
    wanted = 255.0 - colour
    a = white @ wanted / (wanted @ wanted)
    residual = np.linalg.norm(white - a[..., None] * wanted, axis=-1)
    shades = int(((a > 0.1) & (a < 0.9) & (residual < 6.0)).sum())
    return exact, shades


@pytest.mark.slow
def test_the_picture_shows_every_finger_and_its_workspace(tmp_path):
    result = dex("show", "hand", "karlsruhe", "--plot", str(tmp_path / "figs"))
    assert result.returncode == 0, result.stderr
    path = tmp_path / "figs" / "hand_karlsruhe.png"
    assert f"wrote {path}" in result.stdout
    image = imread(path)
    assert image.shape[0] > 400 and image.shape[1] > 800
    for i in range(3):
        exact, shades = _finger_pixels(image, finger_color(i))
        assert exact > 200, (i, exact)  # the zero pose, opaque
        assert shades > 3000, (i, shades)  # the workspace cloud, light
    # no colour of a fourth finger: the hand has three
    assert _finger_pixels(image, finger_color(3))[0] == 0

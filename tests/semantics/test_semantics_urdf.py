"""URDF hands are checked before Pinocchio reads them: size, XML, numbers, tree, finger chains,
each problem at the ``from urdf`` clause with the URDF line (issue 10); the program's placement
of a URDF hand (``root``, a finger's ``offset`` and ``rotation``, ``joint NAME { torque .. }``)
is read with units and golden errors, and says where each value came from (issue 14)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest

from dexlang.errors import SourceErrors
from dexlang.limits import MAX_URDF_JOINTS, MAX_URDF_LINKS, MAX_URDF_SIZE
from dexlang.semantics import check_file, check_path

LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


def chain_urdf(n: int, *, joint: str = "revolute", limit: str = LIMIT, origin: str = "0 0 -0.01") -> str:
    """A palm and a chain of ``n`` links, one element a line: the palm on line 3, the links on
    lines 4 to n + 3, then joint ``j0`` on line n + 4 ..."""
    links = ['<link name="palm"/>'] + [f'<link name="l{i}"/>' for i in range(n)]
    joints = [
        f'<joint name="j{i}" type="{joint}"><parent link="{"palm" if i == 0 else f"l{i - 1}"}"/>'
        f'<child link="l{i}"/><origin xyz="{origin}" rpy="0 0 0"/><axis xyz="1 0 0"/>{limit}</joint>'
        for i in range(n)
    ]
    return '<?xml version="1.0"?>\n<robot name="r">\n' + "\n".join(links + joints) + "\n</robot>\n"


def errors_of(tmp_path: Path, urdf: str | bytes, tip: str = "l0") -> list[str]:
    """The rendered errors of a hand over this URDF (finger f tipped at ``tip``)."""
    target = tmp_path / "h.urdf"
    target.write_bytes(urdf if isinstance(urdf, bytes) else urdf.encode())
    source = tmp_path / "hand.dex"
    source.write_text(f'hand h from urdf "h.urdf" {{ finger f tip_frame "{tip}" radius 5 mm }}\n')
    try:
        check_file(source)
    except SourceErrors as exc:
        return [e.render().replace(str(tmp_path) + os.sep, "") for e in exc.errors]
    return []


def message(tmp_path: Path, urdf: str | bytes, tip: str = "l0") -> str:
    (rendered,) = errors_of(tmp_path, urdf, tip)
    return rendered.splitlines()[0]


def test_a_good_chain_checks(tmp_path: Path) -> None:
    assert errors_of(tmp_path, chain_urdf(3), tip="l2") == []


def test_problems_of_the_file_are_shown_at_the_from_urdf_clause(tmp_path: Path) -> None:
    (rendered,) = errors_of(tmp_path, chain_urdf(2, origin="nan 0 0"))
    assert rendered.splitlines() == [
        "hand.dex:1:18: error: the URDF file 'h.urdf' cannot be used: line 6: <origin xyz=\"nan 0 0\">: "
        "every number must be finite and at most 1e12 in size",
        '    hand h from urdf "h.urdf" { finger f tip_frame "l0" radius 5 mm }',
        "                     ^^^^^^^^",
    ]


@pytest.mark.parametrize(
    ("urdf", "problem"),
    [
        (chain_urdf(1, origin="1e400 0 0"), 'line 5: <origin xyz="1e400 0 0">: every number must be finite'),
        (chain_urdf(1, origin="1 2"), 'line 5: <origin xyz="1 2"> must hold 3 numbers'),
        (chain_urdf(1, origin="a b c"), 'line 5: <origin xyz="a b c"> must hold 3 numbers'),
        (chain_urdf(1, limit=LIMIT.replace('"-1"', '"nan"')), 'line 5: <limit lower="nan">: every number'),
        (chain_urdf(1, limit=LIMIT.replace('"1" effort', '"1e400" effort')), '<limit upper="1e400">'),
        (
            chain_urdf(1, limit=LIMIT.replace('effort="1"', 'effort="-1"')),
            '<limit effort="-1"> must not be neg',
        ),
        (chain_urdf(1, limit=""), "line 5: the revolute joint 'j0' needs a <limit>"),
        (chain_urdf(1, limit='<limit lower="0" upper="1"/>'), "the <limit> of joint 'j0' needs effort and"),
        (
            chain_urdf(1, joint="spiral"),
            "line 5: joint 'j0' has type 'spiral'; URDF joint types are revolute,",
        ),
        (chain_urdf(1).replace('name="r"', ""), 'line 2: the root element must be <robot name="...">'),
        (
            chain_urdf(1).replace('<child link="l0"/>', '<child link="zz"/>'),
            "names a child link 'zz' that is",
        ),
        (chain_urdf(1).replace("</robot>", '<link name="x"/></robot>'), "one root link, not 2 (palm, x)"),
        (
            chain_urdf(1).replace('<axis xyz="1 0 0"/>', '<axis xyz="0 0 0"/>'),
            "the axis of joint 'j0' is zero",
        ),
        (chain_urdf(1).replace("</robot>", ""), "it is not well-formed XML (no element found at line 7)"),
        (chain_urdf(1).replace('"l0"/>', '"l0"/><link name="l0"/>', 1), "a second link named 'l0'"),
    ],
)
def test_what_urdfdom_would_refuse_or_get_wrong_is_named_with_its_line(
    tmp_path: Path, urdf: str, problem: str
) -> None:
    first = message(tmp_path, urdf)
    assert first.startswith("hand.dex:1:18: error: the URDF file 'h.urdf' cannot be used: ")
    assert problem in first


@pytest.mark.parametrize("links", [1000, 4000])
def test_long_chains_are_refused_before_pinocchio_sees_them(tmp_path: Path, links: int) -> None:
    """A 4,000-link chain crashed Pinocchio, a 1,000-link chain asked for over 10 GB."""
    start = time.perf_counter()
    assert message(tmp_path, chain_urdf(links)).endswith(f"it has more than {MAX_URDF_LINKS} links")
    assert time.perf_counter() - start < 5


def test_many_movable_joints_are_refused(tmp_path: Path) -> None:
    urdf = chain_urdf(MAX_URDF_JOINTS + 1)
    assert message(tmp_path, urdf).endswith(f"it has more than {MAX_URDF_JOINTS} movable joints")
    fixed = chain_urdf(MAX_URDF_JOINTS + 10, joint="fixed", limit="")  # fixed joints are not counted
    assert message(tmp_path, fixed).endswith(
        "error: finger 'f' has no joints: only fixed joints lead to link 'l0'"
    )


def test_a_chain_at_the_joint_limit_is_accepted(tmp_path: Path) -> None:
    assert errors_of(tmp_path, chain_urdf(MAX_URDF_JOINTS), tip=f"l{MAX_URDF_JOINTS - 1}") == []


def test_entities_are_never_expanded(tmp_path: Path) -> None:
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP-SECRET")
    xxe = f'<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM "file://{secret}">]>\n<robot name="&x;"/>'
    laughs = (
        '<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;">]><robot/>'
    )
    for urdf in (xxe, laughs):
        first = message(tmp_path, urdf)
        assert first.endswith("line 2: a URDF file may not have a DOCTYPE (entities are not read)")
        assert "TOP-SECRET" not in first


def test_the_file_must_be_a_small_regular_file(tmp_path: Path) -> None:
    assert message(tmp_path, b"<robot " + b" " * MAX_URDF_SIZE + b"/>").endswith(
        f"cannot be used: it is larger than {MAX_URDF_SIZE:,} bytes"
    )
    (tmp_path / "hand.dex").write_text(
        'hand h from urdf "/dev/zero" { finger f tip_frame "l0" radius 5 mm }\n'
    )
    with pytest.raises(SourceErrors, match="'/dev/zero' cannot be used: it is not a regular file"):
        check_file(tmp_path / "hand.dex")
    (tmp_path / "hand.dex").write_text(
        f'hand h from urdf "{"x" * 300}.urdf" {{ finger f tip_frame "l" radius 5 mm }}\n'
    )
    with pytest.raises(SourceErrors, match="a name in the path is too long \\(305 characters; at most 255"):
        check_file(tmp_path / "hand.dex")


@pytest.mark.parametrize(
    ("urdf", "tip", "problem"),
    [
        (
            chain_urdf(2, joint="fixed", limit=""),
            "l1",
            "finger 'f' has no joints: only fixed joints lead to link 'l1'",
        ),
        (
            chain_urdf(1, joint="continuous", limit=""),
            "l0",
            "joint 'j0' of finger 'f' is continuous (URDF line 5); a finger's joints must be revolute or prismatic",
        ),
        (
            chain_urdf(1, limit=LIMIT.replace('"-1"', '"0.5"').replace('upper="1"', 'upper="0.5"')),
            "l0",
            "joint 'j0' of finger 'f' has the limits [0.5, 0.5] (URDF line 5); they must satisfy lower < upper",
        ),
    ],
)
def test_finger_chains_are_checked_at_the_finger(tmp_path: Path, urdf: str, tip: str, problem: str) -> None:
    """Fingers without joints and equal joint limits failed in run without a place."""
    column = len('hand h from urdf "h.urdf" { finger f tip_frame ') + 1
    assert message(tmp_path, urdf, tip) == f"hand.dex:1:{column}: error: {problem}"


def test_fingers_may_not_share_joints(tmp_path: Path) -> None:
    (tmp_path / "h.urdf").write_text(chain_urdf(2))
    (tmp_path / "hand.dex").write_text(
        'hand h from urdf "h.urdf" {\n  finger a tip_frame "l0" radius 5 mm\n  finger b tip_frame "l1" radius 5 mm\n}\n'
    )
    with pytest.raises(SourceErrors) as info:
        check_file(tmp_path / "hand.dex")
    (err,) = info.value.errors
    assert (err.span.line, err.message) == (
        3,
        "fingers 'a' and 'b' share joint 'j0' (URDF line 6); each finger must be a branch of its own from the palm",
    )


# ---------------------------------------------------------------------- placing a URDF hand


def placed_errors(tmp_path: Path, body: str) -> list[str]:
    """The rendered errors of a hand over a 3-link chain (joints j0, j1, j2 on URDF lines
    7-9) whose block is ``body``."""
    (tmp_path / "h.urdf").write_text(chain_urdf(3))
    (tmp_path / "hand.dex").write_text('hand h from urdf "h.urdf" {\n' + body + "}\n")
    try:
        check_file(tmp_path / "hand.dex")
    except SourceErrors as exc:
        return [e.render().replace(str(tmp_path) + os.sep, "") for e in exc.errors]
    return []


def test_a_placed_hand_holds_its_root_tips_torques_and_sources(tmp_path: Path) -> None:
    body = (
        "  root at (0, 0, 10) mm rotation 90 deg about (0, 0, 1)\n"
        '  finger f tip_frame "l1" radius 5 mm offset (0, 0, 5) mm rotation 90 deg about (0, 1, 0)\n'
        "  joint j1 { torque [-0.2, 0.3] N*m }\n"
    )
    assert placed_errors(tmp_path, body) == []
    analysis = check_path(tmp_path / "hand.dex", compile_mode=False)
    hand = analysis.defs.hands["h"]
    np.testing.assert_allclose(hand.urdf_root.position, [0.0, 0.0, 0.010])
    np.testing.assert_allclose(hand.urdf_root.rotation, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    (finger,) = hand.fingers
    np.testing.assert_allclose(finger.tip_origin.position, [0.0, 0.0, 0.005])
    np.testing.assert_allclose(finger.tip_origin.rotation, [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], atol=1e-15)
    assert finger.tip_radius == pytest.approx(0.005)
    assert hand.urdf_torque == {"j1": (-0.2, 0.3)}
    assert hand.sources == {
        "urdf": str(tmp_path.resolve() / "h.urdf"),
        "root": "program hand.dex:2",
        "f.tip": "program hand.dex:3 (in link 'l1', urdf line 5)",
        "f.tip_radius": "program hand.dex:3",
        "f.j0.limits": "urdf line 7",
        "f.j0.torque": "urdf line 7 (effort)",
        "f.j1.limits": "urdf line 8",
        "f.j1.torque": "program hand.dex:4",
    }
    (tmp_path / "plain.dex").write_text('hand p from urdf "h.urdf" { finger f tip_frame "l0" radius 5 mm }\n')
    plain = check_path(tmp_path / "plain.dex", compile_mode=False).defs.hands["p"]
    assert plain.sources["root"] == "default (the URDF's root link 'palm' is the hand frame)"
    assert plain.sources["f.tip"] == "urdf line 4 (link 'l0')"
    np.testing.assert_array_equal(plain.urdf_root.as_matrix(), np.eye(4))
    assert plain.urdf_torque == {}


PLACEMENT_ERRORS: dict[str, tuple[str, str]] = {
    "root_dimension": (
        '  root at (0, 0, 10) deg\n  finger f tip_frame "l1" radius 5 mm\n',
        "hand.dex:2:11: error: the root position must be a vector of lengths (mm), not a vector of angles (deg)\n"
        "      root at (0, 0, 10) deg\n"
        "              ^^^^^^^^^^^^^^",
    ),
    "at_without_root": (
        '  at (0, 0, 10) mm\n  finger f tip_frame "l1" radius 5 mm\n',
        "hand.dex:2:3: error: unexpected 'at'; expected 'finger', 'joint', 'root', 'sensors' or '}'\n"
        "      at (0, 0, 10) mm\n"
        "      ^^\n"
        "hint: place a URDF hand's root link with 'root at (x, y, z) mm rotation ANGLE about AXIS'",
    ),
    "root_twice": (
        '  root at (0, 0, 10) mm\n  finger f tip_frame "l1" radius 5 mm\n  root rotation 90 deg about (0, 0, 1)\n',
        "hand.dex:4:3: error: the root is placed twice\n"
        "      root rotation 90 deg about (0, 0, 1)\n"
        "      ^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^\n"
        "hint: first placed at line 2; give 'at' and 'rotation' in one 'root'",
    ),
    "root_not_a_rotation": (
        '  root rotation [[1, 0, 0], [0, 2, 0], [0, 0, 1]]\n  finger f tip_frame "l1" radius 5 mm\n',
        "hand.dex:2:17: error: the root rotation is not a rotation matrix\n"
        "      root rotation [[1, 0, 0], [0, 2, 0], [0, 0, 1]]\n"
        "                    ^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^\n"
        "hint: the rows must be unit length, mutually orthogonal, with determinant +1",
    ),
    "no_radius": (
        '  finger f tip_frame "l1" offset (0, 0, 5) mm\n',
        "hand.dex:2:10: error: finger 'f' needs 'radius'\n"
        '      finger f tip_frame "l1" offset (0, 0, 5) mm\n'
        "             ^\n"
        "hint: add e.g. 'radius 8 mm'",
    ),
    "radius_twice": (
        '  finger f tip_frame "l1" radius 5 mm radius 6 mm\n',
        "hand.dex:2:39: error: 'radius' is given twice\n"
        '      finger f tip_frame "l1" radius 5 mm radius 6 mm\n'
        "                                          ^^^^^^\n"
        "hint: first given at line 2",
    ),
    "offset_dimension": (
        '  finger f tip_frame "l1" radius 5 mm offset (0, 0, 5) N\n',
        "hand.dex:2:46: error: the tip offset of 'f' must be a vector of lengths (mm), not a vector of forces (N)\n"
        '      finger f tip_frame "l1" radius 5 mm offset (0, 0, 5) N\n'
        "                                                 ^^^^^^^^^^^",
    ),
    "offset_scalar": (
        '  finger f tip_frame "l1" radius 5 mm offset 5 mm\n',
        "hand.dex:2:46: error: the tip offset of 'f' must be a vector (x, y, z), not a length (mm)\n"
        '      finger f tip_frame "l1" radius 5 mm offset 5 mm\n'
        "                                                 ^^^^\n"
        "hint: write it as (0, 0, 1) mm",
    ),
    "tip_rotation_twice": (
        '  finger f tip_frame "l1" radius 5 mm rotation 90 deg about (0, 1, 0) rotation 10 deg about (1, 0, 0)\n',
        "hand.dex:2:71: error: the tip rotation of 'f' is given twice\n"
        '      finger f tip_frame "l1" radius 5 mm rotation 90 deg about (0, 1, 0) rotation 10 deg about (1, 0, 0)\n'
        "                                                                          ^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^\n"
        "hint: first given at line 2",
    ),
    "finger_twice": (
        '  finger f tip_frame "l1" radius 5 mm\n  finger f tip_frame "l2" radius 5 mm\n',
        "hand.dex:3:10: error: finger 'f' is defined twice\n"
        '      finger f tip_frame "l2" radius 5 mm\n'
        "             ^\n"
        "hint: first defined at line 2",
    ),
    "joint_unknown": (
        '  finger f tip_frame "l1" radius 5 mm\n  joint j9 { torque [-1, 1] N*m }\n',
        "hand.dex:3:9: error: the URDF has no joint 'j9'\n"
        "      joint j9 { torque [-1, 1] N*m }\n"
        "            ^^\n"
        "hint: the fingers' joints are j0, j1",
    ),
    "joint_typo": (
        '  finger f tip_frame "l2" radius 5 mm\n  joint jj1 { torque [-1, 1] N*m }\n',
        "hand.dex:3:9: error: the URDF has no joint 'jj1'\n"
        "      joint jj1 { torque [-1, 1] N*m }\n"
        "            ^^^\n"
        "hint: did you mean 'j1'?",
    ),
    "joint_of_no_finger": (
        '  finger f tip_frame "l1" radius 5 mm\n  joint j2 { torque [-1, 1] N*m }\n',
        "hand.dex:3:9: error: joint 'j2' (URDF line 9) is not a joint of any finger of this hand\n"
        "      joint j2 { torque [-1, 1] N*m }\n"
        "            ^^\n"
        "hint: torque limits apply to the joints from the root to a finger's tip_frame",
    ),
    "joint_axis": (
        '  finger f tip_frame "l1" radius 5 mm\n  joint j1 { axis (0, 0, 1) torque [-1, 1] N*m }\n',
        "hand.dex:3:14: error: the axis of joint 'j1' comes from the URDF\n"
        "      joint j1 { axis (0, 0, 1) torque [-1, 1] N*m }\n"
        "                 ^^^^\n"
        "hint: a URDF hand's joint takes only its torque limits, e.g. 'torque [-0.5, 0.5] N*m'",
    ),
    "joint_without_torque": (
        '  finger f tip_frame "l1" radius 5 mm\n  joint j1 { }\n',
        "hand.dex:3:9: error: joint 'j1' needs 'torque'\n"
        "      joint j1 { }\n"
        "            ^^\n"
        "hint: add e.g. 'torque [-0.5, 0.5] N*m'",
    ),
    "torque_dimension": (
        '  finger f tip_frame "l1" radius 5 mm\n  joint j1 { torque [-1, 1] N }\n',
        "hand.dex:3:21: error: the torque limits of joint 'j1' must be an interval of moments (N*mm), "
        "not a list of forces (N)\n"
        "      joint j1 { torque [-1, 1] N }\n"
        "                        ^^^^^^^^^",
    ),
    "torque_order": (
        '  finger f tip_frame "l1" radius 5 mm\n  joint j1 { torque [1, -1] N*m }\n',
        "hand.dex:3:21: error: the torque limits of joint 'j1': the interval [1000 N*mm, -1000 N*mm] is not ordered\n"
        "      joint j1 { torque [1, -1] N*m }\n"
        "                        ^^^^^^^^^^^\n"
        "hint: write [-1000 N*mm, 1000 N*mm]",
    ),
    "joint_twice": (
        '  finger f tip_frame "l1" radius 5 mm\n  joint j1 { torque [-1, 1] N*m }\n  joint j1 { torque [-2, 2] N*m }\n',
        "hand.dex:4:9: error: joint 'j1' is given twice\n"
        "      joint j1 { torque [-2, 2] N*m }\n"
        "            ^^\n"
        "hint: first given at line 3",
    ),
    "joint_property": (
        '  finger f tip_frame "l1" radius 5 mm\n  joint j1 { torque [-1, 1] N*m mass 5 g }\n',
        "hand.dex:3:33: error: a URDF hand's joint has no property 'mass'\n"
        "      joint j1 { torque [-1, 1] N*m mass 5 g }\n"
        "                                    ^^^^\n"
        "hint: a URDF hand's joint takes: torque",
    ),
}


@pytest.mark.parametrize("case", PLACEMENT_ERRORS)
def test_placing_a_urdf_hand_has_golden_errors(tmp_path: Path, case: str) -> None:
    body, expected = PLACEMENT_ERRORS[case]
    assert placed_errors(tmp_path, body) == [expected]


def test_independent_placement_errors_are_all_reported(tmp_path: Path) -> None:
    body = (
        "  root at (0, 0, 10) deg\n"
        '  finger f tip_frame "l1" offset (0, 0, 5) mm\n'
        "  joint j9 { torque [-1, 1] N*m }\n"
    )
    heads = [e.splitlines()[0] for e in placed_errors(tmp_path, body)]
    assert heads == [
        "hand.dex:2:11: error: the root position must be a vector of lengths (mm), not a vector of angles (deg)",
        "hand.dex:3:10: error: finger 'f' needs 'radius'",
        "hand.dex:4:9: error: the URDF has no joint 'j9'",
    ]

"""URDF hands are checked before Pinocchio reads them: size, XML, numbers, tree, finger chains,
each problem at the ``from urdf`` clause with the URDF line (issue 10)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from dexlang.errors import SourceErrors
from dexlang.limits import MAX_URDF_JOINTS, MAX_URDF_LINKS, MAX_URDF_SIZE
from dexlang.semantics import check_file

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

"""Checking a URDF hand's file before Pinocchio (urdfdom) ever reads it.

urdfdom reports bad numbers and structure on standard error without a place, and Pinocchio
crashes on very long chains; so a URDF hand is read here first, with expat, and refused with a
message naming the URDF line, which the checker puts under the ``from urdf`` clause:

* the file: a regular file of at most :data:`~dexlang.limits.MAX_URDF_SIZE` bytes, well-formed
  XML without a ``DOCTYPE`` (no entities are ever expanded), a ``<robot name=...>`` root;
* its size: at most :data:`~dexlang.limits.MAX_URDF_LINKS` links and
  :data:`~dexlang.limits.MAX_URDF_JOINTS` movable joints;
* every number urdfdom reads (origins, axes, limits, inertials, geometry, colours): the right
  count of finite values, each at most :data:`~dexlang.limits.MAX_MAGNITUDE` in size;
  masses not negative, axes not zero;
* the tree: unique link and joint names, joint types urdfdom knows, ``<limit>`` on revolute and
  prismatic joints, parents and children that exist, one root, every link reachable from it.

:meth:`UrdfTree.chain` gives a finger's joints (root to tip) for the finger checks of
:mod:`dexlang.semantics.definitions` (a finger needs joints, each with ``lower < upper``).
"""

from __future__ import annotations

import math
import stat
from pathlib import Path
from xml.parsers import expat

from msgspec import Struct, field

from dexlang.errors import DexError
from dexlang.limits import MAX_MAGNITUDE, MAX_URDF_JOINTS, MAX_URDF_LINKS, MAX_URDF_SIZE

__all__ = ["UrdfProblem", "UrdfJoint", "UrdfTree", "read_urdf", "JOINT_TYPES", "FINGER_JOINT_TYPES"]

#: Joint types urdfdom reads.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: Joint types a finger's chain may hold (one bounded coordinate each, as the hand model needs).
FINGER_JOINT_TYPES = ("revolute", "prismatic")

#: Numeric attributes per element (inside a ``<link>`` or ``<joint>``) and how many values each
#: holds (:data:`_NOT_NEGATIVE`: those that must not be negative).
_NUMBERS: dict[str, dict[str, int]] = {
    "origin": {"xyz": 3, "rpy": 3},
    "axis": {"xyz": 3},
    "limit": {"lower": 1, "upper": 1, "effort": 1, "velocity": 1},
    "safety_controller": {"soft_lower_limit": 1, "soft_upper_limit": 1, "k_position": 1, "k_velocity": 1},
    "calibration": {"rising": 1, "falling": 1},
    "dynamics": {"damping": 1, "friction": 1},
    "mimic": {"multiplier": 1, "offset": 1},
    "mass": {"value": 1},
    "inertia": {"ixx": 1, "ixy": 1, "ixz": 1, "iyy": 1, "iyz": 1, "izz": 1},
    "box": {"size": 3},
    "cylinder": {"radius": 1, "length": 1},
    "capsule": {"radius": 1, "length": 1},
    "sphere": {"radius": 1},
    "mesh": {"scale": 3},
    "color": {"rgba": 4},
}
_NOT_NEGATIVE = {("mass", "value"), ("limit", "effort"), ("limit", "velocity")}
_LIMIT_TEXT = f"{MAX_MAGNITUDE:.0e}".replace("e+", "e")


class UrdfProblem(DexError):
    """What is wrong with a URDF file (the checker reports it at the ``from urdf`` clause)."""


class UrdfJoint(Struct):
    """A ``<joint>``: its name, type, parent and child links, limits (rad or m), effort
    (N·m or N) and line."""

    name: str
    type: str
    parent: str = ""
    child: str = ""
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 0.0
    has_limit: bool = False
    line: int = 0


class UrdfTree(Struct):
    """The links (name -> line) and joints of a checked URDF file."""

    links: dict[str, int] = field(default_factory=dict)
    joints: dict[str, UrdfJoint] = field(default_factory=dict)

    @property
    def root(self) -> str:
        """The root link (the tree is checked: exactly one link is no joint's child)."""
        children = {joint.child for joint in self.joints.values()}
        return next(name for name in self.links if name not in children)

    def chain(self, link: str) -> list[UrdfJoint]:
        """The joints from the root down to ``link`` (fixed ones included; the tree is checked,
        so the walk up ends at the root)."""
        parents = {joint.child: joint for joint in self.joints.values()}
        out: list[UrdfJoint] = []
        while link in parents:
            joint = parents[link]
            out.append(joint)
            link = joint.parent
        out.reverse()
        return out


def read_urdf(path: Path) -> UrdfTree:
    """Read and check the URDF file ``path``; :class:`UrdfProblem` says what is wrong,
    :class:`OSError` when it cannot be read."""
    mode = path.stat().st_mode
    if not stat.S_ISREG(mode):
        raise UrdfProblem("it is not a regular file")
    with path.open("rb") as stream:
        data = stream.read(MAX_URDF_SIZE + 1)
    if len(data) > MAX_URDF_SIZE:
        raise UrdfProblem(f"it is larger than {MAX_URDF_SIZE:,} bytes")
    tree = _Reader().read(data)
    _check_tree(tree)
    return tree


class _Reader:
    """An expat pass over the file, building the tree and checking numbers as it goes."""

    def __init__(self) -> None:
        self.tree = UrdfTree()
        self.path: list[str] = []
        self.joint: UrdfJoint | None = None
        self.movable = 0
        self.parser = expat.ParserCreate()
        self.parser.StartDoctypeDeclHandler = self._doctype
        self.parser.StartElementHandler = self._start
        self.parser.EndElementHandler = self._end

    def read(self, data: bytes) -> UrdfTree:
        try:
            self.parser.Parse(data, True)
        except expat.ExpatError as exc:
            reason = expat.ErrorString(exc.code)
            raise UrdfProblem(f"it is not well-formed XML ({reason} at line {exc.lineno})") from None
        if not self.tree.links:
            raise UrdfProblem("it has no <link>")
        return self.tree

    @property
    def line(self) -> int:
        return int(self.parser.CurrentLineNumber)

    def _doctype(self, *args: object) -> None:
        raise UrdfProblem(f"line {self.line}: a URDF file may not have a DOCTYPE (entities are not read)")

    def _start(self, tag: str, attrs: dict[str, str]) -> None:
        depth = len(self.path)
        self.path.append(tag)
        if depth == 0:
            if tag != "robot" or not attrs.get("name"):
                raise UrdfProblem(f'line {self.line}: the root element must be <robot name="...">')
        elif depth == 1 and tag == "link":
            self._link(attrs)
        elif depth == 1 and tag == "joint":
            self._joint(attrs)
        elif depth >= 2 and self.path[1] in ("link", "joint"):
            self._numbers(tag, attrs)
            if depth == 2 and self.joint is not None:
                self._joint_part(tag, attrs)

    def _end(self, tag: str) -> None:
        self.path.pop()
        if len(self.path) == 1:
            self.joint = None

    def _named(self, kind: str, attrs: dict[str, str], table: dict) -> str:
        name = attrs.get("name", "")
        if not name:
            raise UrdfProblem(f"line {self.line}: a <{kind}> without a name")
        if name in table:
            raise UrdfProblem(f"line {self.line}: a second {kind} named '{name}'")
        return name

    def _link(self, attrs: dict[str, str]) -> None:
        name = self._named("link", attrs, self.tree.links)
        if len(self.tree.links) >= MAX_URDF_LINKS:
            raise UrdfProblem(f"it has more than {MAX_URDF_LINKS} links")
        self.tree.links[name] = self.line

    def _joint(self, attrs: dict[str, str]) -> None:
        name = self._named("joint", attrs, self.tree.joints)
        kind = attrs.get("type", "")
        if kind not in JOINT_TYPES:
            raise UrdfProblem(
                f"line {self.line}: joint '{name}' has type '{kind}'; URDF joint types are {', '.join(JOINT_TYPES)}"
            )
        if kind != "fixed":
            self.movable += 1
            if self.movable > MAX_URDF_JOINTS:
                raise UrdfProblem(f"it has more than {MAX_URDF_JOINTS} movable joints")
        self.joint = self.tree.joints[name] = UrdfJoint(name, kind, line=self.line)

    def _joint_part(self, tag: str, attrs: dict[str, str]) -> None:
        joint = self.joint
        assert joint is not None
        if tag in ("parent", "child"):
            setattr(joint, tag, attrs.get("link", ""))
        elif tag == "limit":
            joint.has_limit = True
            joint.lower = float(attrs.get("lower", "0"))
            joint.upper = float(attrs.get("upper", "0"))
            joint.effort = float(attrs.get("effort", "0"))
            if "effort" not in attrs or "velocity" not in attrs:
                raise UrdfProblem(
                    f"line {self.line}: the <limit> of joint '{joint.name}' needs effort and velocity"
                )
        elif tag == "axis" and "xyz" in attrs and not any(float(v) for v in attrs["xyz"].split()):
            raise UrdfProblem(f"line {self.line}: the axis of joint '{joint.name}' is zero")

    def _numbers(self, tag: str, attrs: dict[str, str]) -> None:
        for attr, count in _NUMBERS.get(tag, {}).items():
            if attr in attrs:
                self._check_number(tag, attr, attrs[attr], count)

    def _check_number(self, tag: str, attr: str, text: str, count: int) -> None:
        parts = text.split()
        where = f'line {self.line}: <{tag} {attr}="{text[:40]}">'
        try:
            values = [float(p) for p in parts]
        except ValueError:
            values = []
        if len(values) != count:
            raise UrdfProblem(f"{where} must hold {count} number{'s' if count > 1 else ''}")
        if not all(math.isfinite(v) and abs(v) <= MAX_MAGNITUDE for v in values):
            raise UrdfProblem(f"{where}: every number must be finite and at most {_LIMIT_TEXT} in size")
        if (tag, attr) in _NOT_NEGATIVE and values[0] < 0:
            raise UrdfProblem(f"{where} must not be negative")


def _check_tree(tree: UrdfTree) -> None:
    """Joints link existing links into one tree."""
    children: set[str] = set()
    for joint in tree.joints.values():
        for role in ("parent", "child"):
            link = getattr(joint, role)
            if link not in tree.links:
                raise UrdfProblem(
                    f"line {joint.line}: joint '{joint.name}' names a {role} link '{link}' that is not defined"
                )
        if joint.child in children:
            raise UrdfProblem(f"line {joint.line}: link '{joint.child}' is the child of two joints")
        children.add(joint.child)
        if joint.type in ("revolute", "prismatic") and not joint.has_limit:
            raise UrdfProblem(f"line {joint.line}: the {joint.type} joint '{joint.name}' needs a <limit>")
    roots = [name for name in tree.links if name not in children]
    if len(roots) != 1:
        raise UrdfProblem(f"it must have one root link, not {len(roots)} ({', '.join(roots[:5])})")
    below: dict[str, list[str]] = {}
    for joint in tree.joints.values():
        below.setdefault(joint.parent, []).append(joint.child)
    reached, todo = {roots[0]}, [roots[0]]
    while todo:
        for child in below.get(todo.pop(), []):
            if child not in reached:
                reached.add(child)
                todo.append(child)
    lost = [name for name in tree.links if name not in reached]
    if lost:
        raise UrdfProblem(
            f"line {tree.links[lost[0]]}: link '{lost[0]}' is not connected to the root '{roots[0]}'"
        )

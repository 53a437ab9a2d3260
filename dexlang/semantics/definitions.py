"""Resolving hands, objects, environment parts and grasps into the IR's definitions.

Every reader records its errors and carries on, so that one run reports all independent
problems; a definition with errors is left out of the result.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import TypeVar

import numpy as np

from dexlang.compiled.ir import (
    ContactDef,
    FingerDef,
    GraspDef,
    HandDef,
    HoleBlock,
    JointDef,
    ObjectDef,
    ShapeKind,
    TablePlane,
    Transform,
)
from dexlang.contacts import contact_model, contact_model_names
from dexlang.dimensions import ANGLE, DIMENSIONLESS, FORCE, LENGTH, LINEAR_STIFFNESS, MASS, MOMENT, Dim
from dexlang.errors import SourceSpan
from dexlang.paths import path_problem
from dexlang.rotations import rotation_between
from dexlang.semantics.evaluate import did_you_mean
from dexlang.semantics.model import Definitions, Diagnostics
from dexlang.semantics.units import Quantity
from dexlang.semantics.urdf import FINGER_JOINT_TYPES, UrdfJoint, UrdfProblem, UrdfTree, read_urdf
from dexlang.semantics.values import Values, fmt
from dexlang.syntax import ast

__all__ = ["SENSOR_KINDS", "SURFACES", "DefinitionReader", "urdf_sources"]

#: What a hand can measure (``sensors`` in a hand; all four when not declared).
SENSOR_KINDS = ("object_wrench", "contact_force", "joint_torque", "object_position")

#: Contact surfaces per object shape, with the dimensions of their two parameters.
SURFACES: dict[ShapeKind, dict[str, tuple[Dim, Dim]]] = {
    ShapeKind.SPHERE: {"sphere": (ANGLE, ANGLE)},
    ShapeKind.ELLIPSOID: {"ellipsoid": (ANGLE, ANGLE)},
    ShapeKind.CYLINDER: {"side": (ANGLE, LENGTH), "top": (LENGTH, LENGTH), "bottom": (LENGTH, LENGTH)},
    ShapeKind.BOX: {f: (LENGTH, LENGTH) for f in ("+x", "-x", "+y", "-y", "+z", "-z")},
}

_SHAPE_PROPS = {
    ShapeKind.SPHERE: ("radius",),
    ShapeKind.CYLINDER: ("radius", "length"),
    ShapeKind.BOX: ("size",),
    ShapeKind.ELLIPSOID: ("semi_axes",),
}
_OBJECT_PROPS = ("mass", "com", "at")
_JOINT_PROPS = ("axis", "limits", "torque")
_TABLE_PROPS = ("at", "normal", "stiffness", "mu")
_HOLE_PROPS = ("at", "axis", "diameter", "depth", "chamfer", "stiffness", "mu", "size")
_CONTACT_PROPS = ("model", "mu", "mu_n", "fmax")
#: The components of a hole's ``error`` (hole frame): the insertion simulator's plane.
HOLE_ERROR_AXES = ("x", "z", "phi_y")


#: A finger of either kind of hand (:meth:`DefinitionReader._unique`).
_F = TypeVar("_F", ast.FingerAst, ast.UrdfFingerAst)


def _compose(a: Transform, b: Transform) -> Transform:
    return Transform(a.position + a.rotation @ b.position, a.rotation @ b.rotation)


class DefinitionReader:
    """Reads definition ASTs into IR objects, reporting errors into ``diag``."""

    def __init__(self, diag: Diagnostics, defs: Definitions) -> None:
        self.diag = diag
        self.defs = defs
        self.v = Values(diag)

    @property
    def scope(self) -> Mapping[str, Quantity]:
        """The constants expressions in definitions may use."""
        return self.defs.consts

    # ------------------------------------------------------------------ properties
    def props(self, props: tuple[ast.Prop, ...], allowed: tuple[str, ...], owner: str) -> dict[str, ast.Prop]:
        """Properties by key; unknown and repeated keys are errors."""
        found: dict[str, ast.Prop] = {}
        for prop in props:
            key = prop.key.name
            if key not in allowed:
                hint = did_you_mean(key, allowed) or f"{owner} takes: {', '.join(allowed)}"
                self.diag.error(f"{owner} has no property '{key}'", prop.key.span, hint)
            elif key in found:
                self.diag.error(
                    f"'{key}' is given twice", prop.key.span, f"first given at line {found[key].span.line}"
                )
            else:
                found[key] = prop
        return found

    def _need(
        self, found: dict[str, ast.Prop], key: str, owner: str, span: SourceSpan, example: str
    ) -> ast.Prop | None:
        prop = found.get(key)
        if prop is None:
            self.diag.error(f"{owner} needs '{key}'", span, f"add e.g. '{key} {example}'")
        return prop

    @staticmethod
    def _expr(prop: ast.Prop) -> ast.Expr:
        """The value of a property other than ``model`` (the grammar gives those an Expr)."""
        assert not isinstance(prop.value, ast.Ident)
        return prop.value

    def _scalar(self, prop: ast.Prop | None, dim: Dim, what: str, **kw: bool) -> float | None:
        if prop is None:
            return None
        return self.v.scalar(self._expr(prop), self.scope, dim, what, **kw)

    def _vector(self, prop: ast.Prop | None, dim: Dim, what: str, **kw: bool) -> np.ndarray | None:
        if prop is None:
            return None
        return self.v.vector(self._expr(prop), self.scope, dim, what, **kw)

    def _interval(self, prop: ast.Prop | None, dim: Dim, what: str) -> tuple[float, float] | None:
        if prop is None:
            return None
        return self.v.interval(self._expr(prop), self.scope, dim, what)

    # ------------------------------------------------------------------ hands
    def hand(self, node: ast.HandAst) -> HandDef | None:
        """A hand with explicit finger chains."""
        fingers: list[FingerDef] = []
        ok = True
        if not node.fingers:
            self.diag.error(f"hand '{node.name.name}' has no fingers", node.name.span)
            ok = False
        unique = self._unique(node.fingers)
        ok = ok and len(unique) == len(node.fingers)
        for finger in unique:
            built = self.finger(finger)
            ok = ok and built is not None
            if built is not None:
                fingers.append(built)
        sensors = self.sensors(node.sensors)
        if not ok or sensors is None:
            return None
        return HandDef(node.name.name, tuple(fingers), sensors=sensors, span=node.span)

    def sensors(self, decl: tuple[ast.Ident, ...] | None) -> tuple[str, ...] | None:
        """The declared sensors (all of them when none are declared)."""
        if decl is None:
            return SENSOR_KINDS
        ok = True
        for ident in decl:
            if ident.name not in SENSOR_KINDS:
                hint = did_you_mean(ident.name, SENSOR_KINDS) or f"sensors are: {', '.join(SENSOR_KINDS)}"
                self.diag.error(f"unknown sensor '{ident.name}'", ident.span, hint)
                ok = False
        return tuple(dict.fromkeys(i.name for i in decl)) if ok else None

    def finger(self, node: ast.FingerAst) -> FingerDef | None:
        """A finger: base, joint chain and fingertip."""
        name = node.name.name
        bases = [i for i in node.items if isinstance(i, ast.Base)]
        tips = [i for i in node.items if isinstance(i, ast.Tip)]
        ok = True
        if len(bases) != 1:
            self.diag.error(
                f"finger '{name}' needs exactly one 'base', found {len(bases)}",
                bases[1].span if len(bases) > 1 else node.name.span,
                "add e.g. 'base at (0, 50, -80) mm rotation [[1,0,0],[0,1,0],[0,0,1]]'",
            )
            ok = False
        if len(tips) != 1:
            self.diag.error(
                f"finger '{name}' needs exactly one 'tip', found {len(tips)}",
                tips[1].span if len(tips) > 1 else node.name.span,
                "end the chain with 'tip hemisphere radius 10 mm'",
            )
            ok = False
        elif node.items[-1] is not tips[0]:
            self.diag.error(
                "nothing may follow the fingertip in a finger's chain",
                node.items[node.items.index(tips[0]) + 1].span,
            )
            ok = False
        base = self.base(bases[0], name) if len(bases) == 1 else None
        chain = self.chain(node, name)
        radius = (
            self.v.scalar(tips[0].radius, self.scope, LENGTH, "the fingertip radius", positive=True)
            if len(tips) == 1
            else None
        )
        if not ok or base is None or chain is None or radius is None:
            return None
        joints, tip_origin = chain
        return FingerDef(name, base, joints, tip_origin, radius, span=node.span)

    def base(self, node: ast.Base, finger: str) -> Transform | None:
        """A finger's base transform."""
        position = self.v.vector(node.position, self.scope, LENGTH, f"the base of '{finger}'")
        rotation = (
            np.eye(3)
            if node.rotation is None
            else self.v.rotation(node.rotation, self.scope, f"the base rotation of '{finger}'")
        )
        if position is None or rotation is None:
            return None
        return Transform(position, rotation)

    def chain(self, node: ast.FingerAst, finger: str) -> tuple[tuple[JointDef, ...], Transform] | None:
        """Joints with their origins (fixed elements since the previous joint) and the tip origin."""
        joints: list[JointDef] = []
        seen: dict[str, int] = {}
        fixed = Transform.identity()
        ok = True
        for item in node.items:
            if isinstance(item, ast.Link):
                step = self.link(item, finger)
                ok = ok and step is not None
                fixed = _compose(fixed, step) if step is not None else fixed
            elif isinstance(item, ast.Turn):
                rot = self.v.rotation(item.rotation, self.scope, f"a turn in '{finger}'")
                ok = ok and rot is not None
                if rot is not None:
                    fixed = _compose(fixed, Transform(np.zeros(3), rot))
            elif isinstance(item, ast.JointAst):
                if item.name.name in seen:
                    self.diag.error(
                        f"joint '{item.name.name}' is defined twice in '{finger}'",
                        item.name.span,
                        f"first defined at line {seen[item.name.name]}",
                    )
                    ok = False
                seen[item.name.name] = item.span.line
                joint = self.joint(item, fixed)
                ok = ok and joint is not None
                if joint is not None:
                    joints.append(joint)
                fixed = Transform.identity()
        if not seen:
            self.diag.error(
                f"finger '{finger}' has no joints",
                node.name.span,
                "add e.g. 'joint th1 { axis (0, 0, 1) limits [-90, 90] deg torque [-0.5, 0.5] N*m }'",
            )
            ok = False
        return (tuple(joints), fixed) if ok else None

    def link(self, node: ast.Link, finger: str) -> Transform | None:
        """A fixed translation: a length along x, or a vector."""
        q = self.v.eval(node.value, self.scope)
        if q is None:
            return None
        if q.kind == "scalar":
            length = self.v.scalar(node.value, self.scope, LENGTH, f"a link of '{finger}'")
            return None if length is None else Transform(np.array([length, 0.0, 0.0]), np.eye(3))
        offset = self.v.vector(node.value, self.scope, LENGTH, f"a link of '{finger}'")
        return None if offset is None else Transform(offset, np.eye(3))

    def joint(self, node: ast.JointAst, origin: Transform) -> JointDef | None:
        """A revolute joint with its origin."""
        owner = f"joint '{node.name.name}'"
        found = self.props(node.props, _JOINT_PROPS, "a joint")
        axis = self._vector(
            self._need(found, "axis", owner, node.name.span, "(0, 0, 1)"),
            DIMENSIONLESS,
            f"the axis of {owner}",
            unit=True,
        )
        limits = self._interval(
            self._need(found, "limits", owner, node.name.span, "[-90, 90] deg"),
            ANGLE,
            f"the limits of {owner}",
        )
        torque = self._interval(
            self._need(found, "torque", owner, node.name.span, "[-0.5, 0.5] N*m"),
            MOMENT,
            f"the torque limits of {owner}",
        )
        if axis is None or limits is None or torque is None:
            return None
        return JointDef(node.name.name, origin, axis, limits, torque)

    def urdf_hand(self, node: ast.UrdfHandAst) -> HandDef | None:
        """A hand from a URDF file, checked (:mod:`dexlang.semantics.urdf`) before Pinocchio
        reads it; the fingertip frames must be links of it, each at the end of a chain of
        bounded joints of its own.  The program places it: ``root`` (the root link in ``C_h``),
        each finger's ``offset`` and ``rotation`` (``C_f`` in its tip link) and ``joint NAME {
        torque .. }`` (limits that replace the URDF's effort); :func:`urdf_sources` records
        where each value came from."""
        tree = self._urdf_tree(node)
        if tree is None:
            return None
        fingers, frames, ok = [], [], True
        owners: dict[str, str] = {}
        for finger in self._unique(node.fingers):
            if finger.tip_frame not in tree.links:
                hint = did_you_mean(finger.tip_frame, tree.links)
                self.diag.error(f"the URDF has no link '{finger.tip_frame}'", finger.tip_frame_span, hint)
                ok = False
            elif not self._urdf_chain(tree, finger, owners):
                ok = False
            built = self.urdf_finger(finger)
            if built is None:
                ok = False
                continue
            fingers.append(built)
            frames.append(finger.tip_frame)
        ok = ok and len(fingers) == len(node.fingers)
        if not node.fingers:
            self.diag.error(
                f"hand '{node.name.name}' names no fingertip frames",
                node.name.span,
                'add e.g. finger ff tip_frame "fftip" radius 8 mm',
            )
            ok = False
        root = self.urdf_root(node)
        torque = self.urdf_torque(node, tree, owners if ok else None)
        sensors = self.sensors(node.sensors)
        if not ok or root is None or torque is None or sensors is None:
            return None
        path = self._urdf_path(node)
        return HandDef(
            node.name.name,
            tuple(fingers),
            urdf=str(path),
            urdf_tip_frames=tuple(frames),
            sensors=sensors,
            span=node.span,
            urdf_root=root,
            urdf_torque={name: limits for name, (limits, _) in torque.items()},
            sources=urdf_sources(node, tree, path, {name: span for name, (_, span) in torque.items()}),
        )

    def _unique(self, fingers: tuple[_F, ...]) -> list[_F]:
        """The fingers whose names are not taken by an earlier one (each repeat is an error)."""
        first: dict[str, ast.Ident] = {}
        out = []
        for finger in fingers:
            name = finger.name.name
            if name in first:
                self.diag.error(
                    f"finger '{name}' is defined twice",
                    finger.name.span,
                    f"first defined at line {first[name].span.line}",
                )
                continue
            first[name] = finger.name
            out.append(finger)
        return out

    def urdf_finger(self, node: ast.UrdfFingerAst) -> FingerDef | None:
        """A URDF hand's finger: its tip radius and ``C_f`` in its tip link (``offset`` and
        ``rotation``, both optional: the link frame is ``C_f``)."""
        name = node.name.name
        found = self.props(node.props, ("radius", "offset"), "a URDF finger")
        radius = self._scalar(
            self._need(found, "radius", f"finger '{name}'", node.name.span, "8 mm"),
            LENGTH,
            "the fingertip radius",
            positive=True,
        )
        offset = self._vector(found.get("offset"), LENGTH, f"the tip offset of '{name}'")
        rotation = self._single_rotation(node.rotations, f"the tip rotation of '{name}'")
        if radius is None or ("offset" in found and offset is None) or rotation is None:
            return None
        tip = Transform(np.zeros(3) if offset is None else offset, rotation)
        return FingerDef(name, Transform.identity(), (), tip, radius, span=node.span)

    def _single_rotation(self, rotations: tuple[ast.Rotation, ...], what: str) -> np.ndarray | None:
        """The one ``rotation`` of a clause list (the identity when there is none)."""
        if len(rotations) > 1:
            self.diag.error(
                f"{what} is given twice", rotations[1].span, f"first given at line {rotations[0].span.line}"
            )
            return None
        return self.v.rotation(rotations[0], self.scope, what) if rotations else np.eye(3)

    def urdf_root(self, node: ast.UrdfHandAst) -> Transform | None:
        """Where the URDF's root link sits in ``C_h`` (``root at P [rotation R]``; without a
        ``root`` clause the root link is the hand frame)."""
        if len(node.roots) > 1:
            self.diag.error(
                "the root is placed twice",
                node.roots[1].span,
                f"first placed at line {node.roots[0].span.line}; give 'at' and 'rotation' in one 'root'",
            )
            return None
        if not node.roots:
            return Transform.identity()
        root = node.roots[0]
        position = (
            np.zeros(3)
            if root.position is None
            else self.v.vector(root.position, self.scope, LENGTH, "the root position")
        )
        rotation = self._single_rotation((root.rotation,) if root.rotation else (), "the root rotation")
        if position is None or rotation is None:
            return None
        return Transform(position, rotation)

    def urdf_torque(
        self, node: ast.UrdfHandAst, tree: UrdfTree, owners: dict[str, str] | None
    ) -> dict[str, tuple[tuple[float, float], SourceSpan]] | None:
        """The ``joint NAME { torque [lo, hi] N*m }`` overrides: URDF joint -> (limits N·m, where
        given).  Each names a joint of one of the fingers (``owners``: joint -> finger, None when
        the fingers have errors and the joints are not checked against them) once, and gives
        nothing but ``torque``: a URDF joint's axis and limits are the URDF's."""
        out: dict[str, tuple[tuple[float, float], SourceSpan]] = {}
        first: dict[str, int] = {}
        ok = True
        for joint in node.joints:
            name = joint.name.name
            if name in first:
                self.diag.error(
                    f"joint '{name}' is given twice", joint.name.span, f"first given at line {first[name]}"
                )
                ok = False
                continue
            first[name] = joint.span.line
            limits = self._urdf_joint_torque(joint, tree, owners)
            if limits is None:
                ok = False
            else:
                out[name] = (limits, joint.span)
        return out if ok else None

    def _urdf_joint_torque(
        self, node: ast.JointAst, tree: UrdfTree, owners: dict[str, str] | None
    ) -> tuple[float, float] | None:
        """The torque limits one ``joint`` override gives, or None (errors reported)."""
        name = node.name.name
        ok = self._urdf_joint_known(node.name, tree, owners)
        for prop in node.props:
            if prop.key.name in ("axis", "limits"):
                self.diag.error(
                    f"the {prop.key.name} of joint '{name}' comes from the URDF",
                    prop.key.span,
                    "a URDF hand's joint takes only its torque limits, e.g. 'torque [-0.5, 0.5] N*m'",
                )
                ok = False
        rest = tuple(p for p in node.props if p.key.name not in ("axis", "limits"))
        found = self.props(rest, ("torque",), "a URDF hand's joint")
        torque = self._interval(
            self._need(found, "torque", f"joint '{name}'", node.name.span, "[-0.5, 0.5] N*m"),
            MOMENT,
            f"the torque limits of joint '{name}'",
        )
        return torque if ok and len(found) == len(rest) else None

    def _urdf_joint_known(self, ident: ast.Ident, tree: UrdfTree, owners: dict[str, str] | None) -> bool:
        """The joint an override names is a joint of one of the hand's fingers."""
        name = ident.name
        joint = tree.joints.get(name)
        if joint is None:
            movable = [j.name for j in tree.joints.values() if j.type != "fixed"]
            hint = did_you_mean(name, owners or movable)
            if hint is None and owners:
                hint = f"the fingers' joints are {', '.join(owners)}"
            self.diag.error(f"the URDF has no joint '{name}'", ident.span, hint)
            return False
        if owners is None or name in owners:
            return True
        message = (
            f"joint '{name}' is fixed (URDF line {joint.line}); it has no torque to limit"
            if joint.type == "fixed"
            else f"joint '{name}' (URDF line {joint.line}) is not a joint of any finger of this hand"
        )
        self.diag.error(
            message, ident.span, "torque limits apply to the joints from the root to a finger's tip_frame"
        )
        return False

    @staticmethod
    def _urdf_path(node: ast.UrdfHandAst) -> Path:
        return (Path(node.span.file).resolve().parent / node.path).resolve()

    def _urdf_tree(self, node: ast.UrdfHandAst) -> UrdfTree | None:
        """The checked tree of the hand's URDF file, or None (reported at the file name)."""
        problem, hint = path_problem(node.path), None
        try:
            tree = read_urdf(self._urdf_path(node)) if problem is None else None
        except OSError as exc:
            problem = f"cannot read the URDF file '{node.path}': {exc.strerror or exc}"
            hint = "the path is relative to this source file"
        except UrdfProblem as exc:
            problem = f"the URDF file '{node.path}' cannot be used: {exc}"
        if problem is not None:
            self.diag.error(problem, node.path_span, hint)
            return None
        return tree

    def _urdf_chain(self, tree: UrdfTree, finger: ast.UrdfFingerAst, owners: dict[str, str]) -> bool:
        """Check the joints leading to a finger's tip: at least one, each revolute or prismatic
        with ``lower < upper``, none shared with another finger (``owners``: joint -> finger)."""
        name = finger.name.name
        joints = [j for j in tree.chain(finger.tip_frame) if j.type != "fixed"]
        problems = (_joint_problem(joint, name, owners) for joint in joints)
        problem = (
            f"finger '{name}' has no joints: only fixed joints lead to link '{finger.tip_frame}'"
            if not joints
            else next((p for p in problems if p is not None), None)
        )
        if problem is not None:
            self.diag.error(problem, finger.tip_frame_span)
        return problem is None

    # ------------------------------------------------------------------ objects
    def object(self, node: ast.ObjectAst) -> ObjectDef | None:
        """The object: shape, dimensions, mass, centre of mass and start pose."""
        owner = f"object '{node.name.name}'"
        if len(node.shapes) != 1:
            where = node.shapes[1].span if node.shapes else node.name.span
            self.diag.error(
                f"{owner} needs exactly one shape, found {len(node.shapes)}",
                where,
                "shapes: sphere, cylinder, box, ellipsoid",
            )
            return None
        shape = ShapeKind(node.shapes[0].name)
        allowed = _SHAPE_PROPS[shape] + _OBJECT_PROPS
        found = self.props(node.props, allowed, f"a {shape.value} object")
        dims = self._shape_dims(shape, found, owner, node.name.span)
        mass = self._scalar(
            self._need(found, "mass", owner, node.name.span, "50 g"), MASS, "the mass", positive=True
        )
        com = self._vector(found.get("com"), LENGTH, "the centre of mass")
        at = self._vector(
            self._need(found, "at", owner, node.name.span, "(0, 0, -160) mm"), LENGTH, "the object position"
        )
        rotation: np.ndarray | None = np.eye(3)
        if len(node.rotations) > 1:
            self.diag.error("the rotation is given twice", node.rotations[1].span)
            return None
        if node.rotations:
            rotation = self.v.rotation(node.rotations[0], self.scope, "the object rotation")
        if dims is None or mass is None or at is None or rotation is None or ("com" in found and com is None):
            return None
        radius, length, half_extents = dims
        return ObjectDef(
            node.name.name,
            shape,
            mass,
            np.zeros(3) if com is None else com,
            Transform(at, rotation),
            radius=radius,
            length=length,
            half_extents=half_extents,
            span=node.span,
        )

    def _shape_dims(
        self, shape: ShapeKind, found: dict[str, ast.Prop], owner: str, span: SourceSpan
    ) -> tuple[float | None, float | None, np.ndarray | None] | None:
        """The shape's ``(radius, length, half_extents)``, each None where the shape has none
        (see :class:`~dexlang.compiled.ir.ObjectDef`); None after an error."""
        if shape in (ShapeKind.SPHERE, ShapeKind.CYLINDER):
            radius = self._scalar(
                self._need(found, "radius", owner, span, "10 mm"), LENGTH, "the radius", positive=True
            )
            if shape == ShapeKind.SPHERE:
                return None if radius is None else (radius, None, None)
            length = self._scalar(
                self._need(found, "length", owner, span, "120 mm"), LENGTH, "the length", positive=True
            )
            return None if radius is None or length is None else (radius, length, None)
        key = "size" if shape == ShapeKind.BOX else "semi_axes"
        vec = self._vector(
            self._need(found, key, owner, span, "(40, 30, 20) mm"), LENGTH, f"the {key}", positive=True
        )
        if vec is None:
            return None
        return None, None, vec / 2 if shape == ShapeKind.BOX else vec

    # ------------------------------------------------------------------ environment
    def env_part(self, node: ast.EnvPartAst) -> TablePlane | HoleBlock | None:
        """A table or a hole block."""
        if node.kind.name == "table":
            return self.table(node)
        return self.hole(node)

    def table(self, node: ast.EnvPartAst) -> TablePlane | None:
        """A table plane."""
        owner = f"table '{node.name.name}'"
        found = self.props(node.props, _TABLE_PROPS, "a table")
        at = self._vector(
            self._need(found, "at", owner, node.name.span, "(0, 0, -300) mm"), LENGTH, "the table position"
        )
        normal = self._vector(found.get("normal"), DIMENSIONLESS, "the table normal", unit=True)
        stiffness = self._scalar(
            self._need(found, "stiffness", owner, node.name.span, "10 N/mm"),
            LINEAR_STIFFNESS,
            "the stiffness",
            positive=True,
        )
        mu = self._scalar(
            self._need(found, "mu", owner, node.name.span, "0.5"),
            DIMENSIONLESS,
            "the friction coefficient mu",
            positive=True,
        )
        if at is None or stiffness is None or mu is None or ("normal" in found and normal is None):
            return None
        normal = np.array([0.0, 0.0, 1.0]) if normal is None else normal
        return TablePlane(node.name.name, at, normal, stiffness, mu, span=node.span)

    def hole(self, node: ast.EnvPartAst) -> HoleBlock | None:
        """A block with a chamfered hole."""
        owner = f"hole '{node.name.name}'"
        props, chamfer_angle = self._pair_chamfer(node.props)
        found = self.props(props, _HOLE_PROPS, "a hole")
        at = self._vector(
            self._need(found, "at", owner, node.name.span, "(0, 0, -250) mm"), LENGTH, "the hole position"
        )
        axis = self._vector(found.get("axis"), DIMENSIONLESS, "the hole axis", unit=True)
        diameter = self._scalar(
            self._need(found, "diameter", owner, node.name.span, "18.4 mm"),
            LENGTH,
            "the diameter",
            positive=True,
        )
        depth = self._scalar(
            self._need(found, "depth", owner, node.name.span, "40 mm"), LENGTH, "the depth", positive=True
        )
        width = self._scalar(found.get("chamfer"), LENGTH, "the chamfer width", nonnegative=True)
        angle = self._chamfer_angle(chamfer_angle)
        stiffness = self._scalar(
            self._need(found, "stiffness", owner, node.name.span, "50 N/mm"),
            LINEAR_STIFFNESS,
            "the stiffness",
            positive=True,
        )
        mu = self._scalar(
            self._need(found, "mu", owner, node.name.span, "0.2"),
            DIMENSIONLESS,
            "the friction coefficient mu",
            positive=True,
        )
        size = self._vector(found.get("size"), LENGTH, "the block size")
        optional_ok = all(
            found.get(k) is None or v is not None
            for k, v in (("axis", axis), ("chamfer", width), ("size", size))
        )
        if (
            at is None
            or diameter is None
            or depth is None
            or stiffness is None
            or mu is None
            or angle is None
            or not optional_ok
        ):
            return None
        if size is not None and (np.any(size <= 0) or size[0] <= diameter or size[1] <= diameter):
            self.diag.error(
                "the block must be larger than the hole's diameter in x and y", found["size"].span
            )
            return None
        error = self.hole_error(node)
        if error is None:
            return None
        axis = np.array([0.0, 0.0, 1.0]) if axis is None else axis
        half = size / 2 if size is not None else np.array([2 * diameter, 2 * diameter, depth])
        pose = Transform(at, rotation_between(np.array([0.0, 0.0, 1.0]), axis))
        return HoleBlock(
            node.name.name,
            pose,
            diameter,
            depth,
            width or 0.0,
            angle,
            half,
            stiffness,
            mu,
            span=node.span,
            error=error,
        )

    def hole_error(self, node: ast.EnvPartAst) -> dict[str, float] | None:
        """A hole's ``error x .., z .., phi_y ..``: where the real hole lies, as the peg's error.

        The insertion simulator is planar (the hole's x-z plane, tilt about y), so only ``x``,
        ``z`` and ``phi_y`` exist; the others are refused here rather than dropped later."""
        if len(node.errors) > 1:
            self.diag.error(
                "a hole's 'error' is given twice", node.errors[1].span, "give every component in one 'error'"
            )
            return None
        error: dict[str, float] = {}
        ok = True
        for entry in node.errors[0].entries if node.errors else ():
            name = entry.name.name
            if name not in HOLE_ERROR_AXES:
                hint = (
                    "the insertion simulator is planar: a hole's error has x, z (lengths) and phi_y "
                    "(an angle), in the hole frame"
                )
                self.diag.error(f"a hole's error has no component '{name}'", entry.name.span, hint)
                ok = False
            elif name in error:
                self.diag.error(f"'{name}' is given twice", entry.name.span)
                ok = False
            else:
                dim = ANGLE if name.startswith("phi") else LENGTH
                value = self.v.scalar(entry.value, self.scope, dim, f"the error {name}")
                ok = ok and value is not None
                if value is not None:
                    error[name] = value
        return error if ok else None

    def _pair_chamfer(self, props: tuple[ast.Prop, ...]) -> tuple[tuple[ast.Prop, ...], ast.Prop | None]:
        """Split off the ``at ANGLE`` that directly follows ``chamfer WIDTH``."""
        out: list[ast.Prop] = []
        angle: ast.Prop | None = None
        for i, prop in enumerate(props):
            prev = props[i - 1] if i else None
            if (
                prop.key.name == "at"
                and prev is not None
                and prev.key.name == "chamfer"
                and not isinstance(prop.value, ast.Ident)
            ):
                q = self.v.eval(prop.value, self.scope)
                if q is not None and q.dim == ANGLE:
                    angle = prop
                    continue
            out.append(prop)
        return tuple(out), angle

    def _chamfer_angle(self, prop: ast.Prop | None) -> float | None:
        if prop is None:
            return math.radians(45.0)
        angle = self._scalar(prop, ANGLE, "the chamfer angle", positive=True)
        if angle is not None and angle >= math.pi / 2:
            self.diag.error(f"the chamfer angle must be below 90 deg, got {fmt(angle, ANGLE)}", prop.span)
            return None
        return angle

    # ------------------------------------------------------------------ grasps
    def grasp(self, node: ast.GraspAst) -> GraspDef | None:
        """A grasp: its contacts, each finger at most once."""
        hand, obj = self.defs.hand, self.defs.object
        contacts: list[ContactDef] = []
        used: dict[str, ast.Ident] = {}
        ok = bool(node.contacts)
        if node.name.name == "best":
            self.diag.error(
                "'best' cannot name a grasp",
                node.name.span,
                "in a task, 'grasp best of A, B' lets the grasp planner choose; call this grasp otherwise",
            )
            ok = False
        if not node.contacts:
            self.diag.error(f"grasp '{node.name.name}' has no contacts", node.name.span)
        for contact in node.contacts:
            finger = contact.finger
            if finger.name in used:
                self.diag.error(
                    f"finger '{finger.name}' is used twice in grasp '{node.name.name}'",
                    finger.span,
                    f"first used at line {used[finger.name].span.line}",
                )
                ok = False
            used[finger.name] = finger
            if hand is not None and finger.name not in [f.name for f in hand.fingers]:
                names = [f.name for f in hand.fingers]
                hint = (
                    did_you_mean(finger.name, names) or f"hand '{hand.name}' has fingers {', '.join(names)}"
                )
                self.diag.error(f"hand '{hand.name}' has no finger '{finger.name}'", finger.span, hint)
                ok = False
            built = self.contact(contact, obj)
            ok = ok and built is not None
            if built is not None:
                contacts.append(built)
        return GraspDef(node.name.name, tuple(contacts), span=node.span) if ok else None

    def contact(self, node: ast.ContactAst, obj: ObjectDef | None) -> ContactDef | None:
        """A contact: surface point, model and friction."""
        found = self.props(node.props, _CONTACT_PROPS, "a contact")
        ranges = self.surface(node.surface, obj)
        model = "PF"
        if "model" in found:
            value = found["model"].value
            assert isinstance(value, ast.Ident)  # the grammar gives `model` a model name
            model = value.name
        mu = self._scalar(found.get("mu"), DIMENSIONLESS, "the friction coefficient mu", positive=True)
        mu_n = self._scalar(
            found.get("mu_n"), LENGTH, "the torsional friction mu_n (|m_n| <= mu_n f_n)", positive=True
        )
        fmax = self._scalar(
            self._need(found, "fmax", "a contact", node.finger.span, "5 N"), FORCE, "fmax", positive=True
        )
        ok = self._model_props(
            model, found, node.finger.span, found["model"].value.span if "model" in found else None
        )
        if (
            ranges is None
            or fmax is None
            or not ok
            or any(k in found and v is None for k, v in (("mu", mu), ("mu_n", mu_n)))
        ):
            return None
        (u_lo, u_hi), (w_lo, w_hi) = ranges
        return ContactDef(
            node.finger.name,
            node.surface.name.name,
            (0.5 * (u_lo + u_hi), 0.5 * (w_lo + w_hi)),
            model,
            mu or 0.0,
            mu_n or 0.0,
            fmax,
            span=node.span,
            ranges=ranges if u_lo < u_hi or w_lo < w_hi else None,
        )

    def _model_props(
        self, model: str, found: dict[str, ast.Prop], span: SourceSpan, model_span: SourceSpan | None
    ) -> bool:
        """The contact model is registered and gets exactly the parameters it takes."""
        names = contact_model_names()
        if model not in names:
            hint = did_you_mean(model, names) or f"contact models: {', '.join(names)}"
            self.diag.error(f"unknown contact model '{model}'", model_span or span, hint)
            return False
        kind = contact_model(model)
        ok = True
        examples = {"mu": "'mu 0.4'", "mu_n": "'mu_n 2 mm' (|m_n| <= mu_n f_n)"}
        words = {"mu": "the friction coefficient 'mu'", "mu_n": "the torsional friction 'mu_n'"}
        for param in kind.parameters:
            if param not in found:
                article = "an" if model[0] in "AEFHILMNORSX" else "a"
                self.diag.error(
                    f"{article} {model} contact needs {words[param]}", span, f"add e.g. {examples[param]}"
                )
                ok = False
        for param in ("mu", "mu_n"):
            if param in found and param not in kind.parameters:
                takers = [n for n in names if param in contact_model(n).parameters]
                self.diag.error(
                    f"'{param}' applies to {', '.join(takers)} contacts only, this one is {model}",
                    found[param].key.span,
                )
                ok = False
        return ok

    def surface(
        self, node: ast.SurfaceAst, obj: ObjectDef | None
    ) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """The surface parameters of a contact point, checked against the object: each a value
        ``v`` (returned as ``[v, v]``) or a range ``[lo, hi]`` the grasp planner chooses in."""
        name = node.name.name
        all_surfaces = {s: d for table in SURFACES.values() for s, d in table.items()}
        table = SURFACES[obj.shape] if obj is not None else all_surfaces
        if name not in table:
            shape = f"a {obj.shape.value}" if obj is not None else "an object"
            hint = did_you_mean(name, table) or f"{shape} has surfaces {', '.join(table)}"
            self.diag.error(f"{shape} has no surface '{name}'", node.name.span, hint)
            return None
        du, dv = table[name]
        u = self._surface_value(node.u, du, f"the first parameter of {name}()")
        w = self._surface_value(node.v, dv, f"the second parameter of {name}()")
        if u is None or w is None:
            return None
        if u[0] == u[1] and w[0] == w[1]:
            ok = obj is None or self._on_surface(name, u[0], w[0], obj, node)
        else:
            ok = obj is None or self._ranges_on_surface(name, u, w, obj, node)
        return (u, w) if ok else None

    def _surface_value(self, expr: ast.Expr, dim: Dim, what: str) -> tuple[float, float] | None:
        """A surface parameter: a value ``v`` as ``(v, v)``, or a range ``[lo, hi]``."""
        q = self.v.eval(expr, self.scope)
        if q is None:
            return None
        if q.kind == "list":
            return self.v.interval(expr, self.scope, dim, f"the range of {what}")
        value = self.v.scalar(expr, self.scope, dim, what)
        return None if value is None else (value, value)

    def _ranges_on_surface(
        self,
        name: str,
        u: tuple[float, float],
        w: tuple[float, float],
        obj: ObjectDef,
        node: ast.SurfaceAst,
    ) -> bool:
        """Range checks of ranged surface parameters: every point they span lies on the object
        (each domain is convex, so its corners suffice), an angle range spans at most a turn."""
        radius, length, half_extents = _dimensions(obj)
        message, span = None, node.span
        if name in ("sphere", "ellipsoid", "side") and u[1] - u[0] > 2 * math.pi + 1e-12:
            message = f"an angle range spans at most 360 deg, this one {fmt(u[1] - u[0], ANGLE)}"
            span = node.u.span
        elif name in ("sphere", "ellipsoid") and max(abs(w[0]), abs(w[1])) > math.pi / 2 + 1e-12:
            message = f"the latitude range [{fmt(w[0], ANGLE)}, {fmt(w[1], ANGLE)}] leaves [-90, 90] deg"
            span = node.v.span
        elif name == "side" and max(abs(w[0]), abs(w[1])) > length / 2 + 1e-12:
            message = (
                f"the height range [{fmt(w[0], LENGTH)}, {fmt(w[1], LENGTH)}] goes off the cylinder, "
                f"whose side spans [{fmt(-length / 2, LENGTH)}, {fmt(length / 2, LENGTH)}]"
            )
            span = node.v.span
        elif name in ("top", "bottom") and max(math.hypot(a, b) for a in u for b in w) > radius + 1e-12:
            message = (
                f"the ranges span points outside the cap of radius {fmt(radius, LENGTH)}: "
                "every corner of the ranges must lie on it"
            )
        elif obj.shape == ShapeKind.BOX:
            axis = "xyz".index(name[1])
            half = [h for i, h in enumerate(half_extents) if i != axis]
            for values, h, expr in ((u, half[0], node.u), (w, half[1], node.v)):
                if max(abs(values[0]), abs(values[1])) > h + 1e-12:
                    message = (
                        f"the range [{fmt(values[0], LENGTH)}, {fmt(values[1], LENGTH)}] goes off face "
                        f"{name}, which spans ±{fmt(half[0], LENGTH)} by ±{fmt(half[1], LENGTH)}"
                    )
                    span = expr.span
                    break
        if message is not None:
            self.diag.error(message, span)
            return False
        return True

    def _on_surface(self, name: str, u: float, w: float, obj: ObjectDef, node: ast.SurfaceAst) -> bool:
        """Range checks of surface parameters: a point that lies on the object."""
        radius, length, half_extents = _dimensions(obj)
        message = None
        if name in ("sphere", "ellipsoid") and abs(w) > math.pi / 2 + 1e-12:
            message = f"the latitude must be within [-90, 90] deg, got {fmt(w, ANGLE)}"
        elif name == "side" and abs(w) > length / 2 + 1e-12:
            message = (
                f"the height {fmt(w, LENGTH)} is off the cylinder, whose side spans "
                f"[{fmt(-length / 2, LENGTH)}, {fmt(length / 2, LENGTH)}]"
            )
        elif name in ("top", "bottom") and math.hypot(u, w) > radius + 1e-12:
            message = f"the point is outside the cap of radius {fmt(radius, LENGTH)}"
        elif obj.shape == ShapeKind.BOX:
            axis = "xyz".index(name[1])
            half = [h for i, h in enumerate(half_extents) if i != axis]
            if abs(u) > half[0] + 1e-12 or abs(w) > half[1] + 1e-12:
                message = (
                    f"the point is off face {name}, which spans "
                    f"±{fmt(half[0], LENGTH)} by ±{fmt(half[1], LENGTH)}"
                )
        if message is not None:
            self.diag.error(message, node.span)
            return False
        return True


def _program(span: SourceSpan) -> str:
    return f"program {Path(span.file).name}:{span.line}"


def urdf_sources(
    node: ast.UrdfHandAst, tree: UrdfTree, path: Path, torque: Mapping[str, SourceSpan]
) -> dict[str, str]:
    """Where each part of a checked URDF hand came from: the plan's ``hand.sources`` (key ->
    text, ``docs/plan-format.md``).  ``torque``: the joints whose torque limits the program
    gives, with where.  The text's first word says who gave the value (``urdf``, ``program``,
    ``default``), the rest where:

    * ``urdf``: the URDF file (absolute path);
    * ``root``: ``program FILE:LINE`` (a ``root`` clause) or ``default (...)`` (the root link
      is the hand frame);
    * ``F.tip`` (``C_f`` of finger ``F``): ``urdf line N (link 'L')`` (the tip link as it is),
      or ``program FILE:LINE (in link 'L', urdf line N)`` (moved by ``offset``/``rotation``);
    * ``F.tip_radius``: ``program FILE:LINE``;
    * ``F.J.limits`` and ``F.J.torque`` for each joint ``J`` of finger ``F`` (base first):
      ``urdf line N`` (the joint's ``<limit>``; for torque its ``effort``, ``(effort)``
      added), or for torque ``program FILE:LINE`` (a ``joint J { torque .. }``).
    """
    out = {"urdf": str(path)}
    out["root"] = (
        _program(node.roots[0].span)
        if node.roots
        else f"default (the URDF's root link '{tree.root}' is the hand frame)"
    )
    for finger in node.fingers:
        name, link = finger.name.name, finger.tip_frame
        moved = [p.span for p in finger.props if p.key.name == "offset"] + [r.span for r in finger.rotations]
        out[f"{name}.tip"] = (
            f"{_program(min(moved, key=lambda m: (m.line, m.column)))} (in link '{link}', urdf line {tree.links[link]})"
            if moved
            else f"urdf line {tree.links[link]} (link '{link}')"
        )
        radius = next(p for p in finger.props if p.key.name == "radius")
        out[f"{name}.tip_radius"] = _program(radius.span)
        for joint in (j for j in tree.chain(link) if j.type != "fixed"):
            out[f"{name}.{joint.name}.limits"] = f"urdf line {joint.line}"
            given = torque.get(joint.name)
            out[f"{name}.{joint.name}.torque"] = (
                _program(given) if given is not None else f"urdf line {joint.line} (effort)"
            )
    return out


def _joint_problem(joint: UrdfJoint, finger: str, owners: dict[str, str]) -> str | None:
    """What keeps a URDF joint out of finger ``finger``'s chain, or None."""
    where = f"(URDF line {joint.line})"
    if joint.type not in FINGER_JOINT_TYPES:
        return (
            f"joint '{joint.name}' of finger '{finger}' is {joint.type} {where}; "
            f"a finger's joints must be {' or '.join(FINGER_JOINT_TYPES)}"
        )
    if not joint.lower < joint.upper:
        return (
            f"joint '{joint.name}' of finger '{finger}' has the limits [{joint.lower:g}, {joint.upper:g}] "
            f"{where}; they must satisfy lower < upper"
        )
    if owners.setdefault(joint.name, finger) != finger:
        return (
            f"fingers '{owners[joint.name]}' and '{finger}' share joint '{joint.name}' {where}; "
            "each finger must be a branch of its own from the palm"
        )
    return None


def _dimensions(obj: ObjectDef) -> tuple[float, float, np.ndarray]:
    """``(radius, length, half_extents)`` of ``obj``, zero where its shape has none: a surface
    is only checked against the dimensions of the shape it belongs to."""
    return (
        obj.radius or 0.0,
        obj.length or 0.0,
        obj.half_extents if obj.half_extents is not None else np.zeros(3),
    )

"""The abstract syntax tree of dexlang, one frozen :class:`msgspec.Struct` per construct.

Every node carries the :class:`~dexlang.errors.SourceSpan` of the text it came from, so that the
checker can point at it.  Names that a diagnostic may point at on their own are :class:`Ident`
nodes with their own span.  Values are unevaluated :data:`Expr` trees: units, names and
arithmetic are resolved by :mod:`dexlang.semantics`.
"""

from __future__ import annotations

from msgspec import Struct

from dexlang.errors import SourceSpan

__all__ = [
    "Ident",
    "Number",
    "Name",
    "Call",
    "Paren",
    "VectorLit",
    "ListLit",
    "Chain",
    "Neg",
    "Expr",
    "Prop",
    "Use",
    "Const",
    "Rotation",
    "Base",
    "Link",
    "Turn",
    "Tip",
    "JointAst",
    "FingerAst",
    "HandAst",
    "UrdfFingerAst",
    "UrdfRootAst",
    "UrdfHandAst",
    "ObjectAst",
    "HoleErrorAst",
    "EnvPartAst",
    "EnvAst",
    "SurfaceAst",
    "ContactAst",
    "GraspAst",
    "Param",
    "TimeLawAst",
    "MotionAst",
    "Entry",
    "ForceTerm",
    "ForceSpecAst",
    "SensorAst",
    "CompareAst",
    "CondAst",
    "Cond",
    "SensorSpecAst",
    "StiffItem",
    "IntoAst",
    "StiffnessSpecAst",
    "MoveAst",
    "GraspStmt",
    "CallStmt",
    "RepeatStmt",
    "Stmt",
    "TaskAst",
    "RunAst",
    "Item",
    "Module",
]


class Ident(Struct, frozen=True):
    """A name as written, e.g. a finger, task or constant name."""

    name: str
    span: SourceSpan


# ------------------------------------------------------------------ expressions


class Number(Struct, frozen=True):
    """A numeric literal with an optional unit: ``20``, ``20 mm``, ``0.5 N*mm/rad``."""

    value: float
    unit: str | None
    span: SourceSpan
    is_integer: bool = False


class Name(Struct, frozen=True):
    """A reference to a constant or task parameter."""

    name: str
    span: SourceSpan


class Call(Struct, frozen=True):
    """A built-in function call in an expression: ``cos(30 deg)``."""

    func: Ident
    args: tuple[Expr, ...]
    span: SourceSpan


class Paren(Struct, frozen=True):
    """``(expr)`` optionally followed by a unit, ``(a + b) mm``."""

    expr: Expr
    unit: str | None
    span: SourceSpan


class VectorLit(Struct, frozen=True):
    """``(x, y, z)`` optionally followed by a unit."""

    items: tuple[Expr, ...]
    unit: str | None
    span: SourceSpan


class ListLit(Struct, frozen=True):
    """``[a, b]`` (an interval) or ``[[..], [..], [..]]`` (a matrix), optional unit."""

    items: tuple[Expr, ...]
    unit: str | None
    span: SourceSpan


class Chain(Struct, frozen=True):
    """A left-associative chain of one precedence level: ``a + b - c`` (``ops`` among ``+ -``)
    or ``a * b / c`` (among ``* /``), evaluated left to right; ``ops[k]`` joins the result so far
    with ``operands[k + 1]``.  One node however long, so a 5,000-term sum nests nothing."""

    ops: tuple[str, ...]
    operands: tuple[Expr, ...]
    span: SourceSpan

    def upto(self, k: int) -> SourceSpan:
        """The span of the chain's first ``k + 1`` operands: where ``ops[k - 1]`` ends (the
        span a left-nested binary operation would have had)."""
        end = self.operands[k].span
        return SourceSpan(self.span.file, self.span.line, self.span.column, end.end_line, end.end_column)


class Neg(Struct, frozen=True):
    """Unary minus (a chain of signs is read as one: ``- - x`` is ``x``)."""

    operand: Expr
    span: SourceSpan


Expr = Number | Name | Call | Paren | VectorLit | ListLit | Chain | Neg


class Prop(Struct, frozen=True):
    """A ``key value`` property (``mass 50 g``); ``value`` is an Expr or an Ident (``model PF``)."""

    key: Ident
    value: Expr | Ident
    span: SourceSpan


# ------------------------------------------------------------------ top-level items


class Use(Struct, frozen=True):
    """``use hands.karlsruhe`` (``is_path`` False) or ``use "lib/peg.dex"`` (True)."""

    module: str
    is_path: bool
    span: SourceSpan


class Const(Struct, frozen=True):
    """``const NAME = EXPR``."""

    name: Ident
    value: Expr
    span: SourceSpan


class Rotation(Struct, frozen=True):
    """``rotation M`` (a 3x3 matrix) or ``rotation ANGLE about AXIS``; also ``turn`` in fingers."""

    value: Expr
    axis: Expr | None
    span: SourceSpan


class Base(Struct, frozen=True):
    """A finger's ``base at P [rotation R]``: its frame in the hand frame."""

    position: Expr
    rotation: Rotation | None
    span: SourceSpan


class Link(Struct, frozen=True):
    """A fixed translation in a finger chain: a length along x, or a vector."""

    value: Expr
    span: SourceSpan


class Turn(Struct, frozen=True):
    """A fixed rotation in a finger chain (same forms as :class:`Rotation`)."""

    rotation: Rotation
    span: SourceSpan


class Tip(Struct, frozen=True):
    """``tip hemisphere radius R``: the end of the chain."""

    radius: Expr
    span: SourceSpan


class JointAst(Struct, frozen=True):
    """``joint NAME { axis .. limits .. torque .. }``."""

    name: Ident
    props: tuple[Prop, ...]
    span: SourceSpan


class FingerAst(Struct, frozen=True):
    """A finger: its base, then joints and fixed ``link``/``turn`` elements in chain order."""

    name: Ident
    items: tuple[Base | JointAst | Link | Turn | Tip, ...]
    span: SourceSpan


class HandAst(Struct, frozen=True):
    """A hand with explicit finger chains; ``sensors`` None means all sensors."""

    name: Ident
    fingers: tuple[FingerAst, ...]
    sensors: tuple[Ident, ...] | None
    span: SourceSpan


class UrdfFingerAst(Struct, frozen=True):
    """``finger NAME tip_frame "LINK" radius R [offset V] [rotation ..]`` of a URDF hand:
    ``props`` holds ``radius`` and ``offset`` (as :class:`Prop` s, in source order),
    ``rotations`` every ``rotation`` given."""

    name: Ident
    tip_frame: str
    tip_frame_span: SourceSpan
    props: tuple[Prop, ...]
    rotations: tuple[Rotation, ...]
    span: SourceSpan


class UrdfRootAst(Struct, frozen=True):
    """``root at P [rotation R]`` or ``root rotation R``: the URDF's root link in the hand frame."""

    position: Expr | None
    rotation: Rotation | None
    span: SourceSpan


class UrdfHandAst(Struct, frozen=True):
    """``hand NAME from urdf "FILE" { fingers, root, joints, sensors }``; ``roots`` every
    ``root`` clause given, ``joints`` the ``joint NAME { torque .. }`` overrides."""

    name: Ident
    path: str
    path_span: SourceSpan
    fingers: tuple[UrdfFingerAst, ...]
    sensors: tuple[Ident, ...] | None
    span: SourceSpan
    roots: tuple[UrdfRootAst, ...] = ()
    joints: tuple[JointAst, ...] = ()


class ObjectAst(Struct, frozen=True):
    """An object: ``shape`` keyword, then properties (radius, length, size, mass, com, at ...)."""

    name: Ident
    shapes: tuple[Ident, ...]
    props: tuple[Prop, ...]
    rotations: tuple[Rotation, ...]
    span: SourceSpan


class HoleErrorAst(Struct, frozen=True):
    """``error x 2 mm, phi_y 1 deg`` on a hole: where the real hole lies, as the peg's error."""

    entries: tuple[Entry, ...]
    span: SourceSpan


class EnvPartAst(Struct, frozen=True):
    """``table NAME ...`` or ``hole NAME ...`` with its properties."""

    kind: Ident
    name: Ident
    props: tuple[Prop, ...]
    span: SourceSpan
    errors: tuple[HoleErrorAst, ...] = ()


class EnvAst(Struct, frozen=True):
    """``environment { parts }``."""

    parts: tuple[EnvPartAst, ...]
    span: SourceSpan


class SurfaceAst(Struct, frozen=True):
    """``side(0 deg, 10 mm)``, ``sphere(lon, lat)``, ``+x(u, v)`` ..."""

    name: Ident
    u: Expr
    v: Expr
    span: SourceSpan


class ContactAst(Struct, frozen=True):
    """``contact FINGER on SURFACE props``."""

    finger: Ident
    surface: SurfaceAst
    props: tuple[Prop, ...]
    span: SourceSpan


class GraspAst(Struct, frozen=True):
    """``grasp NAME { contacts }``."""

    name: Ident
    contacts: tuple[ContactAst, ...]
    span: SourceSpan


# ------------------------------------------------------------------ moves


class TimeLawAst(Struct, frozen=True):
    """``over T`` (``duration``) or ``at SPEED[, SPEED]`` (``speeds``), profile, ``step``."""

    duration: Expr | None
    speeds: tuple[Expr, ...]
    profile: Ident | None
    steps: tuple[Expr, ...]
    span: SourceSpan


class MotionAst(Struct, frozen=True):
    """``translate V``, ``rotate A about D [through P]``, ``screw axis D [through P] angle A
    distance S``, each ``[in hand|object]`` and a time law."""

    kind: str
    vector: Expr | None
    angle: Expr | None
    axis: Expr | None
    through: Expr | None
    distance: Expr | None
    frame: Ident | None
    time_law: TimeLawAst
    span: SourceSpan


class Entry(Struct, frozen=True):
    """``name value`` inside ``box {..}``, ``spectrum(..)`` and ``error ..``."""

    name: Ident
    value: Expr
    span: SourceSpan


class ForceTerm(Struct, frozen=True):
    """One summand of a force spec: ``weight``, ``none``, ``box``, ``spectrum``, ``wrench``."""

    kind: str
    entries: tuple[Entry, ...]
    hole: Ident | None
    values: tuple[Expr, ...]
    span: SourceSpan


class ForceSpecAst(Struct, frozen=True):
    """``force TERM + TERM ...``."""

    terms: tuple[ForceTerm, ...]
    span: SourceSpan


class SensorAst(Struct, frozen=True):
    """``object.FIELD``, ``finger(F).FIELD`` or ``joint(F, N).FIELD``."""

    kind: str
    finger: Ident | None
    joint: Expr | None
    field: Ident
    span: SourceSpan


class CompareAst(Struct, frozen=True):
    """``SENSOR OP THRESHOLD``."""

    sensor: SensorAst
    op: str
    threshold: Expr
    span: SourceSpan


class CondAst(Struct, frozen=True):
    """``and`` / ``or`` of conditions."""

    op: str
    operands: tuple[Cond, ...]
    span: SourceSpan


Cond = CompareAst | CondAst


class SensorSpecAst(Struct, frozen=True):
    """``until CONDITION [timeout T] [else continue]`` (``accept_miss``: the ``else continue``)."""

    condition: Cond
    timeout: Expr | None
    span: SourceSpan
    accept_miss: Ident | None = None


class StiffItem(Struct, frozen=True):
    """``lateral K``, ``angular K``, ``center P`` or ``diagonal T, R``."""

    key: Ident
    values: tuple[Expr, ...]
    span: SourceSpan


class IntoAst(Struct, frozen=True):
    """``into HOLE [error NAME VALUE, ...]``."""

    hole: Ident
    errors: tuple[Entry, ...]
    span: SourceSpan


class StiffnessSpecAst(Struct, frozen=True):
    """``stiffness ITEMS [into ...]``."""

    items: tuple[StiffItem, ...]
    into: IntoAst | None
    span: SourceSpan


class MoveAst(Struct, frozen=True):
    """A ``FREE_MOVE``, ``GUARDED_MOVE`` or ``COMPLIANT_MOVE`` with its specs."""

    kind: Ident
    motion: MotionAst
    force: ForceSpecAst
    sensor: SensorSpecAst | None
    stiffness: StiffnessSpecAst | None
    span: SourceSpan


# ------------------------------------------------------------------ tasks


class GraspStmt(Struct, frozen=True):
    """``grasp NAME`` in a task: the grasp of the moves that follow.

    ``grasp best of A, B``: ``choice`` lists the grasps the planner chooses from (``grasp`` is
    the first of them); empty for a plain ``grasp NAME``."""

    grasp: Ident
    span: SourceSpan
    choice: tuple[Ident, ...] = ()


class CallStmt(Struct, frozen=True):
    """``TASK(args)`` in a task."""

    task: Ident
    args: tuple[Expr, ...]
    span: SourceSpan


class RepeatStmt(Struct, frozen=True):
    """``repeat N { body }``."""

    count: Expr
    body: tuple[Stmt, ...]
    span: SourceSpan


Stmt = GraspStmt | CallStmt | RepeatStmt | MoveAst


class Param(Struct, frozen=True):
    """A task parameter, optionally annotated with a unit that fixes its dimension: ``h: mm``."""

    name: Ident
    unit: str | None
    span: SourceSpan


class TaskAst(Struct, frozen=True):
    """``task NAME(params) { body }``."""

    name: Ident
    params: tuple[Param, ...]
    body: tuple[Stmt, ...]
    span: SourceSpan


class RunAst(Struct, frozen=True):
    """``run TASK(args)``: the program entry."""

    task: Ident
    args: tuple[Expr, ...]
    span: SourceSpan


Item = Use | Const | HandAst | UrdfHandAst | ObjectAst | EnvAst | GraspAst | TaskAst | RunAst


class Module(Struct, frozen=True):
    """One parsed source file."""

    file: str
    text: str
    items: tuple[Item, ...]
